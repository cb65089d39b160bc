//! Every head and reduction against its formula, written out naively here (no plan, no shared
//! code with the heads): the full path config → [`Policy`] → gait parameters, on a scripted
//! pose history whose entries all differ, so a changed sign, index or scale in any head fails.

use std::f64::consts::PI;

use scope_sim::{Controller, PoseHistory, RobotLayout};

use super::Policy;
use crate::config::{Config, Layout, Method, RawReduction};

/// The Mantis: 6 legs, 9 values per frame, 50 frames, 54 gait parameters.
const LEGS: usize = 6;
const FC: usize = 9;
const FRAMES: usize = 50;
const M: usize = FC * FRAMES;
const GAIT: usize = 54;

fn cfg(method: Method) -> Config {
    let mut c = Config::default();
    c.run.method = method;
    c
}

fn policy(c: &Config) -> Policy {
    let robot = RobotLayout::load(&c.sim).expect("the built-in Mantis loads");
    Policy::new(c, &robot).expect("a valid config")
}

/// A history whose every entry is distinct and irregular (interleaved, newest frame first).
fn scripted_history() -> PoseHistory {
    let mut h = PoseHistory::new(LEGS, FC, FRAMES);
    for age in (0..FRAMES).rev() {
        let frame: Vec<f64> = (0..LEGS * FC)
            .map(|i| ((i * 31 + age * 7) as f64 * 0.173).sin() + 0.01 * age as f64)
            .collect();
        h.push_frame(&frame);
    }
    h
}

/// A genome of `n` distinct, signed genes.
fn genome(n: usize) -> Vec<f64> {
    (0..n).map(|i| ((i as f64) * 0.37 + 0.2).sin()).collect()
}

fn gait_of(p: &mut Policy, h: &PoseHistory) -> Vec<f64> {
    let mut out = vec![0.0; GAIT];
    p.gait_params(h, &mut out);
    out
}

/// Orthonormal DCT-II basis value: `α_u cos(π (2i + 1) u / 2n)`, `α_0 = √(1/n)`, else `√(2/n)`.
fn basis(n: usize, u: usize, i: usize) -> f64 {
    let a = if u == 0 { 1.0 } else { 2.0 } / n as f64;
    a.sqrt() * (PI * (2 * i + 1) as f64 * u as f64 / (2 * n) as f64).cos()
}

/// The row-major k1×k2 block of the orthonormal 2D DCT-II of the N×M matrix `x`, by the O(N²M²)
/// double sum.
fn naive_dct_block(x: &[f64], n: usize, m: usize, k1: usize, k2: usize) -> Vec<f64> {
    let mut c = Vec::with_capacity(k1 * k2);
    for u in 0..k1 {
        for v in 0..k2 {
            let mut s = 0.0;
            for i in 0..n {
                for k in 0..m {
                    s += x[i * m + k] * basis(n, u, i) * basis(m, v, k);
                }
            }
            c.push(s);
        }
    }
    c
}

fn assert_close(got: &[f64], want: &[f64], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    for (j, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-9 * (1.0 + w.abs()),
            "{what}: gait parameter {j}: {g} vs {w}"
        );
    }
}

#[test]
fn genome_lengths_and_active_genes_match_the_formulas() {
    let size = |c: &Config| policy(c).size();
    // SCOPE 6×9: 54 weights + 54 biases, all active.
    let s = size(&cfg(Method::Scope));
    assert_eq!((s.inputs, s.genes, s.active_genes), (54, 108, 108));
    // Raw first54: 2700 + 2700 genes, only the first 54 outputs reach the gait.
    let s = size(&cfg(Method::Raw));
    assert_eq!((s.inputs, s.genes, s.active_genes), (2700, 5400, 108));
    let mut mean = cfg(Method::Raw);
    mean.policy.raw_reduction = RawReduction::Mean;
    assert_eq!(size(&mean).active_genes, 5400);
    // A 6×4 block: 24 weights + 54 biases (L < G).
    let mut small = cfg(Method::Scope);
    small.compression.k2 = 4;
    assert_eq!(size(&small).genes, 24 + 54);
    // A 6×12 block: 72 + 72 genes, 2·54 active (L ≥ G, the first 54 outputs).
    let mut large = cfg(Method::Scope);
    large.compression.k2 = 12;
    let s = size(&large);
    assert_eq!((s.genes, s.active_genes), (144, 108));
    // Open loop: 54 biases.
    assert_eq!(size(&cfg(Method::OpenLoop)).genes, 54);
    // weight-dct: two 6×9 gene blocks.
    let mut wd = cfg(Method::WeightDct);
    wd.policy.raw_reduction = RawReduction::Mean;
    assert_eq!(size(&wd).genes, 108);
    // conv: 9 taps per block column + max(54, 54) biases.
    assert_eq!(size(&cfg(Method::Conv)).genes, 9 * 9 + 54);
}

#[test]
fn scope_head_is_elementwise_linear_in_the_dct_block() {
    let c = cfg(Method::Scope);
    let mut p = policy(&c);
    let g = genome(108);
    p.set_genome(&g).unwrap();
    let h = scripted_history();
    let coef = naive_dct_block(h.as_slice(), LEGS, M, 6, 9);
    let want: Vec<f64> = (0..GAIT).map(|j| g[j] * coef[j] + g[54 + j]).collect();
    assert_close(&gait_of(&mut p, &h), &want, "scope 6x9");
}

#[test]
fn small_blocks_leave_the_tail_to_the_biases() {
    let mut c = cfg(Method::Scope);
    c.compression.k2 = 4;
    let mut p = policy(&c);
    let g = genome(78);
    p.set_genome(&g).unwrap();
    let h = scripted_history();
    let coef = naive_dct_block(h.as_slice(), LEGS, M, 6, 4);
    let want: Vec<f64> = (0..GAIT)
        .map(|j| {
            if j < 24 {
                g[j] * coef[j] + g[24 + j]
            } else {
                g[24 + j]
            }
        })
        .collect();
    assert_close(&gait_of(&mut p, &h), &want, "scope 6x4");
}

#[test]
fn large_blocks_drive_the_gait_with_their_first_outputs() {
    let mut c = cfg(Method::Scope);
    c.compression.k2 = 12;
    let mut p = policy(&c);
    let g = genome(144);
    p.set_genome(&g).unwrap();
    let h = scripted_history();
    let coef = naive_dct_block(h.as_slice(), LEGS, M, 6, 12);
    let want: Vec<f64> = (0..GAIT).map(|j| g[j] * coef[j] + g[72 + j]).collect();
    assert_close(&gait_of(&mut p, &h), &want, "scope 6x12");
}

#[test]
fn open_loop_gait_is_the_genome() {
    let mut p = policy(&cfg(Method::OpenLoop));
    let g = genome(54);
    p.set_genome(&g).unwrap();
    assert_close(&gait_of(&mut p, &scripted_history()), &g, "open loop");
}

/// X in `layout` (channel-major: `X'[leg, F·c + t] = X[leg, 9t + c]`), computed here.
fn in_layout(x: &[f64], layout: Layout) -> Vec<f64> {
    match layout {
        Layout::Interleaved => x.to_vec(),
        Layout::ChannelMajor => {
            let mut out = vec![0.0; x.len()];
            for leg in 0..LEGS {
                for t in 0..FRAMES {
                    for ch in 0..FC {
                        out[leg * M + FRAMES * ch + t] = x[leg * M + FC * t + ch];
                    }
                }
            }
            out
        }
    }
}

/// The (leg, channel) index `9·leg + channel` of entry `i` of vec(X) in `layout`.
fn group_of(i: usize, layout: Layout) -> usize {
    let (leg, col) = (i / M, i % M);
    let ch = match layout {
        Layout::Interleaved => col % FC,
        Layout::ChannelMajor => col / FRAMES,
    };
    FC * leg + ch
}

#[test]
fn raw_reductions_follow_their_formulas() {
    let h = scripted_history();
    let g = genome(5400);
    let (w, b) = g.split_at(2700);
    for layout in [Layout::Interleaved, Layout::ChannelMajor] {
        let x = in_layout(h.as_slice(), layout);
        for red in [RawReduction::First54, RawReduction::Mean, RawReduction::Sum] {
            let mut c = cfg(Method::Raw);
            c.policy.raw_reduction = red;
            c.compression.layout = layout;
            let mut p = policy(&c);
            p.set_genome(&g).unwrap();
            let want: Vec<f64> = match red {
                // y_j = w_j x_j + b_j over the first 54 entries of vec(X).
                RawReduction::First54 => (0..GAIT).map(|j| w[j] * x[j] + b[j]).collect(),
                // y_g = s · Σ_{i ∈ g} (w_i x_i + b_i), s = 1/50 for the mean, 1 for the sum.
                _ => {
                    let mut y = vec![0.0; GAIT];
                    for i in 0..2700 {
                        y[group_of(i, layout)] += w[i] * x[i] + b[i];
                    }
                    if red == RawReduction::Mean {
                        y.iter_mut().for_each(|v| *v /= FRAMES as f64);
                    }
                    y
                }
            };
            assert_close(
                &gait_of(&mut p, &h),
                &want,
                &format!("raw {red:?} {layout:?}"),
            );
        }
    }
}

/// The orthonormal inverse 2D DCT of a k1×k2 gene block (zero elsewhere), N×M, by the sum
/// `W[i, k] = Σ_{u<k1, v<k2} g[k2·u + v] · basis_N(u, i) · basis_M(v, k)`.
fn naive_idct(g: &[f64], k1: usize, k2: usize) -> Vec<f64> {
    let mut w = vec![0.0; LEGS * M];
    for i in 0..LEGS {
        for k in 0..M {
            let mut s = 0.0;
            for u in 0..k1 {
                for v in 0..k2 {
                    s += g[k2 * u + v] * basis(LEGS, u, i) * basis(M, v, k);
                }
            }
            w[i * M + k] = s;
        }
    }
    w
}

fn weight_dct(red: RawReduction) -> Policy {
    let mut c = cfg(Method::WeightDct);
    c.policy.raw_reduction = red;
    policy(&c)
}

#[test]
fn weight_dct_is_the_inverse_dct_of_the_genes_reduced_over_frames() {
    let h = scripted_history();
    let x = h.as_slice();
    let g = genome(108);
    let (w, b) = (naive_idct(&g[..54], 6, 9), naive_idct(&g[54..], 6, 9));
    for red in [RawReduction::Mean, RawReduction::Sum] {
        let mut p = weight_dct(red);
        p.set_genome(&g).unwrap();
        let mut want = vec![0.0; GAIT];
        for i in 0..LEGS * M {
            want[group_of(i, Layout::Interleaved)] += w[i] * x[i] + b[i];
        }
        if red == RawReduction::Mean {
            want.iter_mut().for_each(|v| *v /= FRAMES as f64);
        }
        assert_close(&gait_of(&mut p, &h), &want, &format!("weight-dct {red:?}"));
    }
}

/// Why the arm barely moves (docs/ablations.md, Q4): with a zero history only the biases act,
/// and a DC bias gene `g_b[u, 0]` reaches gait parameter (leg, channel) as
/// `basis_6(u, leg) · √(1/450)`: the mean over 50 frames of a constant column basis `√(1/450)`.
#[test]
fn weight_dct_bias_reaches_the_gait_scaled_by_the_dc_basis() {
    let h = PoseHistory::new(LEGS, FC, FRAMES);
    let mut p = weight_dct(RawReduction::Mean);
    for u in 0..6 {
        let mut g = vec![0.0; 108];
        g[54 + 9 * u] = 1.0;
        p.set_genome(&g).unwrap();
        let want: Vec<f64> = (0..GAIT)
            .map(|j| basis(LEGS, u, j / FC) * (1.0 / 450.0_f64).sqrt())
            .collect();
        assert_close(&gait_of(&mut p, &h), &want, &format!("DC bias gene u={u}"));
    }
    // A bias gene with temporal index v = 1 averages over the frames to a small, non-zero
    // value: (1/50) Σ_t basis_450(1, 9t + c), far below the DC gene's √(1/450).
    let mut g = vec![0.0; 108];
    g[54 + 1] = 1.0;
    p.set_genome(&g).unwrap();
    let got = gait_of(&mut p, &h);
    for (j, y) in got.iter().enumerate() {
        let ch = j % FC;
        let avg: f64 = (0..FRAMES).map(|t| basis(M, 1, FC * t + ch)).sum::<f64>() / 50.0;
        let want = basis(LEGS, 0, j / FC) * avg;
        assert!((y - want).abs() < 1e-12, "v=1 gene, j={j}: {y} vs {want}");
        assert!(y.abs() < 0.1 * (1.0 / 2700.0_f64).sqrt(), "j={j}: {y}");
    }
}

#[test]
fn weight_dct_refuses_first54() {
    let robot = RobotLayout::load(&Config::default().sim).unwrap();
    let mut c = cfg(Method::WeightDct);
    c.policy.raw_reduction = RawReduction::First54;
    let msg = Policy::new(&c, &robot).err().unwrap().to_string();
    assert!(msg.contains("policy.raw_reduction"), "{msg}");
}

#[test]
fn conv_head_is_a_zero_padded_3x3_convolution_of_the_block() {
    let c = cfg(Method::Conv);
    let mut p = policy(&c);
    let g = genome(81 + 54);
    p.set_genome(&g).unwrap();
    let h = scripted_history();
    let coef = naive_dct_block(h.as_slice(), LEGS, M, 6, 9);
    // C padded with a ring of zeros: Cp[u + 1][v + 1] = C[u, v].
    let mut cp = [[0.0; 11]; 8];
    for u in 0..6 {
        for v in 0..9 {
            cp[u + 1][v + 1] = coef[9 * u + v];
        }
    }
    let mut want = vec![0.0; GAIT];
    for u in 0..6 {
        for v in 0..9 {
            let kern = &g[9 * v..9 * v + 9];
            let mut s = 0.0;
            for a in 0..3 {
                for bb in 0..3 {
                    // K_v[a, b] · C[u + a − 1, v + b − 1]
                    s += kern[3 * a + bb] * cp[u + a][v + bb];
                }
            }
            want[9 * u + v] = s + g[81 + 9 * u + v];
        }
    }
    assert_close(&gait_of(&mut p, &h), &want, "conv 6x9");
}

#[test]
fn conv_small_block_leaves_the_tail_to_the_biases() {
    let mut c = cfg(Method::Conv);
    c.compression.k2 = 4;
    let mut p = policy(&c);
    assert_eq!(p.genome_len(), 9 * 4 + 54);
    let mut g = vec![0.0; 9 * 4 + 54];
    // Only the centre taps: the head is then SCOPE's element-wise product with one weight per
    // block column.
    for v in 0..4 {
        g[9 * v + 4] = 0.5 + v as f64;
    }
    for (j, b) in g[36..].iter_mut().enumerate() {
        *b = j as f64 * 0.01;
    }
    p.set_genome(&g).unwrap();
    let h = scripted_history();
    let coef = naive_dct_block(h.as_slice(), LEGS, M, 6, 4);
    let want: Vec<f64> = (0..GAIT)
        .map(|j| {
            let bias = j as f64 * 0.01;
            if j < 24 {
                (0.5 + (j % 4) as f64) * coef[j] + bias
            } else {
                bias
            }
        })
        .collect();
    assert_close(&gait_of(&mut p, &h), &want, "conv 6x4");
}

#[test]
fn wrong_genome_length_is_an_error_naming_both_lengths() {
    for (method, len) in [
        (Method::Scope, 108),
        (Method::Raw, 5400),
        (Method::Conv, 135),
        (Method::OpenLoop, 54),
    ] {
        let mut p = policy(&cfg(method));
        let msg = p.set_genome(&[0.0; 5]).unwrap_err().to_string();
        assert!(
            msg.contains("genome") && msg.contains("5 genes") && msg.contains(&len.to_string()),
            "{method:?}: {msg}"
        );
    }
}
