//! Energy of a coefficient set and the retained-energy ratio of a kept block.
//!
//! ```text
//! E(C) = Σ_{u,v} C[u,v]²                     (= Σ X² for the orthonormal DCT, Parseval)
//! ρ(k1, k2) = Σ_{u<k1, v<k2} C[u,v]² / E(C)
//! ```
//!
//! Sums are formed column by column (first over `u < k1` within column `v`, then over
//! `v < k2`), the same way for the numerator and the total, so that `ρ(N, M) == 1.0` exactly
//! and `ρ` never decreases as `k1` or `k2` grows, even in floating point.

use crate::error::DctError;
use crate::plan2d::{check_block, check_len, check_shape};

/// Energy `E = Σ c²` of any set of coefficients (or samples).
pub fn energy(c: &[f64]) -> f64 {
    c.iter().map(|v| v * v).sum()
}

/// `Σ_{v<k2} Σ_{u<k1} C[u,v]²` with the summation order the module docs describe.
fn block_energy(c: &[f64], m: usize, k1: usize, k2: usize) -> f64 {
    let mut total = 0.0;
    for v in 0..k2 {
        let mut col = 0.0;
        for u in 0..k1 {
            let x = c[u * m + v];
            col += x * x;
        }
        total += col;
    }
    total
}

/// Retained-energy ratio `ρ(k1, k2)` of the top-left `k1 × k2` block of the full row-major
/// `N × M` coefficient matrix `coeffs_full` (e.g. from [`crate::dct2`]).
///
/// An all-zero matrix has nothing to lose: its ratio is defined as `1.0`.
///
/// Errors: [`DctError::InvalidShape`], [`DctError::BlockTooLarge`],
/// [`DctError::LengthMismatch`] if `coeffs_full.len() != n·m`.
pub fn retained_energy_ratio(
    coeffs_full: &[f64],
    n: usize,
    m: usize,
    k1: usize,
    k2: usize,
) -> Result<f64, DctError> {
    check_shape(&[n, m])?;
    check_len("coefficients", n * m, coeffs_full.len())?;
    check_block("k1", k1, n, "N (rows)")?;
    check_block("k2", k2, m, "M (columns)")?;
    let total = block_energy(coeffs_full, m, n, m);
    if total == 0.0 {
        return Ok(1.0);
    }
    Ok(block_energy(coeffs_full, m, k1, k2) / total)
}

/// The smallest `k2` in `1..=M` whose block `k1 × k2` keeps at least `threshold` of the energy,
/// `ρ(k1, k2) >= threshold`, returned with that ratio.
///
/// `coeffs_full` is the full row-major `N × M` coefficient matrix. With `k1 = N` some `k2`
/// always qualifies (`ρ(N, M) = 1`); with fewer rows the threshold may be out of reach.
///
/// Errors: [`DctError::ThresholdOutOfRange`] unless `0 <= threshold <= 1`,
/// [`DctError::ThresholdUnreachable`] (with the best reachable ratio) if even `k2 = M` falls
/// short, plus the shape errors of [`retained_energy_ratio`].
pub fn smallest_k2_for_ratio(
    coeffs_full: &[f64],
    n: usize,
    m: usize,
    k1: usize,
    threshold: f64,
) -> Result<(usize, f64), DctError> {
    check_shape(&[n, m])?;
    check_len("coefficients", n * m, coeffs_full.len())?;
    check_block("k1", k1, n, "N (rows)")?;
    if !(0.0..=1.0).contains(&threshold) {
        return Err(DctError::ThresholdOutOfRange { threshold });
    }
    let total = block_energy(coeffs_full, m, n, m);
    if total == 0.0 {
        return Ok((1, 1.0));
    }
    let mut kept = 0.0;
    for v in 0..m {
        let mut col = 0.0;
        for u in 0..k1 {
            let x = coeffs_full[u * m + v];
            col += x * x;
        }
        kept += col;
        let rho = kept / total;
        if rho >= threshold {
            return Ok((v + 1, rho));
        }
    }
    Err(DctError::ThresholdUnreachable {
        threshold,
        k1,
        best: kept / total,
    })
}
