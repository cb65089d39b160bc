//! A synthetic hexapod pose history and what the SCOPE compression makes of it.
//!
//! ```sh
//! cargo run -p scope-dct --example pose_history            # the compression report
//! cargo run -p scope-dct --example pose_history -- --csv   # the 6x450 matrix as CSV
//! ```
//!
//! `docs/example-pose.csv` (the input of `make demo`) is the `--csv` output.
//!
//! The history follows the SCOPE layout: 6 rows (legs RP, RM, RA, LP, LM, LA) × 50 frames,
//! newest first, each frame 9 columns: position, velocity and acceleration of the coxa, the
//! femur and the tibia joint. Frames are one control cycle apart (dt = 98 × 32 ms = 3.136 s).
//! The joint angles are slow sinusoids (periods of 70–95 s, a tripod phase pattern, a small
//! second harmonic) inside the joint limits; velocity and acceleration are the finite
//! differences the pose sensor computes, `(pos - previous pos) / dt` and `(vel - previous vel) / dt`.
//!
//! What it shows: with this layout most of the energy is *not* in the low temporal
//! frequencies. Each row repeats the 9-column frame pattern (large joint-angle offsets next to
//! small velocities and accelerations) every 9 columns, which puts the energy at v ≈ 100, 200,
//! 300, 400 (2M/9 and its multiples), so the paper's 6×9 block keeps only a few percent of it
//! and ρ ≥ 0.9 needs k2 ≈ 400.

use std::f64::consts::PI;

use scope_dct::{
    Compressor, Idct2Plan, Order, Selection, dct2, energy, retained_energy_ratio,
    smallest_k2_for_ratio,
};

const LEGS: usize = 6;
const FRAMES: usize = 50;
const FRAME_COLS: usize = 9;
/// Simulated time between two frames: one control cycle of 98 physics steps of 32 ms.
const DT_S: f64 = 3.136;

/// Joint angle (rad) of `joint` (0 coxa, 1 femur, 2 tibia) of `leg` at time `t_s`.
fn angle_rad(leg: usize, joint: usize, t_s: f64) -> f64 {
    // Tripod gait: RP, RA, LM in one group, RM, LP, LA half a cycle later.
    let group = [0.0, PI, 0.0, PI, 0.0, PI][leg];
    let period_s = 70.0 + 5.0 * leg as f64;
    let w = 2.0 * PI / period_s;
    let ph = w * t_s + group;
    match joint {
        // Coxa: within ±15°, rear legs swung back, front legs forward.
        0 => {
            [-0.1, 0.0, 0.1, -0.1, 0.0, 0.1][leg] + 0.12 * ph.sin() + 0.02 * (2.0 * ph + 0.3).sin()
        }
        // Femur: within [40°, 80°].
        1 => 1.05 + 0.15 * (ph + PI / 2.0).sin(),
        // Tibia: within [-150°, -105°].
        _ => -2.2 + 0.2 * (ph + PI).sin() + 0.03 * (3.0 * ph).sin(),
    }
}

/// The 6 × 450 row-major history whose newest frame is at time `t_now_s`.
fn pose_history(t_now_s: f64) -> Vec<f64> {
    let m = FRAMES * FRAME_COLS;
    let mut x = vec![0.0; LEGS * m];
    for leg in 0..LEGS {
        for f in 0..FRAMES {
            let t = t_now_s - f as f64 * DT_S;
            for joint in 0..3 {
                let p = |t: f64| angle_rad(leg, joint, t);
                let vel = |t: f64| (p(t) - p(t - DT_S)) / DT_S;
                let acc = (vel(t) - vel(t - DT_S)) / DT_S;
                let col = f * FRAME_COLS + 3 * joint;
                x[leg * m + col] = p(t);
                x[leg * m + col + 1] = vel(t);
                x[leg * m + col + 2] = acc;
            }
        }
    }
    x
}

fn main() -> Result<(), scope_dct::DctError> {
    let (n, m) = (LEGS, FRAMES * FRAME_COLS);
    let x = pose_history(60.0 * DT_S);

    if std::env::args().any(|a| a == "--csv") {
        for row in x.chunks(m) {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:.9}")).collect();
            println!("{}", cells.join(","));
        }
        return Ok(());
    }

    // The paper's compression: 6 × 9 block, row-major → 54 policy inputs.
    let mut comp = Compressor::new(n, m, 6, 9, Selection::Block, Order::RowMajor)?;
    let mut inputs = vec![0.0; comp.output_len()];
    comp.compress(&x, &mut inputs)?;
    let full = dct2(&x, n, m)?;
    println!(
        "6x450 -> 6x9: {} inputs, retained energy ratio rho = {:.6}",
        inputs.len(),
        retained_energy_ratio(&full, n, m, 6, 9)?
    );
    println!("leg RP's 9 coefficients: {:.4?}", &inputs[..9]);
    for thr in [0.9, 0.95, 0.99, 0.999] {
        let (k2, rho) = smallest_k2_for_ratio(&full, n, m, n, thr)?;
        println!("smallest k2 with rho >= {thr}: {k2} (rho = {rho:.6})");
    }

    // What the 6 × 9 block still knows: reconstruct and compare.
    let mut rec = vec![0.0; n * m];
    Idct2Plan::new(n, m, 6, 9)?.process(comp.last_block(), &mut rec)?;
    let resid: Vec<f64> = x.iter().zip(&rec).map(|(a, b)| a - b).collect();
    println!(
        "reconstruction from 6x9: relative error {:.4} (= sqrt(1 - rho))",
        (energy(&resid) / energy(&x)).sqrt()
    );

    // Top-K ablation: the 20 largest coefficients of the whole matrix, mask frozen.
    let mut top = Compressor::new(
        n,
        m,
        n,
        m,
        Selection::TopK {
            k: 20,
            freeze: true,
        },
        Order::RowMajor,
    )?;
    let mut t = vec![0.0; 20];
    top.compress(&x, &mut t)?;
    let pos: Vec<(usize, usize)> = top
        .mask()
        .unwrap_or(&[])
        .iter()
        .map(|&i| (i / m, i % m))
        .collect();
    println!("top-20 (u, v) positions: {pos:?}");
    Ok(())
}
