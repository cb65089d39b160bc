//! End to end: `scope export` on a run tree written here by hand (two arms, two readable runs
//! each, plus a ragged and a non-numeric run that must be skipped), read back with pyarrow
//! (Parquet) and the `csv` crate (CSV), and compared value by value with what was written.
//!
//! pyarrow is required, not optional: `scripts/setup.sh` (run by `make mujoco` / `make test`)
//! installs it; this test fails, saying so, when it is missing.

use std::fs;
use std::path::Path;
use std::process::Command;

use serde_json::{Value, json};

/// One run folder to write: its `evaluations.csv` header and rows, the seed source, and an
/// optional unterminated last line (a run still writing).
struct Run {
    arm: &'static str,
    index: u32,
    header: Vec<&'static str>,
    rows: Vec<Vec<String>>,
    summary_seed: Option<u64>,
    config_seed: Option<u64>,
    partial_tail: Option<&'static str>,
}

const OURS: [&str; 10] = [
    "Generation",
    "Individual",
    "DistanceDifference",
    "evaluation",
    "tipped_over",
    "rate_clamps",
    "limit_clamps",
    "sim_fault",
    "body_height_min_m",
    "body_height_max_m",
];

/// Fitness values with many significant digits, so that a lossy round trip would show.
fn fit(arm: usize, run: u32, g: usize, i: usize) -> String {
    (0.1 * g as f64 + 0.013 * i as f64 + 0.0007 * run as f64 + 0.31 * arm as f64 + 1.0 / 3.0)
        .to_string()
}

/// The SSGA's row pattern: a population of 3, then two children per generation.
fn gens(n: usize) -> Vec<(usize, usize)> {
    let mut v: Vec<_> = (0..3).map(|i| (0, i)).collect();
    for g in 1..=n {
        v.extend([(g, 0), (g, 1)]);
    }
    v
}

fn runs() -> Vec<Run> {
    let mut out = Vec::new();
    // raw/run-0: finished; no `evaluation` column (so the export numbers the rows); an extra
    // `mixed` column with decimals.
    let mut header: Vec<&str> = OURS
        .iter()
        .copied()
        .filter(|c| *c != "evaluation")
        .collect();
    header.push("mixed");
    out.push(Run {
        arm: "raw",
        index: 0,
        header,
        rows: gens(2)
            .iter()
            .enumerate()
            .map(|(k, &(g, i))| {
                vec![
                    g.to_string(),
                    i.to_string(),
                    fit(0, 0, g, i),
                    (k % 2).to_string(),
                    (3 * k).to_string(),
                    "0".into(),
                    if k == 4 {
                        "mj_warning: bad".into()
                    } else {
                        String::new()
                    },
                    // An integer-looking value in a float column stays a float.
                    if k == 1 {
                        "1".into()
                    } else {
                        format!("0.{k}25")
                    },
                    format!("0.9{k}"),
                    format!("{k}.5"),
                ]
            })
            .collect(),
        summary_seed: Some(100),
        config_seed: Some(999), // summary.json wins
        partial_tail: None,
    });
    // raw/run-1: unfinished (no summary, no config: no seed), our header plus a `tag` text
    // column; an empty rate_clamps cell (null).
    let mut header = OURS.to_vec();
    header.push("tag");
    out.push(Run {
        arm: "raw",
        index: 1,
        header,
        rows: gens(1)
            .iter()
            .enumerate()
            .map(|(k, &(g, i))| {
                vec![
                    g.to_string(),
                    i.to_string(),
                    fit(0, 1, g, i),
                    (k + 1).to_string(),
                    "0".into(),
                    if k == 2 { String::new() } else { k.to_string() },
                    "1".into(),
                    String::new(),
                    "0.5".into(),
                    "0.75".into(),
                    format!("t{k}"),
                ]
            })
            .collect(),
        summary_seed: None,
        config_seed: None,
        partial_tail: None,
    });
    // scope/run-0: finished, our header plus `mixed` as integers (the column becomes Float64
    // because raw/run-0 has decimals in it).
    let mut header = OURS.to_vec();
    header.push("mixed");
    out.push(Run {
        arm: "scope",
        index: 0,
        header,
        rows: gens(2)
            .iter()
            .enumerate()
            .map(|(k, &(g, i))| {
                vec![
                    g.to_string(),
                    i.to_string(),
                    fit(1, 0, g, i),
                    (k + 1).to_string(),
                    "1".into(),
                    "2".into(),
                    "3".into(),
                    String::new(),
                    "0.25".into(),
                    "0.5".into(),
                    (10 + k).to_string(),
                ]
            })
            .collect(),
        summary_seed: Some(100),
        config_seed: Some(100),
        partial_tail: None,
    });
    // scope/run-1: still running: seed only in config.toml, and a last line cut mid-record.
    out.push(Run {
        arm: "scope",
        index: 1,
        header: OURS.to_vec(),
        rows: gens(1)
            .iter()
            .enumerate()
            .map(|(k, &(g, i))| {
                vec![
                    g.to_string(),
                    i.to_string(),
                    fit(1, 1, g, i),
                    (k + 1).to_string(),
                    "0".into(),
                    "0".into(),
                    "0".into(),
                    String::new(),
                    "0.125".into(),
                    "0.5".into(),
                ]
            })
            .collect(),
        summary_seed: None,
        config_seed: Some(101),
        partial_tail: Some("2,0,0.4,6,0"),
    });
    out
}

fn write_tree(root: &Path) {
    for r in runs() {
        let dir = root.join(r.arm).join(format!("run-{}", r.index));
        fs::create_dir_all(&dir).unwrap();
        let mut text = r.header.join(",") + "\n";
        for row in &r.rows {
            text += &(row.join(",") + "\n");
        }
        if let Some(t) = r.partial_tail {
            text += t;
        }
        fs::write(dir.join("evaluations.csv"), text).unwrap();
        if let Some(s) = r.summary_seed {
            let summary = json!({"seed": s, "finished": true, "method": r.arm});
            fs::write(dir.join("summary.json"), summary.to_string()).unwrap();
        }
        if let Some(s) = r.config_seed {
            fs::write(
                dir.join("config.toml"),
                format!("[run]\nmethod = \"{}\"\nseed = {s}\n", r.arm),
            )
            .unwrap();
        }
    }
    // A ragged run (a row with a missing field in the middle) and a non-numeric one: skipped.
    let bad = root.join("raw").join("run-2");
    fs::create_dir_all(&bad).unwrap();
    fs::write(
        bad.join("evaluations.csv"),
        "Generation,Individual,DistanceDifference\n0,0,1.5\n0,1\n1,0,2.0\n",
    )
    .unwrap();
    let bad = root.join("scope").join("run-2");
    fs::create_dir_all(&bad).unwrap();
    fs::write(
        bad.join("evaluations.csv"),
        "Generation,Individual,DistanceDifference\n0,0,fast\n",
    )
    .unwrap();
    // Not run folders: ignored.
    fs::create_dir_all(root.join("scope").join("plots")).unwrap();
    fs::write(root.join("report.md"), "# report\n").unwrap();
}

/// The exported columns after the fixed seven, with the pyarrow type each must have: in order
/// of first appearance (raw/run-0, raw/run-1, scope/run-0, scope/run-1), typed over all runs.
const EXTRA: [(&str, &str); 8] = [
    ("tipped_over", "bool"),
    ("rate_clamps", "int64"),
    ("limit_clamps", "int64"),
    ("sim_fault", "string"),
    ("body_height_min_m", "double"),
    ("body_height_max_m", "double"),
    ("mixed", "double"),
    ("tag", "string"),
];

/// The expected table as JSON objects (pyarrow's `to_pylist` shape), built from `runs()`.
fn expected_rows() -> Vec<Value> {
    let mut out = Vec::new();
    for r in runs() {
        let seed = r.summary_seed.or(r.config_seed);
        for (k, row) in r.rows.iter().enumerate() {
            let cell = |name: &str| {
                r.header
                    .iter()
                    .position(|h| *h == name)
                    .map(|c| row[c].clone())
            };
            let mut obj = serde_json::Map::new();
            obj.insert("arm".into(), json!(r.arm));
            obj.insert("run".into(), json!(r.index));
            obj.insert("seed".into(), json!(seed));
            obj.insert(
                "generation".into(),
                json!(cell("Generation").unwrap().parse::<u64>().unwrap()),
            );
            obj.insert(
                "individual".into(),
                json!(cell("Individual").unwrap().parse::<u64>().unwrap()),
            );
            let evaluation = cell("evaluation").map_or(k as u64 + 1, |v| v.parse().unwrap());
            obj.insert("evaluation".into(), json!(evaluation));
            let f: f64 = cell("DistanceDifference").unwrap().parse().unwrap();
            obj.insert("fitness".into(), json!(f));
            for (name, ty) in EXTRA {
                let v = match cell(name).filter(|s| !s.is_empty()) {
                    None => Value::Null,
                    Some(s) => match ty {
                        "bool" => json!(match s.as_str() {
                            "0" => false,
                            "1" => true,
                            other => panic!("a flag column holds {other}"),
                        }),
                        "int64" => json!(s.parse::<i64>().unwrap()),
                        "double" => json!(s.parse::<f64>().unwrap()),
                        _ => json!(s),
                    },
                };
                obj.insert(name.into(), v);
            }
            out.push(Value::Object(obj));
        }
    }
    out
}

fn scope_export(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_scope"))
        .arg("export")
        .args(args)
        .output()
        .unwrap()
}

const PYARROW_READ: &str = r#"
import json, sys
try:
    import pyarrow.parquet as pq
except ImportError as e:
    print(f"pyarrow missing: {e}", file=sys.stderr)
    sys.exit(3)
t = pq.read_table(sys.argv[1])
print(json.dumps({
    "num_rows": t.num_rows,
    "fields": [[f.name, str(f.type), f.nullable] for f in t.schema],
    "rows": t.to_pylist(),
}))
"#;

fn read_with_pyarrow(path: &Path) -> Value {
    let out = Command::new("python3")
        .args(["-c", PYARROW_READ])
        .arg(path)
        .output()
        .unwrap_or_else(|e| {
            panic!("python3 is needed to check the Parquet output with pyarrow ({e})")
        });
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code() != Some(3),
        "pyarrow is not installed ({}): run `make mujoco` (scripts/setup.sh installs it) or \
         `pip install pyarrow`",
        err.trim()
    );
    assert!(
        out.status.success(),
        "pyarrow failed to read {}: {err}",
        path.display()
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn assert_skip_warnings(stderr: &str) {
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 3, "{stderr}");
    assert!(
        lines.iter().any(|l| l.starts_with("warning: skipped")
            && l.contains("raw/run-2")
            && l.contains("line 3")),
        "{stderr}"
    );
    assert!(
        lines.iter().any(|l| l.starts_with("warning: skipped")
            && l.contains("scope/run-2")
            && l.contains("\"fast\"")),
        "{stderr}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.contains("scope/run-1") && l.contains("incomplete last line")),
        "{stderr}"
    );
}

#[test]
fn parquet_export_reads_back_in_pyarrow_with_every_value() {
    let tmp = tempfile::tempdir().unwrap();
    let tree = tmp.path().join("tree");
    write_tree(&tree);
    let out_file = tmp.path().join("all.parquet");
    let out = scope_export(&[tree.to_str().unwrap(), "--out", out_file.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_skip_warnings(&stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("24 rows from 4 runs of 2 arms"), "{stdout}");

    let t = read_with_pyarrow(&out_file);
    let want = expected_rows();
    assert_eq!(want.len(), 24, "the fixture itself");
    assert_eq!(t["num_rows"], json!(want.len()));
    let fixed = [
        ("arm", "string", false),
        ("run", "uint32", false),
        ("seed", "uint64", true),
        ("generation", "uint64", false),
        ("individual", "uint64", false),
        ("evaluation", "uint64", false),
        ("fitness", "double", false),
    ];
    let want_fields: Vec<Value> = fixed
        .iter()
        .map(|(n, t, nullable)| json!([n, t, nullable]))
        .chain(EXTRA.iter().map(|(n, t)| json!([n, t, true])))
        .collect();
    assert_eq!(t["fields"], Value::Array(want_fields));
    let got = t["rows"].as_array().unwrap();
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g, w, "row {i}");
    }
    // Spot checks stated directly, not through expected_rows(): raw/run-0 has no evaluation
    // column (rows numbered from 1) and takes its seed from summary.json over config.toml;
    // scope/run-1 (rows 19–23) has its seed from config.toml only; raw/run-1 (rows 7–11)
    // none.
    assert_eq!(got[0]["evaluation"], json!(1));
    assert_eq!(got[6]["evaluation"], json!(7));
    assert_eq!(got[0]["seed"], json!(100));
    assert_eq!(got[7]["seed"], Value::Null);
    assert_eq!(got[23]["seed"], json!(101));
    assert_eq!(got[4]["sim_fault"], json!("mj_warning: bad"));
    assert_eq!(got[1]["body_height_min_m"], json!(1.0));
    assert_eq!(got[9]["rate_clamps"], Value::Null);
    assert_eq!(got[12]["mixed"], json!(10.0));
    assert_eq!(got[11]["mixed"], Value::Null);
    assert_eq!(got[0]["fitness"], json!(1.0 / 3.0));
}

#[test]
fn csv_export_reads_back_with_the_csv_crate() {
    let tmp = tempfile::tempdir().unwrap();
    let tree = tmp.path().join("tree");
    write_tree(&tree);
    // --format wins over the extension.
    let out_file = tmp.path().join("all.txt");
    let out = scope_export(&[
        tree.to_str().unwrap(),
        "--out",
        out_file.to_str().unwrap(),
        "--format",
        "csv",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_skip_warnings(&stderr);

    let mut rdr = csv::Reader::from_path(&out_file).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    let want_header: Vec<&str> = [
        "arm",
        "run",
        "seed",
        "generation",
        "individual",
        "evaluation",
        "fitness",
    ]
    .into_iter()
    .chain(EXTRA.iter().map(|e| e.0))
    .collect();
    assert_eq!(header, want_header);
    let want = expected_rows();
    let mut n = 0;
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.unwrap();
        let w = &want[i];
        for (c, name) in header.iter().enumerate() {
            let cell = &rec[c];
            match &w[name.as_str()] {
                Value::Null => assert_eq!(cell, "", "row {i} {name}"),
                Value::String(s) => assert_eq!(cell, s, "row {i} {name}"),
                Value::Number(x) if x.is_f64() => {
                    assert_eq!(
                        cell.parse::<f64>().unwrap(),
                        x.as_f64().unwrap(),
                        "row {i} {name}"
                    )
                }
                Value::Number(x) => assert_eq!(cell, x.to_string(), "row {i} {name}"),
                Value::Bool(b) => assert_eq!(cell, b.to_string(), "row {i} {name}"),
                other => panic!("unexpected {other}"),
            }
        }
        n += 1;
    }
    assert_eq!(n, want.len());
}

#[test]
fn bad_extension_and_nothing_to_export_are_one_line_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let tree = tmp.path().join("tree");
    write_tree(&tree);
    let out_file = tmp.path().join("all.xlsx");
    let out = scope_export(&[tree.to_str().unwrap(), "--out", out_file.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("`.xlsx`") && stderr.contains(".parquet"),
        "{stderr}"
    );
    assert!(!out_file.exists());

    // Only broken runs: nothing to export, and no file written.
    let broken = tmp.path().join("broken");
    fs::create_dir_all(broken.join("a").join("run-0")).unwrap();
    fs::write(
        broken.join("a").join("run-0").join("evaluations.csv"),
        "Generation,Fitness\n0,1\n",
    )
    .unwrap();
    let out_file = tmp.path().join("none.parquet");
    let out = scope_export(&[
        broken.to_str().unwrap(),
        "--out",
        out_file.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("nothing to read") && stderr.contains("no Individual column"),
        "{stderr}"
    );
    assert!(!out_file.exists());
}

/// Exports `dir` to the CSV file `out` and returns its rows (the header left out).
fn export_rows(dir: &Path, out: &Path) -> Vec<Vec<String>> {
    let o = scope_export(&[dir.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    csv::Reader::from_path(out)
        .unwrap()
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect()
}

#[test]
fn a_single_run_folder_and_an_arm_folder_export_their_own_rows_of_the_tree() {
    let tmp = tempfile::tempdir().unwrap();
    let tree = tmp.path().join("tree");
    write_tree(&tree);
    let all = export_rows(&tree, &tmp.path().join("whole.csv"));
    // The arm folder: its runs, under its name.
    let arm = export_rows(&tree.join("raw"), &tmp.path().join("arm.csv"));
    let raw: Vec<_> = all.iter().filter(|r| r[0] == "raw").cloned().collect();
    assert!(!raw.is_empty());
    // The arm's columns are typed over its runs only, so compare the seven fixed columns.
    let fixed =
        |t: &[Vec<String>]| -> Vec<Vec<String>> { t.iter().map(|r| r[..7].to_vec()).collect() };
    assert_eq!(fixed(&arm), fixed(&raw));
    // One run-<i> folder: arm from its parent, run from its name.
    let one = export_rows(&tree.join("raw").join("run-1"), &tmp.path().join("one.csv"));
    let run1: Vec<_> = raw.iter().filter(|r| r[1] == "1").cloned().collect();
    assert!(!run1.is_empty() && run1.len() < raw.len());
    assert_eq!(fixed(&one), fixed(&run1));
    // A run folder of any other name (`scope evolve --out r1`) is its own arm, run 0.
    let r1 = tmp.path().join("r1");
    fs::create_dir_all(&r1).unwrap();
    fs::write(
        r1.join("evaluations.csv"),
        "Generation,Individual,DistanceDifference\n0,0,0.5\n1,1,2\n",
    )
    .unwrap();
    fs::write(r1.join("summary.json"), "{\"seed\": 42}").unwrap();
    assert_eq!(
        export_rows(&r1, &tmp.path().join("r1.csv")),
        [
            ["r1", "0", "42", "0", "0", "1", "0.5"],
            ["r1", "0", "42", "1", "1", "2", "2"],
        ]
    );
}
