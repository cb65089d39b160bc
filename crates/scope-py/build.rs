//! Where the extension finds libmujoco at run time: next to it in the `mujoco` PyPI package
//! (`site-packages/scope/_scope.abi3.so` → `site-packages/mujoco/libmujoco.so.<version>`),
//! which `import scope` imports first anyway (and whose already-loaded library the dynamic
//! loader then reuses). The link itself uses `MUJOCO_DYNAMIC_LINK_DIR` (.cargo/config.toml:
//! target/mujoco/lib, which `make mujoco` fills from the same wheel).
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    println!("cargo::rustc-link-arg=-Wl,-rpath,$ORIGIN/../mujoco");
}
