//! Adds the MuJoCo library folder (set in .cargo/config.toml) to the rpath of this package's
//! binaries, tests and benches, so they find libmujoco.so.* without LD_LIBRARY_PATH.
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
