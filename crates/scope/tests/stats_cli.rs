//! `scope stats mann-whitney` as a user runs it.

use std::fs;
use std::process::Command;

use serde_json::Value;

fn scope(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_scope"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn prints_scipy_values_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.txt"), dir.path().join("b.txt"));
    // scipy.stats.mannwhitneyu docstring example; blank lines and comments are ignored.
    fs::write(&a, "# males\n19\n22\n\n16\n29\n24\n").unwrap();
    fs::write(&b, "20\n11\n17\n12\n").unwrap();
    let out = scope(&[
        "stats",
        "mann-whitney",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["u"], 17.0);
    assert_eq!((v["n1"].as_u64(), v["n2"].as_u64()), (Some(5), Some(4)));
    assert_eq!(v["method"], "exact");
    assert!(
        (v["p"].as_f64().unwrap() - 0.1111111111111111).abs() < 1e-15,
        "{v}"
    );
    // 17 of the 20 pairs won by a: delta = (17 - 3) / 20.
    assert!(
        (v["cliffs_delta"].as_f64().unwrap() - 0.7).abs() < 1e-15,
        "{v}"
    );

    let out = scope(&[
        "stats",
        "mann-whitney",
        b.to_str().unwrap(),
        a.to_str().unwrap(),
        "--alternative",
        "less",
        "--method",
        "asymptotic",
        "--bootstrap",
        "0",
    ]);
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (v["u"].as_f64(), v["method"].as_str()),
        (Some(3.0), Some("asymptotic"))
    );
    // scipy: mannwhitneyu(females, males, alternative="less", method="asymptotic")
    assert!(
        (v["p"].as_f64().unwrap() - 0.05567344326657021).abs() < 1e-12,
        "{v}"
    );
    assert!(v.get("median_diff_ci95").is_none());
}

#[test]
fn bad_input_is_a_one_line_error_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.txt"), dir.path().join("b.txt"));
    fs::write(&a, "1\n2\n").unwrap();
    fs::write(&b, "1.5\n\n2,5\n").unwrap();
    let out = scope(&[
        "stats",
        "mann-whitney",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("b.txt:3") && err.contains("2,5"), "{err}");

    fs::write(&b, "nan\n").unwrap();
    let out = scope(&[
        "stats",
        "mann-whitney",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("b.txt:1"));

    let out = scope(&[
        "stats",
        "mann-whitney",
        a.to_str().unwrap(),
        a.to_str().unwrap(),
        "--alternative",
        "bigger",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("greater, less or two-sided"), "{err}");
}
