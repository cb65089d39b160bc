//! `scope::stats` against brute force: the exact U distribution by enumerating every split of
//! the ranks, and the effect sizes by counting all pairs.

use scope::stats::{self, Alternative, Method};

/// Counts of U over all C(n1+n2, n1) ways to choose which ranks belong to the first sample
/// (bit i of `mask` set = rank i+1 is in the first sample); U = R1 − n1(n1+1)/2.
fn enumerate_u(n1: usize, n2: usize) -> Vec<u128> {
    let n = n1 + n2;
    let mut counts = vec![0u128; n1 * n2 + 1];
    for mask in 0u32..(1 << n) {
        if mask.count_ones() as usize != n1 {
            continue;
        }
        let r1: usize = (0..n).filter(|i| mask >> i & 1 == 1).map(|i| i + 1).sum();
        counts[r1 - n1 * (n1 + 1) / 2] += 1;
    }
    counts
}

#[test]
fn exact_distribution_equals_enumeration_of_all_rankings() {
    for n1 in 1..=7 {
        for n2 in 1..=7 {
            assert_eq!(
                stats::exact_u_counts(n1, n2).unwrap(),
                enumerate_u(n1, n2),
                "n1={n1} n2={n2}"
            );
        }
    }
}

/// A tiny deterministic generator so the test needs no seeding crate.
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn exact_p_values_equal_direct_enumeration_probabilities() {
    // Distinct values; p = share of rankings at least as extreme as the observed U.
    let mut s = 1u64;
    for (n1, n2) in [(3, 4), (5, 5), (2, 7), (6, 3)] {
        let a: Vec<f64> = (0..n1).map(|_| lcg(&mut s) + 0.3).collect();
        let b: Vec<f64> = (0..n2).map(|_| lcg(&mut s)).collect();
        let counts = enumerate_u(n1, n2);
        let total: u128 = counts.iter().sum();
        let r = stats::mann_whitney_u(&a, &b, Alternative::Greater, Method::Exact).unwrap();
        let u = r.u as usize;
        let p_greater = counts[u..].iter().sum::<u128>() as f64 / total as f64;
        let p_less = counts[..=u].iter().sum::<u128>() as f64 / total as f64;
        assert!((r.p - p_greater).abs() < 1e-15, "{r:?}");
        let r = stats::mann_whitney_u(&a, &b, Alternative::Less, Method::Exact).unwrap();
        assert!((r.p - p_less).abs() < 1e-15, "{r:?}");
        let r = stats::mann_whitney_u(&a, &b, Alternative::TwoSided, Method::Exact).unwrap();
        assert!(
            (r.p - (2.0 * p_greater.min(p_less)).min(1.0)).abs() < 1e-15,
            "{r:?}"
        );
    }
}

fn naive_cliff(a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0i64;
    for x in a {
        for y in b {
            s += (x > y) as i64 - (x < y) as i64;
        }
    }
    s as f64 / (a.len() * b.len()) as f64
}

#[test]
fn cliffs_delta_and_a12_equal_naive_pair_counts_and_u() {
    let mut s = 7u64;
    for (n1, n2) in [(1, 1), (3, 5), (10, 10), (37, 21), (200, 150)] {
        for grid in [0.0, 4.0] {
            // grid > 0 rounds to few values: many ties.
            let mut draw = |shift: f64| {
                let v = lcg(&mut s) * 3.0 + shift;
                if grid > 0.0 {
                    (v * grid).round() / grid
                } else {
                    v
                }
            };
            let a: Vec<f64> = (0..n1).map(|_| draw(0.4)).collect();
            let b: Vec<f64> = (0..n2).map(|_| draw(0.0)).collect();
            let d = stats::cliffs_delta(&a, &b).unwrap();
            assert!((d - naive_cliff(&a, &b)).abs() < 1e-12, "n1={n1} n2={n2}");
            let a12 = stats::vargha_delaney_a12(&a, &b).unwrap();
            let u = stats::mann_whitney_u(&a, &b, Alternative::Greater, Method::Asymptotic)
                .unwrap()
                .u;
            assert!(
                (a12 - u / (n1 * n2) as f64).abs() < 1e-12,
                "n1={n1} n2={n2}"
            );
        }
    }
}
