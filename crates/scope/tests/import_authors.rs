//! End to end: `scope import authors` on the SCOPE authors' two released sample logs
//! (`tests/fixtures/authors-logs/`, unchanged copies), then `scope report` on the imported tree,
//! checked against a naive computation straight from the authors' CSVs; plus broken files that
//! must be skipped with their reasons, and `--latest`.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const GA: &str = "GA-0_SC_DF_250524_020936.csv";
const DCT: &str = "DCT-0_SC_DF_250524_023546.csv";

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/authors-logs")
}

fn scope(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scope"))
        .args(args)
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .unwrap()
}

/// The authors' rows read naively: (generation, individual, fitness) from the `Fitness`
/// column, by position in their fixed header.
fn authors_rows(path: &Path) -> Vec<(u64, u64, f64)> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap().trim(),
        "Generation,Individual,DistanceDifference,StabilityRatio,Fitness"
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.trim().split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[4].parse().unwrap(),
            )
        })
        .collect()
}

/// Final-generation mean and best so far, computed naively.
fn final_and_best(rows: &[(u64, u64, f64)]) -> (f64, f64) {
    let last_gen = rows.iter().map(|r| r.0).max().unwrap();
    let last: Vec<f64> = rows
        .iter()
        .filter(|r| r.0 == last_gen)
        .map(|r| r.2)
        .collect();
    let best = rows.iter().map(|r| r.2).fold(f64::MIN, f64::max);
    (last.iter().sum::<f64>() / last.len() as f64, best)
}

#[test]
fn real_logs_import_and_report_their_final_mean_and_best() {
    let tmp = tempfile::tempdir().unwrap();
    let tree = tmp.path().join("tree");
    let out = scope(&[
        "import",
        "authors",
        s(&fixtures()),
        "--arm",
        "authors",
        "--out",
        s(&tree),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    // The fixture folder's README.md is not a CSV: ignored, no warning.
    assert!(!stderr.contains("warning"), "{stderr}");

    // Time-stamp order: the GA run (02:09:36) before the DCT run (02:35:46).
    let arm = tree.join("authors");
    for (i, file) in [GA, DCT].iter().enumerate() {
        let run = arm.join(format!("run-{i}"));
        let src = authors_rows(&fixtures().join(file));
        assert_eq!(src.len(), 100 + 2 * 5000, "{file}");
        let (final_mean, best) = final_and_best(&src);

        let sum = json(&run.join("summary.json"));
        assert_eq!(sum["finished"], true);
        assert_eq!(sum["generations"], 5000);
        assert_eq!(sum["generations_done"], 5000);
        assert_eq!(sum["evaluations"], 10100);
        assert_eq!(sum["method"], "authors");
        assert_eq!(sum["source"], *file);
        assert_eq!(sum["final_mean"].as_f64().unwrap(), final_mean, "{file}");
        assert_eq!(sum["best_so_far"].as_f64().unwrap(), best, "{file}");
        assert!(
            sum.get("seed").is_none() && sum.get("genome_len").is_none(),
            "{sum}"
        );

        let mut rdr = csv::Reader::from_path(run.join("evaluations.csv")).unwrap();
        assert_eq!(
            rdr.headers().unwrap(),
            vec![
                "Generation",
                "Individual",
                "DistanceDifference",
                "evaluation"
            ]
        );
        let mut n = 0;
        for (k, rec) in rdr.records().enumerate() {
            let rec = rec.unwrap();
            let (g, ind, f) = src[k];
            assert_eq!(rec[0].parse::<u64>().unwrap(), g, "{file} row {k}");
            assert_eq!(
                rec[1].parse::<u64>().unwrap(),
                ind - 1,
                "{file} row {k}: 0-based"
            );
            assert_eq!(rec[2].parse::<f64>().unwrap(), f, "{file} row {k}: exact");
            assert_eq!(rec[3].parse::<usize>().unwrap(), k + 1, "{file} row {k}");
            n += 1;
        }
        assert_eq!(n, src.len());
    }
    let imp = json(&arm.join("import.json"));
    assert_eq!(imp["imported"], 2);
    assert_eq!(imp["skipped"], 0);
    let files = imp["files"].as_array().unwrap();
    assert_eq!(files.len(), 2);
    assert_eq!(files[0]["file"], GA);
    assert_eq!(files[0]["stamp"], "250524_020936");
    assert_eq!(files[0]["status"], "imported");
    assert_eq!(files[0]["run"], 0);
    assert_eq!(files[1]["file"], DCT);
    assert_eq!(files[1]["run"], 1);

    // `scope status` counts the imported runs as finished (they have no progress.json).
    let out = scope(&["status", "--json", s(&tree)]);
    assert!(out.status.success());
    let st: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(st["methods"][0]["counts"]["finished"], 2, "{st}");
    assert_eq!(st["methods"][0]["runs"][1]["generation"], 5000, "{st}");

    // The report reads the imported tree (no genome_len, no seed) and gives the naive numbers.
    let out = scope(&["report", s(&tree), "--bootstrap", "100"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stats = json(&tree.join("stats.json"));
    let m = &stats["methods"][0];
    assert_eq!(m["name"], "authors");
    assert_eq!(m["runs"], 2);
    assert_eq!(m["skipped"], 0);
    assert_eq!(m["genome_len"], serde_json::json!([]));
    // summary.json and evaluations.csv agree (no "differs" warning); the one expected warning
    // is that the logs hold no genome to replay.
    let warnings = stats["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .all(|w| w.as_str().unwrap().contains("replay not written")),
        "{warnings:?}"
    );
    let floats = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let naive: Vec<(f64, f64)> = [GA, DCT]
        .iter()
        .map(|f| final_and_best(&authors_rows(&fixtures().join(f))))
        .collect();
    let (finals, bests) = (floats(&m["final_values"]), floats(&m["best_values"]));
    for (i, (f, b)) in naive.iter().enumerate() {
        assert!(
            (finals[i] - f).abs() <= 1e-12 * f.abs(),
            "run {i}: {} vs {f}",
            finals[i]
        );
        assert!(
            (bests[i] - b).abs() <= 1e-12 * b.abs(),
            "run {i}: {} vs {b}",
            bests[i]
        );
    }
    // The best so far bounds the final mean (the DCT sample is a run that never learned to
    // walk: 0.05 m at the end, the GA one 14.6 m).
    assert!(naive.iter().all(|(f, b)| b >= f), "{naive:?}");
}

#[test]
fn latest_keeps_the_most_recent_and_genes_is_recorded() {
    let tmp = tempfile::tempdir().unwrap();
    let tree = tmp.path().join("tree");
    let out = scope(&[
        "import",
        "authors",
        s(&fixtures()),
        "--arm",
        "scope",
        "--out",
        s(&tree),
        "--latest",
        "1",
        "--genes",
        "108",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("1 older ones left out"), "{stderr}");
    let arm = tree.join("scope");
    assert!(arm.join("run-0").is_dir());
    assert!(!arm.join("run-1").exists());
    let sum = json(&arm.join("run-0").join("summary.json"));
    assert_eq!(sum["source"], DCT, "the later stamp is kept");
    assert_eq!(sum["genome_len"], 108);
    let imp = json(&arm.join("import.json"));
    let files = imp["files"].as_array().unwrap();
    assert_eq!(files[0]["file"], GA);
    assert_eq!(files[0]["status"], "not_latest");
    assert!(files[0]["reason"].as_str().unwrap().contains("--latest 1"));
    assert_eq!(files[1]["status"], "imported");
    assert_eq!(imp["latest"], 1);

    // The same arm again: refused rather than mixed with the old runs.
    let again = scope(&[
        "import",
        "authors",
        s(&fixtures()),
        "--arm",
        "scope",
        "--out",
        s(&tree),
    ]);
    let err = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("not empty"), "{err}");
}

const HEAD: &str = "Generation,Individual,DistanceDifference,StabilityRatio,Fitness\r\n";

/// A small valid log: 3 initial genomes, then `gens` generations of two children.
fn small_log(gens: u64, base: f64) -> String {
    let mut t = HEAD.to_string();
    for i in 1..=3 {
        let f = base + 0.1 * i as f64;
        t += &format!("0,{i},{f},0.0,{f}\r\n");
    }
    for g in 1..=gens {
        for (k, ind) in [(0, 2), (1, 3)] {
            let f = base + g as f64 + 0.01 * k as f64;
            t += &format!("{g},{ind},{f},0.25,{f}\r\n");
        }
    }
    t
}

#[test]
fn broken_files_are_skipped_with_reasons_and_stamps_order_the_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    fs::create_dir_all(&src).unwrap();
    let good = small_log(3, 0.5);
    let files: Vec<(&str, String, Option<&str>)> = vec![
        // Three good ones: run order by stamp, the tie by file name (the " 2" suffix run).
        ("b_250101_000002.csv", small_log(3, 2.0), None),
        ("a_250101_000002 2.csv", small_log(2, 1.0), None),
        ("z_241231_235959.csv", good.clone(), None),
        // Broken ones, with a word of the reason each must give.
        (
            "ragged_250102_000000.csv",
            good.replacen("1,2,1.5,0.25,1.5", "1,2,1.5", 1),
            Some("line 5"),
        ),
        (
            "truncated_250103_000000.csv",
            good[..good.len() - 9].to_string(),
            Some("truncated"),
        ),
        (
            "foreign_250104_000000.csv",
            "Generation,Individual,DistanceDifference,evaluation\n0,0,1.0,1\n".into(),
            Some("not an authors' log"),
        ),
        ("nostamp.csv", good.clone(), Some("time stamp")),
        ("empty_250105_000000.csv", String::new(), Some("empty")),
        (
            "text_250106_000000.csv",
            good.replacen("0,2,0.7,0.0,0.7", "0,2,fast,0.0,fast", 1),
            Some("\"fast\" is not a finite number"),
        ),
        (
            "gap_250107_000000.csv",
            good.replace("\r\n2,", "\r\n4,"),
            Some("generation 4 follows generation 1"),
        ),
    ];
    for (name, text, _) in &files {
        fs::write(src.join(name), text).unwrap();
    }
    assert!(good.contains("1,2,1.5,0.25,1.5") && good.contains("0,2,0.7,0.0,0.7"));
    let tree = tmp.path().join("tree");
    let out = scope(&[
        "import",
        "authors",
        s(&src),
        "--arm",
        "mixed",
        "--out",
        s(&tree),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let imp = json(&tree.join("mixed").join("import.json"));
    assert_eq!(imp["imported"], 3, "{imp}");
    assert_eq!(imp["skipped"], 7, "{imp}");
    let recs = imp["files"].as_array().unwrap();
    for (name, _, reason) in &files {
        let rec = recs.iter().find(|r| r["file"] == *name).unwrap();
        match reason {
            None => assert_eq!(rec["status"], "imported", "{rec}"),
            Some(why) => {
                assert_eq!(rec["status"], "skipped", "{rec}");
                let got = rec["reason"].as_str().unwrap();
                assert!(got.contains(why), "{name}: {got}");
                // The same reason, one line, on stderr.
                let line = stderr
                    .lines()
                    .find(|l| l.contains(name))
                    .unwrap_or_else(|| panic!("no warning for {name}: {stderr}"));
                assert!(
                    line.starts_with("warning: skipped") && line.contains(got),
                    "{line}"
                );
            }
        }
    }
    let source =
        |i: usize| json(&tree.join(format!("mixed/run-{i}/summary.json")))["source"].clone();
    assert_eq!(source(0), "z_241231_235959.csv");
    assert_eq!(source(1), "a_250101_000002 2.csv");
    assert_eq!(source(2), "b_250101_000002.csv");
    assert!(!tree.join("mixed/run-3").exists());
    // run-1 is small_log(2, 1.0): its last generation 2 scored 1 + 2 + 0 and 1 + 2 + 0.01, the
    // best of all its rows.
    let sum = json(&tree.join("mixed/run-1/summary.json"));
    assert_eq!(sum["generations"], 2);
    assert_eq!(sum["evaluations"], 3 + 2 * 2);
    let (c0, c1) = (1.0 + 2.0 + 0.01 * 0.0, 1.0 + 2.0 + 0.01 * 1.0);
    assert_eq!(sum["final_mean"].as_f64().unwrap(), (c0 + c1) / 2.0);
    assert_eq!(sum["best_so_far"].as_f64().unwrap(), c1);

    // Nothing importable: a one-line error, nothing written.
    let bad = tmp.path().join("bad");
    fs::create_dir_all(&bad).unwrap();
    fs::write(bad.join("x_250101_000000.csv"), "a,b\n1,2\n").unwrap();
    let out = scope(&[
        "import",
        "authors",
        s(&bad),
        "--arm",
        "x",
        "--out",
        s(&tree),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("nothing to import") && err.contains("not an authors' log"),
        "{err}"
    );
    assert!(!tree.join("x").exists());
    // A bad arm name names the flag and what is allowed.
    let out = scope(&[
        "import",
        "authors",
        s(&src),
        "--arm",
        "../up",
        "--out",
        s(&tree),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("--arm") && err.contains("allowed"), "{err}");
}
