//! End-to-end tests of `scope dct`: the binary on good and bad inputs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use scope::matrix::parse_csv;

fn scope(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scope"))
        .args(args)
        .output()
        .expect("run the scope binary")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small matrix with some structure, as CSV text and as numbers.
fn sample(n: usize, m: usize) -> (String, Vec<f64>) {
    let x: Vec<f64> = (0..n * m)
        .map(|i| ((i / m) as f64 + 1.0) * (0.3 * (i % m) as f64).cos() + 0.01 * i as f64)
        .collect();
    let text = x
        .chunks(m)
        .map(|r| {
            r.iter()
                .map(|v| format!("{v}"))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect::<Vec<_>>()
        .join("\n");
    (text, x)
}

/// A failed run: non-zero exit that is not a panic, and exactly one line on stderr.
fn assert_one_line_error(o: &Output, must_contain: &str) {
    let err = stderr(o);
    assert!(!o.status.success(), "should fail: {err}");
    assert_ne!(o.status.code(), Some(101), "panicked: {err}");
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err:?}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.contains(must_contain), "{err:?} lacks {must_contain:?}");
    assert!(o.stdout.is_empty(), "no output on error");
}

#[test]
fn keep_writes_the_planned_block_to_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let (text, x) = sample(5, 12);
    let input = write(dir.path(), "x.csv", &text);
    let o = scope(&["dct", "--input", input.to_str().unwrap(), "--keep", "3x4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let got = parse_csv(std::str::from_utf8(&o.stdout).unwrap()).unwrap();
    assert_eq!((got.rows, got.cols), (3, 4));
    let mut want = vec![0.0; 12];
    scope_dct::Dct2Plan::new(5, 12, 3, 4)
        .unwrap()
        .process(&x, &mut want)
        .unwrap();
    // Bit-identical: same plan, round-trip formatting.
    assert_eq!(got.data, want);
    let full = scope_dct::dct2(&x, 5, 12).unwrap();
    let rho = scope_dct::retained_energy_ratio(&full, 5, 12, 3, 4).unwrap();
    let err = stderr(&o);
    assert!(
        err.contains(&format!("retained energy ratio rho = {rho:.6}")),
        "{err}"
    );
    assert!(err.contains("kept 3x4 of 5x12"), "{err}");
}

#[test]
fn order_col_writes_the_transpose_and_out_writes_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let (text, _) = sample(4, 7);
    let input = write(dir.path(), "x.csv", &text);
    let out_row = dir.path().join("row.csv");
    let out_col = dir.path().join("col.csv");
    for (order, out) in [("row", &out_row), ("col", &out_col)] {
        let o = scope(&[
            "dct",
            "--input",
            input.to_str().unwrap(),
            "--keep",
            "2x5",
            "--order",
            order,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(o.stdout.is_empty());
    }
    let r = scope::matrix::read_csv(&out_row).unwrap();
    let c = scope::matrix::read_csv(&out_col).unwrap();
    assert_eq!((r.rows, r.cols, c.rows, c.cols), (2, 5, 5, 2));
    for u in 0..2 {
        for v in 0..5 {
            assert_eq!(r.data[u * 5 + v], c.data[v * 2 + u]);
        }
    }
}

#[test]
fn energy_picks_the_smallest_sufficient_k2() {
    let dir = tempfile::tempdir().unwrap();
    let (text, x) = sample(6, 40);
    let input = write(dir.path(), "x.csv", &text);
    let full = scope_dct::dct2(&x, 6, 40).unwrap();
    for (r, rows) in [("0.9", None), ("0.99", None), ("0.5", Some(2))] {
        let mut args = vec!["dct", "--input", input.to_str().unwrap(), "--energy", r];
        let rows_s = rows.map(|k: usize| k.to_string());
        if let Some(k) = &rows_s {
            args.extend(["--rows", k.as_str()]);
        }
        let o = scope(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let k1 = rows.unwrap_or(6);
        let (k2, _) =
            scope_dct::smallest_k2_for_ratio(&full, 6, 40, k1, r.parse().unwrap()).unwrap();
        let got = parse_csv(std::str::from_utf8(&o.stdout).unwrap()).unwrap();
        assert_eq!((got.rows, got.cols), (k1, k2));
        assert!(
            stderr(&o).contains(&format!("chose k2 = {k2}")),
            "{}",
            stderr(&o)
        );
    }
}

#[test]
fn full_output_inverts_back_to_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let (text, x) = sample(3, 9);
    let input = write(dir.path(), "x.csv", &text);
    let o = scope(&["dct", "--input", input.to_str().unwrap(), "--full"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let c = parse_csv(std::str::from_utf8(&o.stdout).unwrap()).unwrap();
    assert_eq!((c.rows, c.cols), (3, 9));
    let back = scope_dct::idct2(&c.data, 3, 9, 3, 9).unwrap();
    for (a, b) in back.iter().zip(&x) {
        assert!((a - b).abs() < 1e-12);
    }
    assert!(stderr(&o).contains("rho = 1.000000"));
}

#[test]
fn the_demo_input_compresses_to_the_papers_block() {
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/example-pose.csv");
    let o = scope(&["dct", "--input", example.to_str().unwrap(), "--keep", "6x9"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let c = parse_csv(std::str::from_utf8(&o.stdout).unwrap()).unwrap();
    assert_eq!((c.rows, c.cols), (6, 9));
    assert!(stderr(&o).contains("kept 6x9 of 6x450 coefficients (54 of 2700, 2.00%)"));
}

#[test]
fn bad_inputs_give_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = write(d, "good.csv", "1,2,3\n4,5,6\n");
    let g = good.to_str().unwrap();
    let cases: Vec<(PathBuf, Vec<&str>, &str)> = vec![
        (
            write(d, "text.csv", "1,2,3\n4,5,x\n"),
            vec!["--keep", "1x1"],
            "row 2, column 3",
        ),
        (
            write(d, "ragged.csv", "1,2,3\n4,5\n"),
            vec!["--keep", "1x1"],
            "row 2 has 2 columns",
        ),
        (
            write(d, "hole.csv", "1,,3\n4,5,6\n"),
            vec!["--keep", "1x1"],
            "row 1, column 2: empty cell",
        ),
        (write(d, "empty.csv", ""), vec!["--keep", "1x1"], "empty"),
        (
            write(d, "nan.csv", "1,2,3\nNaN,5,6\n"),
            vec!["--keep", "1x1"],
            "row 2, column 1: value NaN is not finite",
        ),
        (
            write(d, "inf.csv", "1,2,3\n4,5,-inf\n"),
            vec!["--full"],
            "row 2, column 3: value -inf is not finite",
        ),
        (
            good.clone(),
            vec!["--keep", "3x1"],
            "K1 = 3 is out of range for a 2x3 input: allowed 1..=2",
        ),
        (
            good.clone(),
            vec!["--keep", "1x4"],
            "K2 = 4 is out of range",
        ),
        (
            good.clone(),
            vec!["--keep", "0x2"],
            "K1 = 0 is out of range",
        ),
        (good.clone(), vec!["--keep", "6by9"], "expected K1xK2"),
        (good.clone(), vec!["--keep", "-1x2"], "expected K1xK2"),
        (good.clone(), vec![], "choose the block"),
        (
            good.clone(),
            vec!["--keep", "1x1", "--full"],
            "mutually exclusive",
        ),
        (
            good.clone(),
            vec!["--energy", "1.5"],
            "expected a number in 0..=1",
        ),
        (
            good.clone(),
            vec!["--energy", "nan"],
            "expected a number in 0..=1",
        ),
        (
            good.clone(),
            vec!["--energy", "0.9", "--rows", "5"],
            "--rows 5: out of range",
        ),
        (
            good.clone(),
            vec!["--keep", "1x1", "--rows", "1"],
            "--rows only applies with --energy",
        ),
        (
            good.clone(),
            vec!["--keep", "1x1", "--order", "diag"],
            "expected row or col",
        ),
        (d.join("missing.csv"), vec!["--keep", "1x1"], "missing.csv"),
    ];
    for (input, extra, want) in cases {
        let mut args = vec!["dct", "--input", input.to_str().unwrap()];
        args.extend(extra.iter().copied());
        let o = scope(&args);
        assert_one_line_error(&o, want);
    }
    // No --input at all.
    assert_one_line_error(&scope(&["dct", "--keep", "1x1"]), "--input");
    // A failing --out leaves no file and still reports in one line.
    let o = scope(&[
        "dct",
        "--input",
        g,
        "--keep",
        "1x1",
        "--out",
        d.join("no-such-dir/c.csv").to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "c.csv");
}

#[test]
fn unreachable_energy_with_few_rows_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let (text, _) = sample(4, 6);
    let input = write(dir.path(), "x.csv", &text);
    let o = scope(&[
        "dct",
        "--input",
        input.to_str().unwrap(),
        "--energy",
        "1",
        "--rows",
        "1",
    ]);
    assert_one_line_error(&o, "not reachable with 1 of 4 rows");
}
