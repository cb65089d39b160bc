//! `cargo bench -p scope-dct`: the paper's 6×450 → 6×9 through the FFT path, the partial path,
//! the automatic plan and a naive dense matrix product, side by side; then the crossover between
//! the two paths over k2 for a few axis lengths (`cargo bench -p scope-dct -- crossover`), from
//! which the rule in the crate docs ("Choosing the path") was calibrated.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use scope_dct::{Compressor, Dct2Plan, Order, Path, Selection, basis_row};

fn input(n: usize, m: usize) -> Vec<f64> {
    (0..n * m)
        .map(|i| ((i / m) as f64 + 1.0) * (0.031 * (i % m) as f64).sin() + 1e-3 * (i % 17) as f64)
        .collect()
}

/// The textbook way: the full dense `D_N · X · D_Mᵀ` with precomputed basis matrices, then the
/// top-left block. `O(N·M·(N + M))`.
struct NaiveMatmul {
    n: usize,
    m: usize,
    k1: usize,
    k2: usize,
    dn: Vec<f64>,
    dm: Vec<f64>,
    t: Vec<f64>,
    full: Vec<f64>,
}

impl NaiveMatmul {
    fn new(n: usize, m: usize, k1: usize, k2: usize) -> Self {
        let dn = (0..n).flat_map(|u| basis_row(n, u)).collect();
        let dm = (0..m).flat_map(|v| basis_row(m, v)).collect();
        NaiveMatmul {
            n,
            m,
            k1,
            k2,
            dn,
            dm,
            t: vec![0.0; n * m],
            full: vec![0.0; n * m],
        }
    }

    fn process(&mut self, x: &[f64], out: &mut [f64]) {
        let (n, m) = (self.n, self.m);
        // T = D_N · X
        for u in 0..n {
            for y in 0..m {
                let mut s = 0.0;
                for i in 0..n {
                    s += self.dn[u * n + i] * x[i * m + y];
                }
                self.t[u * m + y] = s;
            }
        }
        // C = T · D_Mᵀ
        for u in 0..n {
            for v in 0..m {
                let mut s = 0.0;
                for y in 0..m {
                    s += self.t[u * m + y] * self.dm[v * m + y];
                }
                self.full[u * m + v] = s;
            }
        }
        for u in 0..self.k1 {
            out[u * self.k2..(u + 1) * self.k2].copy_from_slice(&self.full[u * m..u * m + self.k2]);
        }
    }
}

fn paper(c: &mut Criterion) {
    let (n, m, k1, k2) = (6, 450, 6, 9);
    let x = input(n, m);
    let mut out = vec![0.0; k1 * k2];
    let mut g = c.benchmark_group("paper_6x450_to_6x9");
    for (name, path) in [
        ("fft", Path::Fft),
        ("partial", Path::Partial),
        ("auto", Path::Auto),
    ] {
        let mut plan = Dct2Plan::with_path(n, m, k1, k2, path).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| plan.process(black_box(&x), black_box(&mut out)).unwrap())
        });
    }
    let mut comp = Compressor::new(n, m, k1, k2, Selection::Block, Order::RowMajor).unwrap();
    g.bench_function("compressor_block", |b| {
        b.iter(|| comp.compress(black_box(&x), black_box(&mut out)).unwrap())
    });
    let mut naive = NaiveMatmul::new(n, m, k1, k2);
    g.bench_function("naive_matmul", |b| {
        b.iter(|| naive.process(black_box(&x), black_box(&mut out)))
    });
    g.finish();
}

fn crossover(c: &mut Criterion) {
    let mut g = c.benchmark_group("crossover");
    g.warm_up_time(Duration::from_millis(300));
    g.measurement_time(Duration::from_millis(700));
    g.sample_size(20);
    for m in [64usize, 450, 2048] {
        let n = 6;
        let x = input(n, m);
        for k2 in [1usize, 4, 9, 16, 24, 32, 48, 64] {
            if k2 > m {
                continue;
            }
            let mut out = vec![0.0; n * k2];
            for (name, path) in [("fft", Path::Fft), ("partial", Path::Partial)] {
                let mut plan = Dct2Plan::with_path(n, m, n, k2, path).unwrap();
                g.bench_with_input(
                    BenchmarkId::new(format!("{name}/6x{m}"), k2),
                    &k2,
                    |b, _| b.iter(|| plan.process(black_box(&x), black_box(&mut out)).unwrap()),
                );
            }
        }
    }
    g.finish();
}

criterion_group!(benches, paper, crossover);
criterion_main!(benches);
