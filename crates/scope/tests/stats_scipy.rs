//! `scope::stats` against reference values from scipy / numpy, committed in
//! `tests/fixtures/stats_scipy.json` by `scripts/gen_stats_fixture.py`.

use scope::stats::{self, Alternative, Method};
use serde_json::Value;

fn fixture() -> Value {
    serde_json::from_str(include_str!("fixtures/stats_scipy.json")).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn close(got: f64, want: f64, rel: f64, abs: f64) -> bool {
    (got - want).abs() <= abs + rel * want.abs()
}

#[test]
fn mann_whitney_matches_scipy_for_every_alternative_and_method() {
    let fx = fixture();
    let mut checked = 0;
    let mut by_method = [0usize; 2];
    for case in fx["mannwhitneyu"].as_array().unwrap() {
        let x = floats(&case["x"]);
        let y = floats(&case["y"]);
        for r in case["results"].as_array().unwrap() {
            let alt: Alternative = r["alternative"].as_str().unwrap().parse().unwrap();
            let method: Method = r["method"].as_str().unwrap().parse().unwrap();
            let want_used: Method = r["method_used"].as_str().unwrap().parse().unwrap();
            let (want_u, want_p) = (r["u"].as_f64().unwrap(), r["p"].as_f64().unwrap());
            let got = stats::mann_whitney_u(&x, &y, alt, method).unwrap();
            let ctx = format!(
                "n1={} n2={} kind={} alt={alt} method={method}: got u={} p={} ({}), \
                 scipy u={want_u} p={want_p} ({want_used})",
                x.len(),
                y.len(),
                case["kind"],
                got.u,
                got.p,
                got.method
            );
            assert_eq!(got.method, want_used, "{ctx}");
            assert_eq!(got.u, want_u, "{ctx}");
            assert_eq!(got.u + got.u2, (x.len() * y.len()) as f64, "{ctx}");
            assert_eq!(got.ties, case["ties"].as_bool().unwrap(), "{ctx}");
            // Relative, so that p-values far in the tail (down to 1e-38 here) count too.
            assert!(close(got.p, want_p, 1e-12, 1e-300), "{ctx}");
            by_method[(got.method == Method::Exact) as usize] += 1;
            checked += 1;
        }
    }
    assert!(checked > 1000, "only {checked} cases");
    assert!(by_method.iter().all(|&c| c > 300), "{by_method:?}");
}

#[test]
fn descriptive_statistics_match_numpy() {
    let fx = fixture();
    for case in fx["describe"].as_array().unwrap() {
        let x = floats(&case["x"]);
        let s = stats::describe(&x).unwrap();
        let f = |k: &str| case[k].as_f64().unwrap();
        let ctx = format!("n={}: {s:?} vs {case}", x.len());
        assert!(close(s.mean, f("mean"), 1e-14, 1e-14), "{ctx}");
        assert!(close(s.sd.unwrap(), f("sd"), 1e-12, 1e-14), "{ctx}");
        assert!(close(s.q1, f("q1"), 1e-14, 1e-14), "{ctx}");
        assert!(close(s.median, f("median"), 1e-14, 1e-14), "{ctx}");
        assert!(close(s.q3, f("q3"), 1e-14, 1e-14), "{ctx}");
        assert!(
            close(stats::quantile(&x, 0.1).unwrap(), f("q10"), 1e-14, 1e-14),
            "{ctx}"
        );
        assert!(
            close(stats::quantile(&x, 0.9).unwrap(), f("q90"), 1e-14, 1e-14),
            "{ctx}"
        );
        let [lo, hi] = s.ci95.unwrap();
        assert!(close(lo, f("ci_lo"), 1e-10, 1e-12), "{ctx}");
        assert!(close(hi, f("ci_hi"), 1e-10, 1e-12), "{ctx}");
    }
}
