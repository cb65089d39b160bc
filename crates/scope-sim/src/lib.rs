//! The robot world of the SCOPE study: the Micromagic Mantis hexapod in MuJoCo, the paper's
//! CPG control loop and pose sensor, and one trial → one fitness (reference sheet §2–§4, §7).
//!
//! ```no_run
//! use scope_sim::{SimConfig, Simulator, tripod_gait};
//! let mut sim = Simulator::new(&SimConfig::default())?;
//! let r = sim.run_trial(&mut tripod_gait());
//! println!("walked {:.2} m in 15 s", r.distance_m);
//! # Ok::<(), scope_sim::SimError>(())
//! ```
//!
//! # Time
//! A control step is `control_dt_s` = 32 ms (Webots' step in the paper). A control cycle is
//! `read_steps` (1) + `track_steps` (97) control steps ≈ 3.14 s; a trial is `trial_steps` (470)
//! control steps ≈ 15.04 s, so it has five cycles (the last one 78 steps long), each taking one
//! frame and one controller call; every trial starts a new cycle. During the read steps the
//! motors keep servoing to their last targets (as a Webots `robot.step()` with no new
//! `setPosition`); the frame is taken after them. In reset mode, and at the very start, the last
//! targets are the keyframe's angles.
//!
//! The CPG time `t` is MuJoCo's simulation time (continuous across trials in continuous mode,
//! from 0 in reset mode). The sensor differences frames over a separate clock that never
//! resets, so `dt` is always the simulated time between the two frames (3.136 s within a
//! trial, 2.496 s across a trial boundary).
//!
//! # Physics
//! MuJoCo integrates `physics_dt_s` substeps inside each control step with the `discrete`
//! integrator (constraints and implicit damping solved together). The default 16 ms (2 substeps)
//! passes every test of the crate and agrees with a 2 ms step within a few per cent (tripod
//! distance, rest height, random gaits); 10.67 ms (3 substeps) costs 1.5× more for no visible
//! gain. About 97% of a trial's time is inside `mj_step`. See `assets/mantis.xml` for the motor,
//! contact and friction choices.
//!
//! Linear slicing (`slices = s > 1`) splits each control step's substeps into `s` equal groups;
//! group `k` servos to `start + k/s · (target − start)`, `start` being the angle measured at the
//! step's start (the release uses `s = 1`; Webots would spend `s` whole steps on it).
//!
//! # Faults
//! A MuJoCo warning (bad qpos/qvel/qacc/ctrl, full contact or constraint buffer), a non-finite
//! or absurd state (speed above `fault_speed_limit`, body above `fault_height_limit_m` or 1 m
//! below the ground) or a non-finite controller output ends the trial at once with distance 0
//! and `fault = Some(reason)`, puts the robot back in its keyframe (the clock and the pose
//! history go on) and is counted in [`Simulator::faults`]. MuJoCo's own console messages are
//! silenced ([`silence_mujoco_log`]); nothing panics.
//!
//! # The model's naming convention
//! Any legged robot's MJCF works if it has a root body `torso` with a free joint, a foot geom
//! `<LEG>_foot` per leg, hinge joints `<LEG>_<role>` on the way from the torso to each foot (the
//! same roles on every leg), one actuator per joint and a first keyframe with the initial pose
//! ([`RobotLayout`] has the details; `docs/robots.md` the walk-through). The pose history has one
//! row per leg and 3 values per joint; a controller emits 3 gait parameters per motor.

mod config;
mod error;
mod gait;
mod history;
mod model;
mod push;
mod randomize;
mod sim;
mod terrain;
mod trace;

pub use config::{
    CoxaSign, Damage, DamageKind, HistoryLayout, ServoUpdate, SimConfig, TorqueLimit, TrialMode,
    Window,
};
pub use error::SimError;
pub use gait::{ConstantGait, Controller, cpg_target, tripod_gait};
pub use history::{PoseHistory, PoseSensor};
pub use model::{
    BUILTIN_MODEL_XML, BUILTIN_MODELS, RobotLayout, TORSO_BODY, builtin_model, builtin_model_names,
};
pub use push::{Push, PushDirection};
pub use randomize::Randomize;
pub use sim::{SimSnapshot, Simulator, StepOutcome, TrialResult, TrialState, silence_mujoco_log};
pub use terrain::{
    CONTACT_PLANE_BODY, LEVELLED_KINDS, ROUGH_M_PER_LEVEL, RoughContact, SLOPE_DEG_PER_LEVEL,
    STEP_M_PER_LEVEL, TERRAIN_HALF_EXTENT_M, TERRAIN_LEVELS, TERRAIN_PERIOD_M, Terrain,
};
pub use trace::{Trace, TraceError, TraceRow, read_trace_csv, trace_header, write_trace_csv};

/// Re-export of the MuJoCo binding, for users who need more than this crate offers.
pub use mujoco_rs;

#[cfg(test)]
mod tests {
    fn assert_send<T: Send>() {}

    #[test]
    fn simulator_is_send() {
        assert_send::<crate::Simulator>();
    }
}
