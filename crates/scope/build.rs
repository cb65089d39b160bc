//! Adds the MuJoCo library folder (set in .cargo/config.toml) to the rpath of this package's
//! binaries, tests, examples and benches, so they find libmujoco.so.* without LD_LIBRARY_PATH:
//! the absolute folder (works from any directory) and the same folder relative to the
//! executable (`target/<profile>/` and `target/<profile>/deps|examples/`), so a moved checkout
//! still runs.
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
        println!("cargo::rustc-link-arg=-Wl,-rpath,$ORIGIN/../mujoco/lib");
        println!("cargo::rustc-link-arg=-Wl,-rpath,$ORIGIN/../../mujoco/lib");
    }
}
