//! Measures on mean fitness curves: area under the curve and when one curve overtakes another.

/// Area under a curve sampled at x = 0, 1, 2, … (one value per generation) by the trapezoid
/// rule, `Σₖ (yₖ + yₖ₊₁)/2` (units: fitness × generations). 0 for fewer than two points.
/// Divide by `len − 1` for the mean height, which is comparable across run lengths.
pub fn trapezoid_auc(ys: &[f64]) -> f64 {
    ys.windows(2).map(|w| (w[0] + w[1]) / 2.0).sum()
}

/// Centred moving average with an odd `window` (an even one is rounded up), shrinking at the
/// ends: `out[g] = mean(ys[g−h ..= g+h] ∩ 0..len)`, h = ⌊window/2⌋. Window 1 (or 0) returns
/// `ys` unchanged. Used to read a crossing of two noisy mean curves (each point of a mean curve
/// is the mean of only two children per run).
pub fn moving_average(ys: &[f64], window: usize) -> Vec<f64> {
    let h = window / 2;
    // Prefix sums make it O(n) whatever the window.
    let mut prefix = Vec::with_capacity(ys.len() + 1);
    prefix.push(0.0);
    for y in ys {
        prefix.push(prefix[prefix.len() - 1] + y);
    }
    (0..ys.len())
        .map(|g| {
            let lo = g.saturating_sub(h);
            let hi = (g + h + 1).min(ys.len());
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect()
}

/// The first index at which `a` is strictly above `b`, if any (over the common length).
pub fn first_above(a: &[f64], b: &[f64]) -> Option<usize> {
    a.iter().zip(b).position(|(x, y)| x > y)
}

/// The generation from which `a` stays strictly above `b` to the end ("overtakes for good"):
/// the smallest g with `a[h] > b[h]` for every h in g..len, over the common length
/// len = min(a.len(), b.len()). `None` if `a` is not above `b` at the last generation (it has
/// not overtaken, or fell back). `Some(0)` means `a` led throughout. Generation g > 0 means that
/// `a[g−1] ≤ b[g−1]`: the last time `b` was level or ahead.
pub fn overtake_generation(a: &[f64], b: &[f64]) -> Option<usize> {
    let len = a.len().min(b.len());
    if len == 0 {
        return None;
    }
    let last_not_above = (0..len).rev().find(|&h| a[h] <= b[h]);
    match last_not_above {
        None => Some(0),
        Some(h) if h + 1 < len => Some(h + 1),
        Some(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_of_a_line_is_exact() {
        // y = 2x on 0..=4: area 16.
        let ys: Vec<f64> = (0..5).map(|x| 2.0 * x as f64).collect();
        assert_eq!(trapezoid_auc(&ys), 16.0);
        assert_eq!(trapezoid_auc(&[3.0]), 0.0);
    }

    #[test]
    fn moving_average_matches_naive_window_means() {
        let ys = [1.0, 4.0, 2.0, 8.0, 5.0, 7.0];
        let got = moving_average(&ys, 3);
        let want = [2.5, 7.0 / 3.0, 14.0 / 3.0, 5.0, 20.0 / 3.0, 6.0];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{got:?}");
        }
        assert_eq!(moving_average(&ys, 1), ys.to_vec());
        assert_eq!(moving_average(&ys, 4), moving_average(&ys, 5));
        assert!(moving_average(&[], 3).is_empty());
    }

    #[test]
    fn overtaking_is_for_good_only() {
        let b = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        // Above at 1, back below at 2, above from 3 on.
        let a = [0.0, 2.0, 0.5, 2.0, 2.0, 2.0];
        assert_eq!(first_above(&a, &b), Some(1));
        assert_eq!(overtake_generation(&a, &b), Some(3));
        // Equal at the end: not overtaken.
        let a2 = [0.0, 2.0, 2.0, 2.0, 2.0, 1.0];
        assert_eq!(overtake_generation(&a2, &b), None);
        assert_eq!(overtake_generation(&[2.0, 2.0], &b), Some(0));
        assert_eq!(overtake_generation(&[], &b), None);
    }
}
