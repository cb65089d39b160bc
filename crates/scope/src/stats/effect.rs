//! Effect sizes (Cliff's delta, Vargha–Delaney A12) and a seeded bootstrap confidence interval
//! of the difference in medians.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::descriptive::quantile_sorted;
use super::{StatsError, check, sorted};

/// Counts (pairs with aᵢ > bⱼ, pairs with aᵢ < bⱼ) in O((n₁ + n₂) log n₂) by binary search in
/// the sorted `b`.
fn dominance_counts(a: &[f64], b: &[f64]) -> (u64, u64) {
    let b = sorted(b);
    let (mut greater, mut less) = (0u64, 0u64);
    for &x in a {
        greater += b.partition_point(|&y| y < x) as u64;
        less += (b.len() - b.partition_point(|&y| y <= x)) as u64;
    }
    (greater, less)
}

/// Cliff's delta, `δ = (#{aᵢ > bⱼ} − #{aᵢ < bⱼ}) / (n₁n₂)` over all pairs, in [−1, 1]:
/// +1 when every value of `a` beats every value of `b`. Equal to 2·U₁/(n₁n₂) − 1.
/// Conventional magnitude thresholds (Romano et al. 2006): |δ| < 0.147 negligible, < 0.33
/// small, < 0.474 medium, else large.
pub fn cliffs_delta(a: &[f64], b: &[f64]) -> Result<f64, StatsError> {
    check("first sample", a, 1)?;
    check("second sample", b, 1)?;
    let (g, l) = dominance_counts(a, b);
    Ok((g as f64 - l as f64) / (a.len() as f64 * b.len() as f64))
}

/// Vargha–Delaney A12, `A = (#{aᵢ > bⱼ} + ½·#{aᵢ = bⱼ}) / (n₁n₂)`: the probability that a random
/// value of `a` beats a random value of `b`, ties counting half; `A = (δ + 1)/2 = U₁/(n₁n₂)`.
/// 0.5 means no effect; thresholds 0.56 / 0.64 / 0.71 for small / medium / large.
pub fn vargha_delaney_a12(a: &[f64], b: &[f64]) -> Result<f64, StatsError> {
    Ok((cliffs_delta(a, b)? + 1.0) / 2.0)
}

/// A bootstrap confidence interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BootstrapCi {
    /// The statistic on the original samples.
    pub estimate: f64,
    /// Lower end of the interval.
    pub lo: f64,
    /// Upper end of the interval.
    pub hi: f64,
    /// Confidence level, e.g. 0.95.
    pub level: f64,
    /// Number of bootstrap resamples.
    pub resamples: usize,
    /// Seed of the ChaCha8 stream that drew them.
    pub seed: u64,
}

/// Percentile bootstrap CI of `median(a) − median(b)`.
///
/// Each of the `resamples` rounds draws n₁ values from `a` and n₂ from `b` uniformly with
/// replacement (independently: the samples are not paired) from one `ChaCha8Rng` seeded with
/// `seed`, and records the difference of their medians; the interval is the
/// ((1 − level)/2, (1 + level)/2) quantiles of those differences (linear interpolation, as
/// numpy's `percentile`). Deterministic for a given seed. Needs `resamples ≥ 1`.
pub fn bootstrap_median_diff_ci(
    a: &[f64],
    b: &[f64],
    resamples: usize,
    level: f64,
    seed: u64,
) -> Result<BootstrapCi, StatsError> {
    bootstrap_medians(a, b, resamples, level, seed, |ma, mb| ma - mb)
}

/// Percentile bootstrap CI of the ratio of medians `median(a) / median(b)`: the same resamples
/// as [`bootstrap_median_diff_ci`] for the same seed (the same index draws), with the ratio of
/// each round's medians in place of their difference. Both samples must be strictly positive
/// (distances of a walking gait), so that every resampled ratio is finite and positive.
pub fn bootstrap_median_ratio_ci(
    a: &[f64],
    b: &[f64],
    resamples: usize,
    level: f64,
    seed: u64,
) -> Result<BootstrapCi, StatsError> {
    for (what, v) in [("first sample", a), ("second sample", b)] {
        if let Some(x) = v.iter().find(|x| x.is_nan() || **x <= 0.0) {
            return Err(StatsError::OutOfRange {
                what,
                value: x.to_string(),
                allowed: "values > 0 for a ratio of medians",
            });
        }
    }
    bootstrap_medians(a, b, resamples, level, seed, |ma, mb| ma / mb)
}

/// The percentile bootstrap of `stat(median(a*), median(b*))` over independent resamples.
fn bootstrap_medians(
    a: &[f64],
    b: &[f64],
    resamples: usize,
    level: f64,
    seed: u64,
    stat: impl Fn(f64, f64) -> f64,
) -> Result<BootstrapCi, StatsError> {
    check("first sample", a, 1)?;
    check("second sample", b, 1)?;
    if resamples == 0 {
        return Err(StatsError::OutOfRange {
            what: "bootstrap resamples",
            value: "0".into(),
            allowed: "at least 1",
        });
    }
    if !(level > 0.0 && level < 1.0) {
        return Err(StatsError::OutOfRange {
            what: "confidence level",
            value: level.to_string(),
            allowed: "strictly between 0 and 1",
        });
    }
    let estimate = stat(
        quantile_sorted(&sorted(a), 0.5),
        quantile_sorted(&sorted(b), 0.5),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut buf_a = vec![0.0; a.len()];
    let mut buf_b = vec![0.0; b.len()];
    let mut values = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        for v in buf_a.iter_mut() {
            *v = a[rng.random_range(0..a.len())];
        }
        for v in buf_b.iter_mut() {
            *v = b[rng.random_range(0..b.len())];
        }
        values.push(stat(
            median_in_place(&mut buf_a),
            median_in_place(&mut buf_b),
        ));
    }
    values.sort_by(f64::total_cmp);
    Ok(BootstrapCi {
        estimate,
        lo: quantile_sorted(&values, (1.0 - level) / 2.0),
        hi: quantile_sorted(&values, (1.0 + level) / 2.0),
        level,
        resamples,
        seed,
    })
}

/// The median of a non-empty buffer by selection (O(n)); reorders the buffer.
fn median_in_place(v: &mut [f64]) -> f64 {
    let n = v.len();
    let mid = n / 2;
    let (_, &mut upper, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    if n % 2 == 1 {
        upper
    } else {
        // The lower middle value is the largest of the left part.
        let lower = v[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lower + upper) / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_by_selection_matches_sorting() {
        for v in [
            vec![3.0, 1.0, 2.0],
            vec![4.0, 1.0, 3.0, 2.0],
            vec![5.0],
            vec![2.0, 2.0],
        ] {
            let want = quantile_sorted(&sorted(&v), 0.5);
            assert_eq!(median_in_place(&mut v.clone()), want, "{v:?}");
        }
    }

    #[test]
    fn bootstrap_is_deterministic_and_brackets_a_clear_shift() {
        let a: Vec<f64> = (0..30).map(|i| 10.0 + (i % 7) as f64).collect();
        let b: Vec<f64> = (0..30).map(|i| (i % 5) as f64).collect();
        let r1 = bootstrap_median_diff_ci(&a, &b, 2000, 0.95, 7).unwrap();
        let r2 = bootstrap_median_diff_ci(&a, &b, 2000, 0.95, 7).unwrap();
        assert_eq!(r1, r2);
        assert_eq!(r1.estimate, 13.0 - 2.0);
        assert!(r1.lo <= r1.estimate && r1.estimate <= r1.hi, "{r1:?}");
        assert!(r1.lo > 5.0, "{r1:?}");
        let r3 = bootstrap_median_diff_ci(&a, &b, 2000, 0.95, 8).unwrap();
        assert_ne!(r1, r3, "the seed must matter");
        assert!(bootstrap_median_diff_ci(&a, &b, 0, 0.95, 7).is_err());
    }

    #[test]
    fn ratio_ci_scales_with_the_first_sample_and_matches_the_log_difference() {
        // The same seed draws the same indices, so scaling `a` by k scales every resampled
        // ratio by k (exactly, for a power of two), and the estimate is the ratio of medians.
        let a: Vec<f64> = (0..20).map(|i| 12.0 + (i % 6) as f64 * 0.7).collect();
        let b: Vec<f64> = (0..20).map(|i| 9.0 + (i % 4) as f64 * 0.9).collect();
        let r = bootstrap_median_ratio_ci(&a, &b, 4000, 0.95, 3).unwrap();
        let ma = quantile_sorted(&sorted(&a), 0.5);
        let mb = quantile_sorted(&sorted(&b), 0.5);
        assert_eq!(r.estimate, ma / mb);
        assert!(r.lo < r.estimate && r.estimate < r.hi, "{r:?}");
        let a4: Vec<f64> = a.iter().map(|x| x * 4.0).collect();
        let r4 = bootstrap_median_ratio_ci(&a4, &b, 4000, 0.95, 3).unwrap();
        assert_eq!((r4.lo, r4.hi), (r.lo * 4.0, r.hi * 4.0));
        // A ratio is a difference of logs: the log-ratio interval equals the difference
        // interval of the logged samples (log is monotone, so medians and quantiles commute
        // with it up to the interpolation between two order statistics; n is even here, so
        // check only that the intervals nest within a small tolerance).
        let la: Vec<f64> = a.iter().map(|x| x.ln()).collect();
        let lb: Vec<f64> = b.iter().map(|x| x.ln()).collect();
        let d = bootstrap_median_diff_ci(&la, &lb, 4000, 0.95, 3).unwrap();
        assert!(
            (d.lo - r.lo.ln()).abs() < 0.02 && (d.hi - r.hi.ln()).abs() < 0.02,
            "{d:?} {r:?}"
        );
        assert!(bootstrap_median_ratio_ci(&a, &[1.0, 0.0], 10, 0.95, 3).is_err());
    }

    #[test]
    fn a12_is_probability_of_superiority() {
        // a = [1, 2], b = [2]: pairs (1<2), (2=2): A = (0 + 0.5)/2 = 0.25, δ = -0.5.
        assert_eq!(vargha_delaney_a12(&[1.0, 2.0], &[2.0]).unwrap(), 0.25);
        assert_eq!(cliffs_delta(&[1.0, 2.0], &[2.0]).unwrap(), -0.5);
    }
}
