//! Descriptive statistics: mean, standard deviation, quantiles, and the t confidence interval of
//! the mean.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

use super::{StatsError, check, sorted};

/// Arithmetic mean, `x̄ = Σ xᵢ / n`. Needs n ≥ 1.
pub fn mean(xs: &[f64]) -> Result<f64, StatsError> {
    check("mean", xs, 1)?;
    Ok(xs.iter().sum::<f64>() / xs.len() as f64)
}

/// Sample standard deviation with Bessel's correction,
/// `s = sqrt(Σ (xᵢ − x̄)² / (n − 1))` (numpy `std(ddof=1)`). Needs n ≥ 2.
pub fn sd(xs: &[f64]) -> Result<f64, StatsError> {
    check("standard deviation", xs, 2)?;
    let m = mean(xs)?;
    let ss: f64 = xs.iter().map(|x| (x - m) * (x - m)).sum();
    Ok((ss / (xs.len() - 1) as f64).sqrt())
}

/// The `p`-quantile (0 ≤ p ≤ 1) by linear interpolation between order statistics: numpy's
/// default (`method="linear"`, Hyndman & Fan type 7). With the sorted sample x₍₀₎ ≤ … ≤ x₍ₙ₋₁₎,
/// `h = (n − 1)·p`, `Q(p) = x₍⌊h⌋₎ + (h − ⌊h⌋)·(x₍⌊h⌋+1₎ − x₍⌊h⌋₎)`.
pub fn quantile(xs: &[f64], p: f64) -> Result<f64, StatsError> {
    check("quantile", xs, 1)?;
    if !(0.0..=1.0).contains(&p) {
        return Err(StatsError::OutOfRange {
            what: "quantile probability",
            value: p.to_string(),
            allowed: "0 to 1",
        });
    }
    Ok(quantile_sorted(&sorted(xs), p))
}

/// [`quantile`] on an already sorted, non-empty slice.
pub(crate) fn quantile_sorted(s: &[f64], p: f64) -> f64 {
    let h = (s.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(s.len() - 1);
    s[lo] + (h - lo as f64) * (s[hi] - s[lo])
}

/// The median, [`quantile`] at p = 0.5 (the mean of the two middle values for even n).
pub fn median(xs: &[f64]) -> Result<f64, StatsError> {
    quantile(xs, 0.5)
}

/// Two-sided confidence interval of the mean at `level` (e.g. 0.95) from Student's t:
/// `x̄ ± t₍₁₊level₎/₂, ₙ₋₁ · s / √n`. Needs n ≥ 2 (with one value there is no spread estimate).
pub fn mean_ci(xs: &[f64], level: f64) -> Result<(f64, f64), StatsError> {
    check("confidence interval of the mean", xs, 2)?;
    if !(level > 0.0 && level < 1.0) {
        return Err(StatsError::OutOfRange {
            what: "confidence level",
            value: level.to_string(),
            allowed: "strictly between 0 and 1",
        });
    }
    let n = xs.len() as f64;
    let m = mean(xs)?;
    let half = t_quantile((1.0 + level) / 2.0, n - 1.0) * sd(xs)? / n.sqrt();
    Ok((m - half, m + half))
}

/// The `p`-quantile of Student's t with `df` degrees of freedom (df ≥ 1).
pub(crate) fn t_quantile(p: f64, df: f64) -> f64 {
    match StudentsT::new(0.0, 1.0, df) {
        Ok(t) => t.inverse_cdf(p),
        // Unreachable for df ≥ 1 (the only callers); NaN rather than a panic.
        Err(_) => f64::NAN,
    }
}

/// A descriptive summary of one sample, as printed in the report and `stats.json`.
///
/// Quantiles use numpy's default linear definition ([`quantile`]); `sd` and `ci95` are `None`
/// when n = 1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1 denominator).
    pub sd: Option<f64>,
    /// Smallest value.
    pub min: f64,
    /// First quartile (p = 0.25).
    pub q1: f64,
    /// Median (p = 0.5).
    pub median: f64,
    /// Third quartile (p = 0.75).
    pub q3: f64,
    /// Largest value.
    pub max: f64,
    /// Interquartile range, q3 − q1.
    pub iqr: f64,
    /// 95% Student-t confidence interval of the mean, `[lo, hi]`.
    pub ci95: Option<[f64; 2]>,
}

/// Summarises a sample (n ≥ 1): see [`Summary`].
pub fn describe(xs: &[f64]) -> Result<Summary, StatsError> {
    check("summary", xs, 1)?;
    let s = sorted(xs);
    let q1 = quantile_sorted(&s, 0.25);
    let q3 = quantile_sorted(&s, 0.75);
    let (sd, ci95) = if xs.len() >= 2 {
        let (lo, hi) = mean_ci(xs, 0.95)?;
        (Some(sd(xs)?), Some([lo, hi]))
    } else {
        (None, None)
    };
    Ok(Summary {
        n: xs.len(),
        mean: mean(xs)?,
        sd,
        min: s[0],
        q1,
        median: quantile_sorted(&s, 0.5),
        q3,
        max: s[s.len() - 1],
        iqr: q3 - q1,
        ci95,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_matches_hand_computed_linear_interpolation() {
        // Sorted 1,2,4,8: h = 3p. p=0.25 -> h=0.75 -> 1 + 0.75*(2-1) = 1.75.
        let xs = [8.0, 1.0, 4.0, 2.0];
        assert_eq!(quantile(&xs, 0.25).unwrap(), 1.75);
        assert_eq!(median(&xs).unwrap(), 3.0);
        assert_eq!(quantile(&xs, 1.0).unwrap(), 8.0);
        assert_eq!(quantile(&xs, 0.0).unwrap(), 1.0);
        assert!(quantile(&xs, 1.5).is_err());
    }

    #[test]
    fn single_value_has_no_spread() {
        let s = describe(&[2.5]).unwrap();
        assert_eq!((s.mean, s.median, s.iqr), (2.5, 2.5, 0.0));
        assert_eq!((s.sd, s.ci95), (None, None));
        assert!(sd(&[1.0]).is_err());
    }

    #[test]
    fn non_finite_values_are_rejected_with_their_position() {
        let err = mean(&[1.0, f64::NAN]).unwrap_err();
        assert!(
            matches!(err, StatsError::NonFinite { index: 1, .. }),
            "{err}"
        );
        assert!(describe(&[]).is_err());
    }
}
