//! The Mann–Whitney U test (Wilcoxon rank-sum), matching `scipy.stats.mannwhitneyu` with its
//! default continuity correction.
//!
//! Statistic: pool both samples and give every value its rank, ties sharing the mean of the
//! ranks they span (midranks). With R₁ the rank sum of the first sample `a`,
//! `U₁ = R₁ − n₁(n₁+1)/2` (the number of pairs with aᵢ > bⱼ, plus half the ties) and
//! `U₂ = n₁n₂ − U₁`. The reported `u` is always U₁, scipy's convention.
//!
//! p-value: for `Greater` it is P(U ≥ U₁), for `Less` P(U ≥ U₂) (by symmetry equal to
//! P(U ≤ U₁)), for `TwoSided` 2·P(U ≥ max(U₁, U₂)) capped at 1, under the null hypothesis that
//! both samples come from one continuous distribution.
//! - Exact: from the exact null distribution of U (every one of the C(n₁+n₂, n₁) ways to split
//!   the ranks equally likely), counted in 128-bit integers by [`exact_u_counts`]. Ties are not
//!   corrected for; as in scipy a half-integer U (possible only with ties) is truncated to an
//!   integer before the look-up.
//! - Asymptotic: the normal approximation with the tie-corrected variance and a continuity
//!   correction of ½, `z = (U − n₁n₂/2 − ½) / σ`,
//!   `σ² = n₁n₂/12 · ((n+1) − Σ(t³ − t) / (n(n−1)))`, n = n₁+n₂, t = size of each tie group,
//!   `p = f·Φ(−z)` with f = 2 for two-sided, else 1.
//! - Auto (scipy's rule): exact when either sample has at most 8 values and there are no ties
//!   in the pooled sample, asymptotic otherwise.

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

/// The direction of a test; defined with the experiment plans that state it.
pub use scope_run::Alternative;

use super::{StatsError, check};

/// How the p-value is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// scipy's rule: exact if min(n₁, n₂) ≤ 8 and no ties, else asymptotic.
    Auto,
    /// The exact null distribution of U (no tie correction).
    Exact,
    /// The normal approximation with tie and continuity correction.
    Asymptotic,
}

impl Method {
    /// The name used on the command line and in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Exact => "exact",
            Method::Asymptotic => "asymptotic",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Method::Auto),
            "exact" => Ok(Method::Exact),
            "asymptotic" => Ok(Method::Asymptotic),
            _ => Err(format!(
                "unknown method {s:?}; expected auto, exact or asymptotic"
            )),
        }
    }
}

/// The result of [`mann_whitney_u`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MannWhitney {
    /// U₁, the statistic of the first sample (scipy's `statistic`).
    pub u: f64,
    /// U₂ = n₁n₂ − U₁, the statistic of the second sample.
    pub u2: f64,
    /// The p-value for `alternative`.
    pub p: f64,
    /// The alternative tested.
    pub alternative: Alternative,
    /// The method actually used (`Exact` or `Asymptotic`, never `Auto`).
    pub method: Method,
    /// Size of the first sample.
    pub n1: usize,
    /// Size of the second sample.
    pub n2: usize,
    /// Whether the pooled sample has ties.
    pub ties: bool,
    /// Σ(t³ − t) over the tie groups of the pooled sample (0 without ties).
    pub tie_term: f64,
    /// The standardised statistic (asymptotic method only; `None` if σ = 0).
    pub z: Option<f64>,
}

/// Tests whether `a` tends to be larger (`Greater`), smaller (`Less`) or different
/// (`TwoSided`) than `b`; see the module documentation for the formulas. Both samples need at
/// least one finite value. Forcing `Exact` on samples too large for 128-bit counting (beyond
/// about 66 + 66 values) is an error; `Auto` then falls back to the asymptotic method.
pub fn mann_whitney_u(
    a: &[f64],
    b: &[f64],
    alternative: Alternative,
    method: Method,
) -> Result<MannWhitney, StatsError> {
    check("first sample", a, 1)?;
    check("second sample", b, 1)?;
    let (n1, n2) = (a.len(), b.len());
    let (r1, tie_term) = rank_sum_first(a, b);
    let u1 = r1 - (n1 * (n1 + 1)) as f64 / 2.0;
    let nn = (n1 * n2) as f64;
    let u2 = nn - u1;
    let ties = tie_term > 0.0;
    let (u, factor) = match alternative {
        Alternative::Greater => (u1, 1.0),
        Alternative::Less => (u2, 1.0),
        Alternative::TwoSided => (u1.max(u2), 2.0),
    };
    let exact_counts = match method {
        Method::Exact => Some(exact_u_counts(n1, n2)?),
        Method::Auto if (n1 <= 8 || n2 <= 8) && !ties => exact_u_counts(n1, n2).ok(),
        Method::Auto | Method::Asymptotic => None,
    };
    let (p, method, z) = match exact_counts {
        Some(counts) => {
            // scipy casts U to int64 (truncation) before the look-up; U ≥ 0.
            let k = u.floor() as usize;
            (factor * exact_sf(&counts, k), Method::Exact, None)
        }
        None => {
            let n = (n1 + n2) as f64;
            let var = nn / 12.0 * ((n + 1.0) - tie_term / (n * (n - 1.0)));
            let sigma = var.max(0.0).sqrt();
            let numerator = u - nn / 2.0 - 0.5;
            if sigma > 0.0 {
                let z = numerator / sigma;
                (factor * normal_sf(z), Method::Asymptotic, Some(z))
            } else {
                // All values tied: U₁ = U₂ = n₁n₂/2, the numerator is −½, z = −∞, p = 1.
                (1.0, Method::Asymptotic, None)
            }
        }
    };
    Ok(MannWhitney {
        u: u1,
        u2,
        p: p.clamp(0.0, 1.0),
        alternative,
        method,
        n1,
        n2,
        ties,
        tie_term,
        z,
    })
}

/// The rank sum of `a` in the pooled sample (midranks for ties) and Σ(t³ − t) over tie groups.
fn rank_sum_first(a: &[f64], b: &[f64]) -> (f64, f64) {
    let mut pooled: Vec<(f64, bool)> = a
        .iter()
        .map(|&x| (x, true))
        .chain(b.iter().map(|&y| (y, false)))
        .collect();
    pooled.sort_by(|p, q| p.0.total_cmp(&q.0));
    let (mut r1, mut tie_term) = (0.0, 0.0);
    let mut i = 0;
    while i < pooled.len() {
        // The group pooled[i..j] of equal values takes ranks i+1 ..= j, midrank (i+1+j)/2.
        // `==` (not total_cmp) so that -0.0 and 0.0 tie, as in numpy.
        let mut j = i + 1;
        while j < pooled.len() && pooled[j].0 == pooled[i].0 {
            j += 1;
        }
        let midrank = (i + 1 + j) as f64 / 2.0;
        let in_a = pooled[i..j].iter().filter(|p| p.1).count();
        r1 += midrank * in_a as f64;
        let t = (j - i) as f64;
        tie_term += t * t * t - t;
        i = j;
    }
    (r1, tie_term)
}

/// The standard normal survival function, `Φ(−z) = ½·erfc(z/√2)`, as scipy's `ndtr(−z)`.
/// libm's erfc (the FreeBSD/musl one, < 1 ulp) rather than statrs', which is only good to
/// about 1e-10 relative.
fn normal_sf(z: f64) -> f64 {
    0.5 * libm::erfc(z / std::f64::consts::SQRT_2)
}

/// P(U ≥ k) from the counts of the exact null distribution.
fn exact_sf(counts: &[u128], k: usize) -> f64 {
    let total: u128 = counts.iter().sum();
    let tail: u128 = counts.iter().skip(k).sum();
    tail as f64 / total as f64
}

/// The exact null distribution of U for sample sizes `n1`, `n2`: entry k is the number of the
/// C(n₁+n₂, n₁) equally likely rank assignments with U = k (k = 0 ..= n₁n₂). It is symmetric
/// and the same for (n₁, n₂) and (n₂, n₁).
///
/// The counts are the coefficients of the Gaussian binomial coefficient
/// `[n₁+n₂ choose m]_q = Π_{i=1..m} (1 − q^{n+i}) / (1 − q^i)` with m = min, n = max: the number
/// of partitions of k into at most m parts of size at most n. It is built one factor at a time
/// (multiply by `1 − q^{n+i}`, then divide by `1 − q^i` as a running sum), every intermediate
/// being an exact integer no larger than C(n₁+n₂, m); cost O(m²·n). Errors if
/// C(n₁+n₂, m) ≥ 2¹²⁷.
pub fn exact_u_counts(n1: usize, n2: usize) -> Result<Vec<u128>, StatsError> {
    let (m, n) = (n1.min(n2), n1.max(n2));
    let too_large = StatsError::ExactTooLarge { n1, n2 };
    // C(n+i, i) = C(n+i−1, i−1)·(n+i)/i, exact at every step.
    let mut total: u128 = 1;
    for i in 1..=m {
        total = total
            .checked_mul((n + i) as u128)
            .ok_or(too_large.clone())?
            / i as u128;
    }
    if total > i128::MAX as u128 {
        return Err(too_large);
    }
    let len = m.checked_mul(n).ok_or(too_large)? + 1;
    let mut c = vec![0i128; len];
    c[0] = 1;
    for i in 1..=m {
        let deg = i * n; // degree of [n+i choose i]_q
        let shift = n + i;
        // Multiply by (1 − q^shift), keeping only degrees ≤ deg (higher ones cancel in the
        // division). Descending, so c[k − shift] is still the old coefficient.
        for k in (shift..=deg).rev() {
            c[k] -= c[k - shift];
        }
        // Divide by (1 − q^i): d[k] = c[k] + d[k − i].
        for k in i..=deg {
            c[k] += c[k - i];
        }
    }
    Ok(c.into_iter().map(|v| v as u128).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textbook_example_matches_scipy_docs() {
        // scipy.stats.mannwhitneyu docstring: males vs females.
        let males = [19.0, 22.0, 16.0, 29.0, 24.0];
        let females = [20.0, 11.0, 17.0, 12.0];
        let r = mann_whitney_u(&males, &females, Alternative::TwoSided, Method::Exact).unwrap();
        assert_eq!(r.u, 17.0);
        assert!((r.p - 0.1111111111111111).abs() < 1e-15, "{}", r.p);
        let r =
            mann_whitney_u(&males, &females, Alternative::TwoSided, Method::Asymptotic).unwrap();
        assert!((r.p - 0.11134688653314041).abs() < 1e-12, "{}", r.p);
        let r = mann_whitney_u(&females, &males, Alternative::Less, Method::Exact).unwrap();
        assert_eq!(r.u, 3.0);
        assert!((r.p - 0.05555555555555555).abs() < 1e-15, "{}", r.p);
    }

    #[test]
    fn exact_counts_sum_to_binomial_and_are_symmetric() {
        let c = exact_u_counts(4, 6).unwrap();
        assert_eq!(c.len(), 25);
        assert_eq!(c.iter().sum::<u128>(), 210);
        assert!(c.iter().zip(c.iter().rev()).all(|(x, y)| x == y));
        assert_eq!(exact_u_counts(6, 4).unwrap(), c);
        assert!(exact_u_counts(100, 100).is_err());
    }

    #[test]
    fn parse_names() {
        assert_eq!(
            "two-sided".parse::<Alternative>(),
            Ok(Alternative::TwoSided)
        );
        assert!("both".parse::<Alternative>().is_err());
        assert_eq!("exact".parse::<Method>(), Ok(Method::Exact));
    }
}
