//! Prints what the physics does at a few substep sizes: rest pose, tripod walk, timing.
//! `cargo run --release -p scope-sim --example explore [dt ...]`
use std::time::Instant;

use scope_sim::{SimConfig, Simulator, TrialMode, tripod_gait};

fn main() {
    let dts: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let dts = if dts.is_empty() {
        vec![0.016, 0.032 / 3.0, 0.008]
    } else {
        dts
    };
    for dt in dts {
        for mode in [TrialMode::Continuous, TrialMode::Reset] {
            let cfg = SimConfig {
                physics_dt_s: dt,
                mode,
                ..SimConfig::default()
            };
            let mut sim = match Simulator::new(&cfg) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("{e}");
                    return;
                }
            };
            let (p, _) = sim.body_pose();
            let f = sim.hold(32);
            let (p1, _) = sim.body_pose();
            println!(
                "dt {dt:.5} {mode:?}: start z {:.4}, after 1 s hold z {:.4} fault {f:?}",
                p[2], p1[2]
            );
            let mut g = tripod_gait();
            let t0 = Instant::now();
            let n = 4;
            for _ in 0..n {
                let r = sim.run_trial(&mut g);
                println!(
                    "  dist {:.3} h [{:.3},{:.3}] tip {} rate {} lim {} fault {:?}",
                    r.distance_m,
                    r.height_min_m,
                    r.height_max_m,
                    r.tipped_over,
                    r.rate_clamps,
                    r.limit_clamps,
                    r.fault
                );
            }
            println!(
                "  {:.2} ms/trial",
                t0.elapsed().as_secs_f64() * 1e3 / n as f64
            );
        }
    }
}
