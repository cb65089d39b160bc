//! placeholder
pub use mujoco_rs;
