//! scope-dct against independent references: the literal formula, scipy, Parseval, round
//! trips, least squares and separability.
// Index loops mirror the formulas (C[u, v], X[x, y]) and read better than iterator chains here.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use scope_dct::*;

const PATHS: [Path; 3] = [Path::Auto, Path::Fft, Path::Partial];

/// Shapes covering the edge cases: single entries, single rows/columns, primes, powers of two
/// (rustdct's split-radix and butterflies) and the paper's input.
const SHAPES: [(usize, usize); 10] = [
    (1, 1),
    (1, 7),
    (9, 1),
    (2, 3),
    (7, 13),
    (16, 16),
    (5, 64),
    (3, 100),
    (11, 450),
    (6, 450),
];

/// Blocks to try for an N×M shape: the corner, the full block, one row, one column, and the
/// paper-like one.
fn blocks(n: usize, m: usize) -> Vec<(usize, usize)> {
    let mut b = vec![
        (1, 1),
        (n, m),
        (1, m),
        (n, 1),
        (n.div_ceil(2), m.div_ceil(3)),
    ];
    if n >= 6 && m >= 9 {
        b.push((6, 9));
    }
    b.sort_unstable();
    b.dedup();
    b
}

#[test]
fn matches_the_naive_formula_on_every_shape_block_and_path() {
    for (s, &(n, m)) in SHAPES.iter().enumerate() {
        let x = random(n * m, 100 + s as u64);
        let reference = naive_dct2(&x, n, m);
        for (k1, k2) in blocks(n, m) {
            let want = corner(&reference, &[n, m], &[k1, k2]);
            for path in PATHS {
                let mut plan = Dct2Plan::with_path(n, m, k1, k2, path).unwrap();
                let mut got = vec![0.0; k1 * k2];
                plan.process(&x, &mut got).unwrap();
                let e = rel_err(&got, &want);
                // The naive reference itself evaluates cos() of arguments up to ~πM and sums
                // N·M terms, so it carries ~1e-13 of its own error.
                assert!(e < 1e-11, "{n}x{m} -> {k1}x{k2} {path:?}: rel err {e:e}");
            }
        }
    }
}

#[test]
fn matches_scipy_fixture_to_1e_12() {
    let cases = fixture();
    assert!(cases.len() >= 8, "fixture incomplete");
    for case in &cases {
        let d = &case.dims;
        if d.len() == 2 {
            let (n, m) = (d[0], d[1]);
            for path in PATHS {
                let mut plan = Dct2Plan::with_path(n, m, n, m, path).unwrap();
                let mut c = vec![0.0; n * m];
                plan.process(&case.x, &mut c).unwrap();
                let e = rel_err(&c, &case.c);
                assert!(e <= 1e-12, "{} full {path:?}: {e:e}", case.name);
                if let Some((block, r)) = &case.recon {
                    let (k1, k2) = (block[0], block[1]);
                    let kept = corner(&case.c, d, block);
                    let mut inv = Idct2Plan::with_path(n, m, k1, k2, path).unwrap();
                    let mut got = vec![0.0; n * m];
                    inv.process(&kept, &mut got).unwrap();
                    let e = rel_err(&got, r);
                    assert!(e <= 1e-12, "{} recon {path:?}: {e:e}", case.name);
                }
            }
            if (n, m) == (6, 450) {
                // The paper's block through the default (auto) plan and the compressor.
                let mut plan = Dct2Plan::new(6, 450, 6, 9).unwrap();
                let mut c = vec![0.0; 54];
                plan.process(&case.x, &mut c).unwrap();
                let want = corner(&case.c, d, &[6, 9]);
                assert!(rel_err(&c, &want) <= 1e-12);
                // Every coefficient individually, relative to its own size where it is not tiny.
                for (g, w) in c.iter().zip(&want) {
                    assert!((g - w).abs() <= 1e-12 * w.abs().max(1e-3), "{g} vs {w}");
                }
            }
        } else {
            let dims = [d[0], d[1], d[2]];
            for path in PATHS {
                let mut plan = Dct2Plan3d::with_path(dims, dims, path).unwrap();
                let mut c = vec![0.0; case.c.len()];
                plan.process(&case.x, &mut c).unwrap();
                let e = rel_err(&c, &case.c);
                assert!(e <= 1e-12, "{} 3d {path:?}: {e:e}", case.name);
            }
            let (block, r) = case.recon.as_ref().unwrap();
            let b = [block[0], block[1], block[2]];
            let kept = corner(&case.c, d, block);
            let mut inv = Idct2Plan3d::new(dims, b).unwrap();
            let mut got = vec![0.0; r.len()];
            inv.process(&kept, &mut got).unwrap();
            assert!(rel_err(&got, r) <= 1e-12, "{} 3d recon", case.name);
        }
    }
}

#[test]
fn parseval_energy_is_preserved() {
    for (s, &(n, m)) in SHAPES.iter().enumerate() {
        let x = random(n * m, 200 + s as u64);
        for path in PATHS {
            let mut plan = Dct2Plan::with_path(n, m, n, m, path).unwrap();
            let mut c = vec![0.0; n * m];
            plan.process(&x, &mut c).unwrap();
            let (ec, ex) = (energy(&c), energy(&x));
            assert!(
                (ec - ex).abs() <= 1e-12 * ex,
                "{n}x{m} {path:?}: {ec} vs {ex}"
            );
        }
    }
}

#[test]
fn full_block_round_trip_is_exact() {
    for (s, &(n, m)) in SHAPES.iter().enumerate() {
        let x = random(n * m, 300 + s as u64);
        for path in PATHS {
            let mut fwd = Dct2Plan::with_path(n, m, n, m, path).unwrap();
            let mut inv = Idct2Plan::with_path(n, m, n, m, path).unwrap();
            let mut c = vec![0.0; n * m];
            let mut back = vec![0.0; n * m];
            fwd.process(&x, &mut c).unwrap();
            inv.process(&c, &mut back).unwrap();
            let e = rel_err(&back, &x);
            assert!(e < 1e-13, "{n}x{m} {path:?}: {e:e}");
        }
        // And the one-shot helpers.
        let back = idct2(&dct2(&x, n, m).unwrap(), n, m, n, m).unwrap();
        assert!(rel_err(&back, &x) < 1e-13);
    }
}

/// The reconstruction from a truncated block is the orthogonal projection of X onto the span
/// of the kept basis images d_u d_vᵀ: solve the normal equations of that least-squares problem
/// from scratch (basis images built from the naive formula) and compare.
#[test]
fn truncated_inverse_is_the_least_squares_projection() {
    for (s, &(n, m, k1, k2)) in [
        (5, 7, 2, 3),
        (6, 20, 6, 4),
        (1, 9, 1, 4),
        (8, 1, 3, 1),
        (4, 4, 4, 4),
    ]
    .iter()
    .enumerate()
    {
        let x = random(n * m, 400 + s as u64);
        // Basis images from the 1D formula applied to unit vectors (column u of D_Nᵀ etc.).
        let unit = |len: usize, i: usize| {
            let mut e = vec![0.0; len];
            e[i] = 1.0;
            e
        };
        // dn[u][x] = D_N[u, x]: the DCT of unit vector x, entry u.
        let dn: Vec<Vec<f64>> = (0..n).map(|i| naive_dct1(&unit(n, i))).collect();
        let dm: Vec<Vec<f64>> = (0..m).map(|j| naive_dct1(&unit(m, j))).collect();
        let p = k1 * k2;
        let design: Vec<Vec<f64>> = (0..p)
            .map(|b| {
                let (u, v) = (b / k2, b % k2);
                (0..n * m).map(|i| dn[i / m][u] * dm[i % m][v]).collect()
            })
            .collect();
        let mut ata = vec![0.0; p * p];
        let mut atb = vec![0.0; p];
        for a in 0..p {
            for b in 0..p {
                ata[a * p + b] = design[a].iter().zip(&design[b]).map(|(x, y)| x * y).sum();
            }
            atb[a] = design[a].iter().zip(&x).map(|(d, v)| d * v).sum();
        }
        let beta = solve(ata, atb);
        let projection: Vec<f64> = (0..n * m)
            .map(|i| (0..p).map(|b| beta[b] * design[b][i]).sum())
            .collect();

        let mut block = vec![0.0; p];
        Dct2Plan::new(n, m, k1, k2)
            .unwrap()
            .process(&x, &mut block)
            .unwrap();
        for path in PATHS {
            let mut inv = Idct2Plan::with_path(n, m, k1, k2, path).unwrap();
            let mut got = vec![0.0; n * m];
            inv.process(&block, &mut got).unwrap();
            let e = rel_err(&got, &projection);
            assert!(e < 1e-12, "{n}x{m} block {k1}x{k2} {path:?}: {e:e}");
        }
        // The least-squares coefficients are the DCT coefficients themselves.
        assert!(rel_err(&beta, &block) < 1e-12);
    }
}

#[test]
fn three_d_equals_separable_one_d_passes() {
    let cases = [
        ([1, 1, 1], [1, 1, 1]),
        ([3, 4, 5], [2, 4, 3]),
        ([6, 1, 9], [6, 1, 2]),
        ([2, 7, 1], [1, 3, 1]),
        ([4, 6, 50], [4, 6, 5]),
        ([5, 8, 16], [5, 8, 16]),
    ];
    for (s, (dims, block)) in cases.into_iter().enumerate() {
        let len: usize = dims.iter().product();
        let x = random(len, 500 + s as u64);
        let mut full = x.clone();
        for axis in 0..3 {
            full = naive_along_axis(&full, &dims, axis);
        }
        let want = corner(&full, &dims, &block);
        for path in PATHS {
            let mut plan = Dct2Plan3d::with_path(dims, block, path).unwrap();
            let mut got = vec![0.0; plan.output_len()];
            plan.process(&x, &mut got).unwrap();
            let e = rel_err(&got, &want);
            assert!(e < 1e-12, "{dims:?} -> {block:?} {path:?}: {e:e}");
        }
        // Full-block 3D round trip.
        let mut fwd = Dct2Plan3d::new(dims, dims).unwrap();
        let mut inv = Idct2Plan3d::new(dims, dims).unwrap();
        let mut c = vec![0.0; len];
        let mut back = vec![0.0; len];
        fwd.process(&x, &mut c).unwrap();
        inv.process(&c, &mut back).unwrap();
        assert!(rel_err(&back, &x) < 1e-13, "{dims:?} round trip");
    }
}

#[test]
fn a_plan_reused_on_many_inputs_matches_fresh_plans() {
    let (n, m, k1, k2) = (6, 450, 6, 9);
    for path in PATHS {
        let mut reused = Dct2Plan::with_path(n, m, k1, k2, path).unwrap();
        for seed in 0..5 {
            let x = random(n * m, 600 + seed);
            let mut a = vec![0.0; k1 * k2];
            let mut b = vec![0.0; k1 * k2];
            reused.process(&x, &mut a).unwrap();
            Dct2Plan::with_path(n, m, k1, k2, path)
                .unwrap()
                .process(&x, &mut b)
                .unwrap();
            assert_eq!(a, b, "{path:?} seed {seed}: stale state in a reused plan");
        }
    }
}

#[test]
fn the_paper_shape_uses_the_partial_path() {
    let plan = Dct2Plan::new(6, 450, 6, 9).unwrap();
    assert_eq!(plan.kernels().1, Kernel::Direct);
    // And a full transform of a long axis goes through the FFT.
    let plan = Dct2Plan::new(6, 450, 6, 450).unwrap();
    assert_eq!(plan.kernels().1, Kernel::Fft);
}

#[test]
fn energy_ratio_is_the_kept_share_and_monotone() {
    let (n, m) = (6, 450);
    let x = random(n * m, 700);
    let c = dct2(&x, n, m).unwrap();
    assert_eq!(retained_energy_ratio(&c, n, m, n, m).unwrap(), 1.0);
    let total = energy(&x);
    let mut prev = 0.0;
    for k2 in [1, 2, 9, 50, 449, 450] {
        for k1 in 1..=n {
            let rho = retained_energy_ratio(&c, n, m, k1, k2).unwrap();
            let direct = energy(&corner(&c, &[n, m], &[k1, k2])) / total;
            assert!((rho - direct).abs() < 1e-12, "rho({k1},{k2})");
            assert!((0.0..=1.0).contains(&rho));
            if k1 == n {
                assert!(rho >= prev, "rho must not decrease with k2");
                prev = rho;
            }
        }
    }
    assert_eq!(retained_energy_ratio(&[0.0; 12], 3, 4, 1, 1).unwrap(), 1.0);
}

#[test]
fn smallest_k2_is_minimal() {
    let (n, m) = (6, 450);
    // Smooth rows: energy concentrates in the low temporal frequencies.
    let x: Vec<f64> = (0..n * m)
        .map(|i| {
            ((i / m) as f64 + 1.0) * (0.02 * (i % m) as f64).sin() + 0.05 * ((i * 7919) % 13) as f64
        })
        .collect();
    let c = dct2(&x, n, m).unwrap();
    for k1 in [1, 3, 6] {
        for thr in [0.0, 0.5, 0.9, 0.95, 0.99] {
            let Ok((k2, rho)) = smallest_k2_for_ratio(&c, n, m, k1, thr) else {
                continue; // unreachable with few rows is legitimate; checked below for k1 = N
            };
            assert!(rho >= thr);
            assert_eq!(rho, retained_energy_ratio(&c, n, m, k1, k2).unwrap());
            if k2 > 1 {
                assert!(retained_energy_ratio(&c, n, m, k1, k2 - 1).unwrap() < thr);
            }
        }
    }
    for thr in [0.0, 0.3, 0.9, 0.999, 1.0] {
        assert!(
            smallest_k2_for_ratio(&c, n, m, n, thr).is_ok(),
            "k1 = N reaches {thr}"
        );
    }
    assert_eq!(smallest_k2_for_ratio(&c, n, m, n, 0.0).unwrap().0, 1);
}
