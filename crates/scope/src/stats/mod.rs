//! Statistics for comparing evolutionary runs: descriptive summaries, the Mann–Whitney U test
//! (matching `scipy.stats.mannwhitneyu`), effect sizes, a seeded bootstrap, curve measures, and
//! the Holm–Bonferroni adjustment for multiple comparisons.
//!
//! Everything here is a pure function of its inputs (the bootstrap of its seed too), so the
//! report is reproducible. Inputs must be finite: a NaN or an infinity is an error naming the
//! sample and position, never a silently wrong answer.

mod curves;
mod descriptive;
mod effect;
mod holm;
mod mann_whitney;

pub use curves::{first_above, moving_average, overtake_generation, trapezoid_auc};
pub(crate) use descriptive::quantile_sorted;
pub use descriptive::{Summary, describe, mean, mean_ci, median, quantile, sd};
pub use effect::{
    BootstrapCi, bootstrap_median_diff_ci, bootstrap_median_ratio_ci, cliffs_delta,
    vargha_delaney_a12,
};
pub use holm::holm;
pub use mann_whitney::{Alternative, MannWhitney, Method, exact_u_counts, mann_whitney_u};

/// What can go wrong in a statistic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    /// A sample had fewer values than the statistic needs.
    #[error("{what}: needs at least {needed} value(s), got {got}")]
    TooFew {
        /// Which sample or statistic.
        what: &'static str,
        /// Values needed.
        needed: usize,
        /// Values given.
        got: usize,
    },
    /// A value was NaN or infinite.
    #[error("{what}: value {index} is {value}, expected a finite number")]
    NonFinite {
        /// Which sample.
        what: &'static str,
        /// 0-based position in the sample.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// An argument outside its allowed range.
    #[error("{what} = {value} is out of range ({allowed})")]
    OutOfRange {
        /// Which argument.
        what: &'static str,
        /// Its value, formatted.
        value: String,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The exact null distribution of U is too large for exact 128-bit counting.
    #[error(
        "exact Mann-Whitney distribution for n1 = {n1}, n2 = {n2} needs C(n1+n2, n1) < 2^127; \
         use the asymptotic method (accurate at these sizes)"
    )]
    ExactTooLarge {
        /// Size of the first sample.
        n1: usize,
        /// Size of the second sample.
        n2: usize,
    },
}

/// Checks that `xs` has at least `needed` values, all finite.
fn check(what: &'static str, xs: &[f64], needed: usize) -> Result<(), StatsError> {
    if xs.len() < needed {
        return Err(StatsError::TooFew {
            what,
            needed,
            got: xs.len(),
        });
    }
    if let Some((index, &value)) = xs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(StatsError::NonFinite { what, index, value });
    }
    Ok(())
}

/// A sorted copy of finite values (total order; callers have already rejected NaN).
fn sorted(xs: &[f64]) -> Vec<f64> {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    v
}
