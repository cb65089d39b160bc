//! Independent references for the tests: the DCT formulas evaluated literally, a tiny linear
//! solver, the scipy fixture reader and seeded random inputs.
#![allow(dead_code)]

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded random row-major matrix with entries in [-3, 3].
pub fn random(len: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..len).map(|_| rng.random_range(-3.0..3.0)).collect()
}

fn a(len: usize, u: usize) -> f64 {
    if u == 0 {
        (1.0 / len as f64).sqrt()
    } else {
        (2.0 / len as f64).sqrt()
    }
}

/// The 2D formula, term by term: O(N² M²).
pub fn naive_dct2(x: &[f64], n: usize, m: usize) -> Vec<f64> {
    let mut c = vec![0.0; n * m];
    for u in 0..n {
        for v in 0..m {
            let mut s = 0.0;
            for i in 0..n {
                for j in 0..m {
                    s += x[i * m + j]
                        * (PI * (2 * i + 1) as f64 * u as f64 / (2 * n) as f64).cos()
                        * (PI * (2 * j + 1) as f64 * v as f64 / (2 * m) as f64).cos();
                }
            }
            c[u * m + v] = a(n, u) * a(m, v) * s;
        }
    }
    c
}

/// The 1D orthonormal DCT-II formula of one vector.
pub fn naive_dct1(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|u| {
            a(n, u)
                * x.iter()
                    .enumerate()
                    .map(|(i, v)| v * (PI * (2 * i + 1) as f64 * u as f64 / (2 * n) as f64).cos())
                    .sum::<f64>()
        })
        .collect()
}

/// Applies [`naive_dct1`] along axis `axis` of a row-major tensor of shape `dims`.
pub fn naive_along_axis(x: &[f64], dims: &[usize], axis: usize) -> Vec<f64> {
    let len = dims[axis];
    let inner: usize = dims[axis + 1..].iter().product();
    let outer: usize = dims[..axis].iter().product();
    let mut out = x.to_vec();
    for o in 0..outer {
        for j in 0..inner {
            let fiber: Vec<f64> = (0..len).map(|i| x[(o * len + i) * inner + j]).collect();
            for (i, v) in naive_dct1(&fiber).into_iter().enumerate() {
                out[(o * len + i) * inner + j] = v;
            }
        }
    }
    out
}

/// The top-left corner `block` of a row-major tensor of shape `dims` (2 or 3 axes).
pub fn corner(c: &[f64], dims: &[usize], block: &[usize]) -> Vec<f64> {
    let mut out = Vec::new();
    match dims.len() {
        2 => {
            for u in 0..block[0] {
                for v in 0..block[1] {
                    out.push(c[u * dims[1] + v]);
                }
            }
        }
        3 => {
            for u in 0..block[0] {
                for v in 0..block[1] {
                    for w in 0..block[2] {
                        out.push(c[(u * dims[1] + v) * dims[2] + w]);
                    }
                }
            }
        }
        _ => unreachable!(),
    }
    out
}

/// `max |a - b| / max |b|` (0/0 counts as 0).
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "length");
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if err == 0.0 { 0.0 } else { err / scale }
}

/// Solves the dense system `a · z = b` (`a` is `n × n` row-major) by Gaussian elimination with
/// partial pivoting.
pub fn solve(mut a: Vec<f64>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))
            .unwrap();
        for k in 0..n {
            a.swap(col * n + k, piv * n + k);
        }
        b.swap(col, piv);
        for r in col + 1..n {
            let f = a[r * n + col] / a[col * n + col];
            for k in col..n {
                a[r * n + k] -= f * a[col * n + k];
            }
            b[r] -= f * b[col];
        }
    }
    let mut z = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r * n + k] * z[k]).sum();
        z[r] = (b[r] - s) / a[r * n + r];
    }
    z
}

/// One case of the scipy fixture.
#[derive(Debug)]
pub struct FixtureCase {
    pub name: String,
    pub dims: Vec<usize>,
    pub x: Vec<f64>,
    pub c: Vec<f64>,
    /// Reconstruction from a kept block: (block, values).
    pub recon: Option<(Vec<usize>, Vec<f64>)>,
}

fn nums(s: &str) -> Vec<f64> {
    s.split(' ').map(|t| t.parse::<f64>().unwrap()).collect()
}

/// Reads `tests/fixtures/scipy_dct.txt` (written by scripts/gen_dct_fixture.py).
pub fn fixture() -> Vec<FixtureCase> {
    let text = include_str!("../fixtures/scipy_dct.txt");
    let mut cases: Vec<FixtureCase> = Vec::new();
    for line in text.lines() {
        if line.starts_with('#') || line.is_empty() {
            continue;
        }
        let (tag, rest) = line.split_once(' ').unwrap();
        match tag {
            "case" => {
                let mut it = rest.split(' ');
                let name = it.next().unwrap().to_string();
                assert_eq!(it.next(), Some("dims"));
                let dims = it.map(|t| t.parse().unwrap()).collect();
                cases.push(FixtureCase {
                    name,
                    dims,
                    x: vec![],
                    c: vec![],
                    recon: None,
                });
            }
            "x" => cases.last_mut().unwrap().x = nums(rest),
            "c" => cases.last_mut().unwrap().c = nums(rest),
            "r" => {
                let case = cases.last_mut().unwrap();
                let d = case.dims.len();
                let v: Vec<&str> = rest.splitn(d + 1, ' ').collect();
                let block = v[..d].iter().map(|t| t.parse().unwrap()).collect();
                case.recon = Some((block, nums(v[d])));
            }
            other => panic!("unknown fixture tag {other}"),
        }
    }
    cases
}
