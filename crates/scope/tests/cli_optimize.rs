//! `scope optimize` as a user runs it: one JSON object, the target reached on an easy problem,
//! and bad settings as one-line errors.

use std::process::Command;

fn scope(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_scope"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn cmaes_reaches_the_target_on_a_10d_sphere_and_reports_json() {
    let out = scope(&[
        "optimize",
        "--algorithm",
        "cmaes",
        "--function",
        "sphere",
        "--dim",
        "10",
        "--seed",
        "3",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in [
        "algorithm",
        "function",
        "dim",
        "seed",
        "evaluations",
        "evaluations_to_target",
        "best_f",
        "reached",
    ] {
        assert!(v.get(k).is_some(), "missing {k}: {v}");
    }
    assert_eq!(v["reached"], true);
    let e = v["evaluations_to_target"].as_u64().unwrap();
    // pycma needs about 1300 evaluations on the 10-d sphere from x0 = 1, sigma0 = 0.5.
    assert!((500..3000).contains(&e), "{e}");
    assert!(v["best_f"].as_f64().unwrap() <= 1e-8);
    // The same seed, the same run.
    let again = scope(&[
        "optimize",
        "--algorithm",
        "cmaes",
        "--function",
        "sphere",
        "--dim",
        "10",
        "--seed",
        "3",
    ]);
    assert_eq!(again.stdout, out.stdout);
    // Unreached within the budget: evaluations_to_target is null.
    let out = scope(&[
        "optimize",
        "--algorithm",
        "ssga",
        "--function",
        "rastrigin",
        "--dim",
        "5",
        "--max-evals",
        "300",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["reached"], false);
    assert!(v["evaluations_to_target"].is_null());
    assert_eq!(v["evaluations"].as_u64(), Some(300));
}

#[test]
fn bad_settings_are_one_line_errors() {
    for (args, want) in [
        (
            vec!["--algorithm", "cmaes", "--function", "sphere", "--dim", "0"],
            "--dim = 0",
        ),
        (
            vec![
                "--algorithm",
                "cmaes",
                "--function",
                "sphere",
                "--dim",
                "3",
                "--popsize",
                "1",
            ],
            "--popsize = 1",
        ),
        (
            vec![
                "--algorithm",
                "snes",
                "--function",
                "sphere",
                "--dim",
                "3",
                "--sigma0",
                "0",
            ],
            "--sigma0 = 0",
        ),
        (
            vec!["--algorithm", "cmaes", "--function", "banana", "--dim", "3"],
            "banana",
        ),
        (
            vec!["--algorithm", "bfgs", "--function", "sphere", "--dim", "3"],
            "optimizer.algorithm = \"bfgs\"",
        ),
    ] {
        let mut full = vec!["optimize"];
        full.extend(args.iter().copied());
        let out = scope(&full);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

/// MAP-Elites on the planar arm: one JSON object whose numbers are consistent with each other
/// (coverage = elites / cells, a QD score no smaller than the elites times their distance from
/// the offset's floor), the same for the same seed, and bad settings as one-line errors.
#[test]
fn map_elites_fills_the_arm_repertoire_and_reports_json() {
    let args = [
        "optimize",
        "--algorithm",
        "map-elites",
        "--function",
        "arm",
        "--dim",
        "6",
        "--archive",
        "20x20",
        "--batch",
        "50",
        "--evals",
        "3000",
        "--emitter",
        "iso-line",
        "--iso-sigma",
        "0.05",
        "--seed",
        "2",
    ];
    let out = scope(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let elites = v["elites"].as_u64().unwrap() as f64;
    assert_eq!(v["evaluations"], 3000);
    assert_eq!(v["coverage"].as_f64().unwrap(), elites / 400.0);
    assert!(elites > 20.0, "{v}");
    let (qd, offset) = (
        v["qd_score"].as_f64().unwrap(),
        v["qd_offset"].as_f64().unwrap(),
    );
    let (max, mean) = (
        v["max_fitness"].as_f64().unwrap(),
        v["mean_fitness"].as_f64().unwrap(),
    );
    assert!((offset + std::f64::consts::PI.powi(2)).abs() < 1e-12);
    // QD score = Σ (f − offset) = elites · (mean − offset).
    assert!((qd - elites * (mean - offset)).abs() < 1e-6 * qd, "{v}");
    assert!(max <= 0.0 && mean <= max, "{v}");
    assert_eq!(scope(&args).stdout, out.stdout, "not deterministic");
    for (flag, value, needle) in [
        ("--archive", "20", "--archive"),
        ("--function", "sphere", "--function"),
        ("--emitter", "cma", "--emitter"),
        ("--batch", "0", "--batch"),
    ] {
        let mut a: Vec<&str> = args.to_vec();
        let i = a.iter().position(|x| *x == flag).unwrap();
        a[i + 1] = value;
        let out = scope(&a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(needle), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
}
