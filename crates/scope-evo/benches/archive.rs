//! The cost of one MAP-Elites evaluation's bookkeeping: an insertion into a grid archive (cell
//! index, compare, maybe replace) and the share of the variation step, on a 5⁶ = 15 625-cell
//! duty-factor-sized grid with 108-gene genomes, to set against a trial (a 5 s trial is about
//! 8 ms on the default physics).
//!
//!     cargo bench -p scope-evo --bench archive

use criterion::{Criterion, criterion_group, criterion_main};
use scope_evo::{Archive, Emitter, Evaluation, MapElites, MapElitesConfig, Optimizer};

fn bench(c: &mut Criterion) {
    let mut archive = Archive::grid(vec![5; 6], vec![[0.0, 1.0]; 6]).unwrap();
    let genome = vec![0.1; 108];
    let mut k = 0u64;
    c.bench_function("Archive::insert (6-D, 15 625 cells, 108 genes)", |b| {
        b.iter(|| {
            k = k
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let d: Vec<f64> = (0..6)
                .map(|i| ((k >> (8 * i)) & 0xff) as f64 / 255.0)
                .collect();
            archive.insert(&genome, (k >> 48) as f64, &d)
        })
    });
    let cfg = MapElitesConfig {
        bins: vec![5; 6],
        ranges: vec![[0.0, 1.0]; 6],
        emitter: Emitter::IsoLine {
            iso_sigma: 0.01,
            line_sigma: 0.2,
        },
        batch: 100,
        initial: 100,
        x0: 0.0,
        bounds: Some([-1.0, 1.0]),
        qd_offset: 0.0,
        cvt: None,
    };
    let mut me = MapElites::new(cfg, 108, 1).unwrap();
    let mut t = 0u64;
    c.bench_function("MapElites ask + tell of a batch of 100 (per batch)", |b| {
        b.iter(|| {
            let batch = me.ask().unwrap();
            let evals: Vec<Evaluation> = batch
                .genomes
                .iter()
                .map(|g| {
                    t += 1;
                    Evaluation {
                        fitness: g[0] + g[1],
                        descriptor: Some(g[..6].iter().map(|x| (x + 1.0) / 2.0).collect()),
                    }
                })
                .collect();
            me.tell_evaluations(&evals).unwrap();
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
