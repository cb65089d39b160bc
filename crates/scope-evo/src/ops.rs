//! The GA's operators as small pure functions, each testable against a hand-computed case.
//!
//! Randomness enters only through the `rng` argument; everything else is deterministic. The
//! functions with preconditions (lengths, ranges) panic when they are violated: they are
//! programmer-facing building blocks, and [`SteadyStateGa`](crate::SteadyStateGa) validates user
//! input before calling them.

use std::cmp::Ordering;

use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// One initial genome: `len` genes, each `low + (high − low)·u` with `u` uniform in `[0, 1)`
/// (53-bit), clamped to `high` so rounding cannot leave `[low, high]`.
pub fn init_genome<R: Rng + ?Sized>(rng: &mut R, len: usize, low: f64, high: f64) -> Vec<f64> {
    let span = high - low;
    (0..len)
        .map(|_| {
            let u: f64 = rng.random();
            (low + span * u).min(high)
        })
        .collect()
}

/// `k` distinct indices drawn uniformly from `0..population`, in draw order (a partial
/// Fisher–Yates shuffle: draw `i` swaps position `i` with a uniform position in `i..population`).
///
/// # Panics
/// If `k > population`.
pub fn select_tournament<R: Rng + ?Sized>(rng: &mut R, population: usize, k: usize) -> Vec<usize> {
    assert!(k <= population, "tournament of {k} from {population}");
    let mut idx: Vec<usize> = (0..population).collect();
    for i in 0..k {
        let j = rng.random_range(i..population);
        idx.swap(i, j);
    }
    idx.truncate(k);
    idx
}

/// The tournament's indices sorted best first: by fitness descending, ties (including
/// `-0.0 == 0.0`) broken by the lower population index, so the ranking is deterministic.
///
/// `fitness[i]` is the fitness of population slot `i`; it must not hold NaN (the GA rejects NaN
/// in `tell`).
pub fn rank_tournament(indices: &[usize], fitness: &[f64]) -> Vec<usize> {
    let mut ranked = indices.to_vec();
    ranked.sort_by(|&a, &b| {
        fitness[b]
            .partial_cmp(&fitness[a])
            .unwrap_or(Ordering::Equal)
            .then(a.cmp(&b))
    });
    ranked
}

/// The crossover cut, uniform in `[1, len − 1]`, so each child takes at least one gene from
/// each parent.
///
/// # Panics
/// If `len < 2`.
pub fn draw_cut<R: Rng + ?Sized>(rng: &mut R, len: usize) -> usize {
    assert!(len >= 2, "crossover needs at least 2 genes, got {len}");
    rng.random_range(1..len)
}

/// Single-point crossover at `cut`: child A = `p1[..cut] ++ p2[cut..]`,
/// child B = `p2[..cut] ++ p1[cut..]`.
///
/// # Panics
/// If the parents differ in length or `cut > len`.
pub fn crossover(p1: &[f64], p2: &[f64], cut: usize) -> (Vec<f64>, Vec<f64>) {
    assert_eq!(p1.len(), p2.len(), "parents of different lengths");
    assert!(
        cut <= p1.len(),
        "cut {cut} beyond genome length {}",
        p1.len()
    );
    let a = [&p1[..cut], &p2[cut..]].concat();
    let b = [&p2[..cut], &p1[cut..]].concat();
    (a, b)
}

/// One mutated gene: `genome[gene] += delta`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mutation {
    /// Index of the mutated gene.
    pub gene: usize,
    /// The Gaussian step added to it, `σ·z` with `z ~ N(0, 1)`.
    pub delta: f64,
}

/// Draws the mutations of one genome of `len` genes: for each gene in order, one uniform
/// `u ∈ [0, 1)`; if `u < rate` the gene mutates by `delta = sigma·z`, `z ~ N(0, 1)` (one more
/// draw). So rate 0 never mutates, rate 1 always does, and sigma 0 gives deltas of exactly 0.
///
/// The mask (the `gene` fields) and the deltas are returned rather than applied so that they can
/// be logged and checked; apply them with [`apply_mutations`].
pub fn draw_mutations<R: Rng + ?Sized>(
    rng: &mut R,
    len: usize,
    rate: f64,
    sigma: f64,
) -> Vec<Mutation> {
    let mut out = Vec::new();
    for gene in 0..len {
        let u: f64 = rng.random();
        if u < rate {
            let z: f64 = rng.sample(StandardNormal);
            out.push(Mutation {
                gene,
                delta: sigma * z,
            });
        }
    }
    out
}

/// Applies `mutations` to `genome` (`genome[m.gene] += m.delta`).
///
/// # Panics
/// If a mutation's gene index is out of range.
pub fn apply_mutations(genome: &mut [f64], mutations: &[Mutation]) {
    for m in mutations {
        genome[m.gene] += m.delta;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn rng() -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(7)
    }

    #[test]
    fn init_genes_in_range() {
        let g = init_genome(&mut rng(), 10_000, -0.25, 3.0);
        assert!(g.iter().all(|&x| (-0.25..=3.0).contains(&x)));
        // Uniform: mean ≈ 1.375, sd of the mean = 3.25/sqrt(12·10⁴) ≈ 0.0094.
        let mean = g.iter().sum::<f64>() / g.len() as f64;
        assert!((mean - 1.375).abs() < 0.05, "mean {mean}");
        // It covers the range, not a corner of it.
        assert!(g.iter().cloned().fold(f64::INFINITY, f64::min) < -0.2);
        assert!(g.iter().cloned().fold(f64::NEG_INFINITY, f64::max) > 2.95);
    }

    #[test]
    fn tournament_is_distinct_and_in_range() {
        let mut r = rng();
        for _ in 0..1000 {
            let t = select_tournament(&mut r, 7, 5);
            assert_eq!(t.len(), 5);
            assert!(t.iter().all(|&i| i < 7));
            let mut s = t.clone();
            s.sort();
            s.dedup();
            assert_eq!(s.len(), 5, "duplicates in {t:?}");
        }
        // k == population is a permutation.
        let mut t = select_tournament(&mut r, 6, 6);
        t.sort();
        assert_eq!(t, vec![0, 1, 2, 3, 4, 5]);
    }

    #[test]
    fn tournament_is_uniform() {
        // Each index of 10 should appear in a 5-tournament with probability 1/2.
        let mut r = rng();
        let mut counts = [0u32; 10];
        let n = 20_000;
        for _ in 0..n {
            for i in select_tournament(&mut r, 10, 5) {
                counts[i] += 1;
            }
        }
        // Binomial(20000, 0.5): sd ≈ 71; allow 5 sd.
        for c in counts {
            assert!((c as f64 - 10_000.0).abs() < 355.0, "{counts:?}");
        }
    }

    #[test]
    fn ranking_by_hand() {
        //            0    1    2    3    4    5    6
        let f = [0.5, 3.0, -1.0, 3.0, 2.0, 0.0, -0.0];
        // 1 and 3 tie at 3.0: lower index first. 5 and 6 tie (0.0 == -0.0): 5 first.
        assert_eq!(rank_tournament(&[4, 3, 2, 1, 0], &f), vec![1, 3, 4, 0, 2]);
        assert_eq!(rank_tournament(&[6, 2, 5, 0], &f), vec![0, 5, 6, 2]);
        // Parents = ranked[0..2], targets = worst then second worst.
        let r = rank_tournament(&[4, 3, 2, 1, 0], &f);
        assert_eq!([r[0], r[1]], [1, 3]);
        assert_eq!([r[4], r[3]], [2, 0]);
    }

    #[test]
    fn cut_in_range_and_covers_all() {
        let mut r = rng();
        let mut seen = [false; 5];
        for _ in 0..500 {
            let c = draw_cut(&mut r, 5);
            assert!((1..=4).contains(&c));
            seen[c] = true;
        }
        assert_eq!(seen, [false, true, true, true, true]);
        assert_eq!(draw_cut(&mut r, 2), 1);
    }

    #[test]
    fn crossover_by_hand() {
        let p1 = [1.0, 2.0, 3.0, 4.0, 5.0];
        let p2 = [10.0, 20.0, 30.0, 40.0, 50.0];
        let (a, b) = crossover(&p1, &p2, 2);
        assert_eq!(a, vec![1.0, 2.0, 30.0, 40.0, 50.0]);
        assert_eq!(b, vec![10.0, 20.0, 3.0, 4.0, 5.0]);
        let (a, b) = crossover(&p1, &p2, 4);
        assert_eq!(a, vec![1.0, 2.0, 3.0, 4.0, 50.0]);
        assert_eq!(b, vec![10.0, 20.0, 30.0, 40.0, 5.0]);
        let (a, b) = crossover(&p1, &p2, 1);
        assert_eq!(a, vec![1.0, 20.0, 30.0, 40.0, 50.0]);
        assert_eq!(b, vec![10.0, 2.0, 3.0, 4.0, 5.0]);
    }

    #[test]
    fn mutation_rate_zero_never_mutates() {
        assert!(draw_mutations(&mut rng(), 10_000, 0.0, 0.5).is_empty());
    }

    #[test]
    fn mutation_rate_one_mutates_every_gene() {
        let m = draw_mutations(&mut rng(), 1000, 1.0, 0.5);
        let genes: Vec<usize> = m.iter().map(|m| m.gene).collect();
        assert_eq!(genes, (0..1000).collect::<Vec<_>>());
        // Deltas ~ N(0, 0.5²): sample sd within 10% (sd of the sd estimate ≈ 2.2%).
        let sd = (m.iter().map(|m| m.delta * m.delta).sum::<f64>() / 1000.0).sqrt();
        assert!((sd - 0.5).abs() < 0.05, "sd {sd}");
    }

    #[test]
    fn mutation_sigma_zero_leaves_genome_unchanged() {
        let m = draw_mutations(&mut rng(), 100, 1.0, 0.0);
        assert_eq!(m.len(), 100);
        let orig: Vec<f64> = (0..100).map(|i| i as f64 * 0.1 - 3.0).collect();
        let mut g = orig.clone();
        apply_mutations(&mut g, &m);
        assert_eq!(g, orig);
    }

    #[test]
    fn mutation_rate_is_respected() {
        // rate 0.1 over 20000 genes: Binomial mean 2000, sd ≈ 42; allow 5 sd.
        let m = draw_mutations(&mut rng(), 20_000, 0.1, 1.0);
        assert!((m.len() as f64 - 2000.0).abs() < 210.0, "{}", m.len());
        assert!(m.windows(2).all(|w| w[0].gene < w[1].gene));
    }

    #[test]
    fn apply_mutations_by_hand() {
        let mut g = vec![1.0, 2.0, 3.0];
        apply_mutations(
            &mut g,
            &[
                Mutation {
                    gene: 1,
                    delta: 0.5,
                },
                Mutation {
                    gene: 2,
                    delta: -4.0,
                },
            ],
        );
        assert_eq!(g, vec![1.0, 2.5, -1.0]);
    }
}
