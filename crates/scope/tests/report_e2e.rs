//! End to end: `scope::report::write_report` on a small run tree written here in the
//! documented run-folder format (docs/design.md), with the report's numbers checked against
//! values computed independently from what was written.

use std::fs;
use std::path::Path;

use serde_json::Value;

const POP: usize = 4;
const GENS: usize = 5;

/// The fitness of individual `ind` of generation `g` in run `r` of `method`: `raw` learns fast
/// then stalls, `scope` learns steadily and overtakes at the end. Small per-run and
/// per-individual offsets keep every value distinct (no ties).
fn fitness(method: &str, r: usize, g: usize, ind: usize) -> f64 {
    let (g, r, i) = (g as f64, r as f64, ind as f64);
    match method {
        "scope" => 0.5 + 0.5 * g + 0.1 * r + 0.01 * i,
        "raw" => 0.5 + 1.0 * g.min(2.0) + 0.08 * g + 0.1 * r + 0.01 * i + 0.001,
        _ => 0.3 + 0.2 * g + 0.1 * r + 0.01 * i + 0.002,
    }
}

/// All evaluations of one run: (generation, individual, fitness).
fn evaluations(method: &str, r: usize) -> Vec<(usize, usize, f64)> {
    let mut rows: Vec<_> = (0..POP).map(|i| (0, i, fitness(method, r, 0, i))).collect();
    for g in 1..=GENS {
        rows.extend((0..2).map(|i| (g, i, fitness(method, r, g, i))));
    }
    rows
}

fn write_run(root: &Path, method: &str, r: usize, finished: bool, summary_final: Option<f64>) {
    let dir = root.join(method).join(format!("run-{r}"));
    fs::create_dir_all(&dir).unwrap();
    let rows = evaluations(method, r);
    let mut csv = String::from(
        "Generation,Individual,DistanceDifference,evaluation,tipped_over,rate_clamps,\
         limit_clamps,sim_fault,body_height_min_m,body_height_max_m\n",
    );
    for (k, (g, i, f)) in rows.iter().enumerate() {
        csv += &format!("{g},{i},{f},{k},false,0,0,,0.5,0.9\n");
    }
    fs::write(dir.join("evaluations.csv"), csv).unwrap();
    let last: Vec<f64> = rows.iter().filter(|x| x.0 == GENS).map(|x| x.2).collect();
    let final_mean = summary_final.unwrap_or((last[0] + last[1]) / 2.0);
    let best = rows.iter().map(|x| x.2).fold(f64::MIN, f64::max);
    let genome_len = if method == "raw" { 5400 } else { 108 };
    let summary = serde_json::json!({
        "method": method, "seed": 100 + r, "generations": GENS,
        "generations_done": if finished { GENS } else { 2 }, "finished": finished,
        "evaluations": rows.len(), "final_mean": final_mean, "best_so_far": best,
        "best_genome": [0.0, 1.0], "genome_len": genome_len, "best_generation": 1,
        "sim_faults": 0, "version": "0.1.0", "config_hash": "sha256:abc",
        "timing": {"evals_per_s": 10.0, "wall_s": 12.0 + r as f64},
    });
    fs::write(dir.join("summary.json"), summary.to_string()).unwrap();
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

fn sample_sd(xs: &[f64]) -> f64 {
    let m = mean(xs);
    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt()
}

/// U of `a` by counting pairs, and the exact one-sided p P(U ≥ u) by enumerating every way to
/// choose which of the n1 + n2 ranks belong to `a` (no ties in this test).
fn u_and_exact_p(a: &[f64], b: &[f64]) -> (f64, f64) {
    let u: f64 = a
        .iter()
        .map(|x| b.iter().filter(|y| x > *y).count() as f64)
        .sum();
    let (n1, n) = (a.len(), a.len() + b.len());
    let (mut hits, mut total) = (0, 0);
    for mask in 0u32..(1 << n) {
        if mask.count_ones() as usize != n1 {
            continue;
        }
        // U of a subset of ranks = Σ ranks − n1(n1+1)/2.
        let r: usize = (0..n).filter(|i| mask >> i & 1 == 1).map(|i| i + 1).sum();
        total += 1;
        hits += ((r - n1 * (n1 + 1) / 2) as f64 >= u) as usize;
    }
    (u, hits as f64 / total as f64)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn report_numbers_match_the_run_files() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    for r in 0..3 {
        write_run(root, "scope", r, true, None);
        write_run(root, "raw", r, true, None);
    }
    write_run(root, "topk", 0, true, None);
    write_run(root, "topk", 1, true, Some(99.0)); // summary disagrees with the CSV: a warning
    // Left out: an unfinished run, and a run that has only a progress file.
    write_run(root, "scope", 3, false, None);
    let running = root.join("raw/run-3");
    fs::create_dir_all(&running).unwrap();
    fs::write(
        running.join("progress.json"),
        r#"{"state":"running","generation":7,"generations":5}"#,
    )
    .unwrap();
    // The replay hook: scope has its page, raw does not.
    fs::write(
        root.join("scope").join(scope::report::REPLAY_FILE),
        "<html></html>",
    )
    .unwrap();

    let opts = scope::report::ReportOptions {
        paper_overlay: true,
        bootstrap: 500,
        seed: 3,
        ..Default::default()
    };
    let (_, files) = scope::report::write_report(root, &opts).unwrap();

    // Files exist and are what they claim.
    let png = fs::read(files.png.unwrap()).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = fs::read_to_string(files.svg.unwrap()).unwrap();
    assert!(svg.contains("generation") && svg.contains("SCOPE (paper)"));
    let md = fs::read_to_string(&files.markdown).unwrap();
    let stats: Value = serde_json::from_str(&fs::read_to_string(&files.stats).unwrap()).unwrap();

    // Methods in report order, raw last; skipped runs counted with reasons.
    let names: Vec<&str> = stats["methods"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["scope", "topk", "raw"]);
    let skipped = stats["skipped"].as_array().unwrap();
    assert_eq!(skipped.len(), 2, "{skipped:?}");
    assert!(
        md.contains("not finished (summary.json: 2/5 generations)"),
        "{md}"
    );
    assert!(
        md.contains("not finished (running at generation 7/5)"),
        "{md}"
    );
    assert!(
        stats["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("final_mean 99")),
        "{}",
        stats["warnings"]
    );

    let method = |name: &str| {
        stats["methods"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["name"] == name)
            .unwrap()
            .clone()
    };
    let finals = |name: &str, runs: usize| -> Vec<f64> {
        (0..runs)
            .map(|r| (fitness(name, r, GENS, 0) + fitness(name, r, GENS, 1)) / 2.0)
            .collect()
    };
    let bests = |name: &str, runs: usize| -> Vec<f64> {
        (0..runs)
            .map(|r| {
                evaluations(name, r)
                    .iter()
                    .map(|x| x.2)
                    .fold(f64::MIN, f64::max)
            })
            .collect()
    };
    for name in ["scope", "raw"] {
        let m = method(name);
        assert_eq!(m["runs"], 3);
        assert_eq!(m["skipped"], 1);
        let (f, b) = (finals(name, 3), bests(name, 3));
        let fs_ = &m["final_generation"];
        assert!(
            close(fs_["mean"].as_f64().unwrap(), mean(&f)),
            "{name} {fs_}"
        );
        assert!(
            close(fs_["sd"].as_f64().unwrap(), sample_sd(&f)),
            "{name} {fs_}"
        );
        assert!(close(fs_["median"].as_f64().unwrap(), f[1]), "{name} {fs_}");
        assert!(
            close(m["best_so_far"]["mean"].as_f64().unwrap(), mean(&b)),
            "{name}"
        );
        // The mean curve: generation 0 = mean of the population, then the children.
        let curve = floats(&m["curve"]["mean"]);
        assert_eq!(curve.len(), GENS + 1);
        for (g, &c) in curve.iter().enumerate() {
            let per_run: Vec<f64> = (0..3)
                .map(|r| {
                    let rows: Vec<f64> = evaluations(name, r)
                        .iter()
                        .filter(|x| x.0 == g)
                        .map(|x| x.2)
                        .collect();
                    mean(&rows)
                })
                .collect();
            assert!(close(c, mean(&per_run)), "{name} generation {g}");
        }
        // The paper's table shows our curve at generation 0.
        assert!(md.contains(&format!("{:.2}", curve[0])));
        assert!(
            md.contains(&format!("{:.2}", mean(&f))),
            "{name} final mean in report.md"
        );
    }
    assert_eq!(method("scope")["genome_len"][0], 108);
    assert_eq!(method("scope")["wall_s_mean"], 13.0); // timing.wall_s of runs 0, 1, 2
    assert_eq!(method("raw")["genome_len"][0], 5400);

    // Comparisons: scope vs raw and topk vs raw (every method against raw).
    let comps = stats["comparisons"].as_array().unwrap();
    let pairs: Vec<(String, String)> = comps
        .iter()
        .map(|c| {
            (
                c["a"].as_str().unwrap().into(),
                c["b"].as_str().unwrap().into(),
            )
        })
        .collect();
    assert_eq!(
        pairs,
        [
            ("scope".into(), "raw".into()),
            ("topk".into(), "raw".into())
        ]
    );
    let c = &comps[0];
    for (key, a, b) in [
        ("final_generation", finals("scope", 3), finals("raw", 3)),
        ("best_so_far", bests("scope", 3), bests("raw", 3)),
    ] {
        let (u, p) = u_and_exact_p(&a, &b);
        let mw = &c[key]["mann_whitney"];
        assert_eq!(mw["method"], "exact", "{key}: n = 3 + 3 without ties");
        assert_eq!(mw["alternative"], "greater");
        assert!(
            close(mw["u"].as_f64().unwrap(), u),
            "{key}: {mw} vs U = {u}"
        );
        assert!(
            close(mw["p"].as_f64().unwrap(), p),
            "{key}: {mw} vs p = {p}"
        );
        let pairs_won = u / 9.0;
        assert!(close(c[key]["a12"].as_f64().unwrap(), pairs_won), "{key}");
        assert!(close(
            c[key]["cliffs_delta"].as_f64().unwrap(),
            2.0 * pairs_won - 1.0
        ));
        let ci = &c[key]["median_diff"];
        assert!(
            close(ci["estimate"].as_f64().unwrap(), a[1] - b[1]),
            "{key}"
        );
        assert!(ci["lo"].as_f64().unwrap() <= ci["hi"].as_f64().unwrap());
        assert!(
            md.contains(&format!("U = {u:.0}, p = {p:.4} (exact)")),
            "{key}: {md}"
        );
    }
    // raw leads at generations 1-4, scope is above at 5 (the last): overtakes at 5.
    assert_eq!(c["curves"]["first_above"], 5);
    assert_eq!(c["curves"]["overtakes_at"], 5);
    assert_eq!(c["curves"]["smoothing_window"], 1);
    assert!(
        md.contains("scope's mean curve overtakes raw's at generation 5 and stays above"),
        "{md}"
    );
    // topk starts lower and learns slower: never above.
    assert_eq!(comps[1]["curves"]["first_above"], Value::Null);
    assert_eq!(comps[1]["curves"]["overtakes_at"], Value::Null);
    assert!(
        md.contains("topk's mean curve never rises above raw's"),
        "{md}"
    );

    // Replay hook.
    assert!(
        md.contains("[best-replay.html](scope/best-replay.html)"),
        "{md}"
    );
    assert!(md.contains("scope replay --genome"), "{md}");
    assert!(md.contains("![Fitness curves](curves.png)"));

    // Deterministic: the same options give the same stats.json.
    let again = fs::read_to_string(&files.stats).unwrap();
    scope::report::write_report(root, &opts).unwrap();
    assert_eq!(fs::read_to_string(&files.stats).unwrap(), again);
    // No temporary files left behind.
    for e in fs::read_dir(root).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.starts_with('.'), "left {n}");
    }
}

#[test]
fn the_papers_table_appears_only_beside_the_papers_arms() {
    let tmp = tempfile::tempdir().unwrap();
    for r in 0..3 {
        write_run(tmp.path(), "quad-scope", r, true, None);
        write_run(tmp.path(), "quad-raw", r, true, None);
        for arm in ["quad-scope", "quad-raw"] {
            let run = tmp.path().join(arm).join(format!("run-{r}"));
            fs::write(run.join("best.json"), "{}").unwrap();
        }
    }
    let opts = scope::report::ReportOptions {
        control: Some("quad-raw".into()),
        ..Default::default()
    };
    scope::report::write_report(tmp.path(), &opts).unwrap();
    let md = fs::read_to_string(tmp.path().join("report.md")).unwrap();
    assert!(md.contains("quad-scope vs quad-raw"), "{md}");
    assert!(!md.contains("The paper's numbers"), "{md}");
    // Written elsewhere, the report's links still reach the genomes.
    let elsewhere = tmp.path().join("docs").join("q");
    let (report, _) = scope::report::write_report(
        tmp.path(),
        &scope::report::ReportOptions {
            out: Some(elsewhere.clone()),
            ..opts.clone()
        },
    )
    .unwrap();
    for m in &report.methods {
        let b = m.best_run.as_ref().unwrap();
        assert!(elsewhere.join(&b.genome).is_file(), "{}", b.genome);
    }
    write_run(tmp.path(), "scope", 0, true, None);
    scope::report::write_report(tmp.path(), &opts).unwrap();
    let md = fs::read_to_string(tmp.path().join("report.md")).unwrap();
    assert!(md.contains("The paper's numbers beside ours"), "{md}");
}

#[test]
fn an_added_arm_stays_beside_the_selected_arms() {
    let tmp = tempfile::tempdir().unwrap();
    let (here, there) = (tmp.path().join("here"), tmp.path().join("there"));
    for r in 0..3 {
        for arm in ["scope", "raw", "extra"] {
            write_run(&here, arm, r, true, None);
        }
        write_run(&there, "scope", r, true, None);
    }
    let opts = scope::report::ReportOptions {
        arms: Some(vec!["raw".into()]),
        control: Some("scope".into()),
        add: vec![("flat".into(), there.join("scope"))],
        ..Default::default()
    };
    let (report, _) = scope::report::write_report(&here, &opts).unwrap();
    let names: Vec<&str> = report.methods.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["raw", "scope", "flat"]);
    // The added arm's replay page goes beside its own runs, not into this tree.
    assert!(!here.join("flat").exists());
}

#[test]
fn pairwise_comparisons_follow_the_stated_direction() {
    let tmp = tempfile::tempdir().unwrap();
    for r in 0..3 {
        for arm in ["scope", "raw", "extra"] {
            write_run(tmp.path(), arm, r, true, None);
        }
    }
    // As `scope experiment run` records it: raw is predicted below the control, extra above.
    fs::write(
        tmp.path().join("experiment.toml"),
        "arms = [\"scope\", \"raw\", \"extra\"]\nhashes = [\"a\", \"b\", \"c\"]\nruns = 3\n\
         seed_base = 100\ncontrol = \"scope\"\nalternatives = [\"\", \"less\", \"greater\"]\n",
    )
    .unwrap();
    let (report, _) = scope::report::write_report(tmp.path(), &Default::default()).unwrap();
    let mut pairs: Vec<(&str, &str)> = report
        .comparisons
        .iter()
        .map(|c| (c.a.as_str(), c.b.as_str()))
        .collect();
    pairs.sort();
    assert_eq!(pairs, [("extra", "scope"), ("scope", "raw")]);
    // Both tables then test the same hypothesis: p(scope > raw) = p(raw < scope).
    let raw = report.vs_control.iter().find(|r| r.arm == "raw").unwrap();
    assert_eq!(raw.tested, scope::stats::Alternative::Less);
    let pair = &report
        .comparisons
        .iter()
        .find(|c| c.b == "raw")
        .unwrap()
        .final_generation
        .mann_whitney;
    assert!(close(pair.p, raw.p_less), "{} vs {}", pair.p, raw.p_less);
    let finals = |name: &str| -> Vec<f64> {
        (0..3)
            .map(|r| (fitness(name, r, GENS, 0) + fitness(name, r, GENS, 1)) / 2.0)
            .collect()
    };
    let (u, p) = u_and_exact_p(&finals("scope"), &finals("raw"));
    assert!(
        close(pair.u, u) && close(pair.p, p),
        "{pair:?} vs U = {u}, p = {p}"
    );
    let md = fs::read_to_string(tmp.path().join("report.md")).unwrap();
    assert!(
        md.contains("Mann–Whitney U (scope > raw, one-sided)"),
        "{md}"
    );
    // One quantity, one CI: the pairwise table's median difference is the control table's,
    // negated where the pair is (control, arm).
    let pair_ci = |b: &str| {
        let c = report.comparisons.iter().find(|c| c.b == b || c.a == b);
        c.unwrap().final_generation.median_diff.clone()
    };
    let (p, v) = (pair_ci("raw"), &raw.median_diff);
    assert_eq!((p.estimate, p.lo, p.hi), (-v.estimate, -v.hi, -v.lo));
    let extra = report.vs_control.iter().find(|r| r.arm == "extra").unwrap();
    let p = pair_ci("extra");
    let v = &extra.median_diff;
    assert_eq!((p.estimate, p.lo, p.hi), (v.estimate, v.lo, v.hi));
    assert!(p.lo < p.hi, "a degenerate interval tests nothing: {p:?}");
}

#[test]
fn empty_or_missing_tree_is_a_one_line_error() {
    let tmp = tempfile::tempdir().unwrap();
    let err = scope::report::write_report(tmp.path(), &Default::default()).unwrap_err();
    assert!(err.to_string().contains("no run folders"), "{err}");
    let err =
        scope::report::write_report(&tmp.path().join("nope"), &Default::default()).unwrap_err();
    assert!(!err.to_string().contains('\n'), "{err}");
}

#[test]
fn malformed_csv_skips_the_run_with_the_line_number() {
    let tmp = tempfile::tempdir().unwrap();
    for r in 0..2 {
        write_run(tmp.path(), "scope", r, true, None);
    }
    let csv = tmp.path().join("scope/run-1/evaluations.csv");
    // Line 3 = the second evaluation (Generation 0, Individual 1): a bad fitness.
    let text = fs::read_to_string(&csv).unwrap();
    fs::write(&csv, text.replacen("\n0,1,", "\n0,1,oops", 1)).unwrap();
    let (rep, _) = scope::report::write_report(tmp.path(), &Default::default()).unwrap();
    assert_eq!(rep.methods[0].runs, 1);
    assert_eq!(rep.skipped.len(), 1);
    assert!(
        rep.skipped[0].reason.contains("line 3") && rep.skipped[0].reason.contains("oops"),
        "{:?}",
        rep.skipped
    );
    assert!(rep.comparisons.is_empty());
}

#[test]
fn cli_writes_the_files_and_fails_in_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    for r in 0..2 {
        write_run(tmp.path(), "scope", r, true, None);
        write_run(tmp.path(), "raw", r, true, None);
    }
    let bin = env!("CARGO_BIN_EXE_scope");
    let dir = tmp.path().to_str().unwrap();
    let out = std::process::Command::new(bin)
        .args([
            "report",
            dir,
            "--bootstrap",
            "200",
            "--seed",
            "1",
            "--paper-overlay",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["report.md", "stats.json", "curves.svg", "curves.png"] {
        assert!(tmp.path().join(f).is_file(), "{f} missing");
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("scope > raw"), "{stdout}");

    let out = std::process::Command::new(bin)
        .args(["report", dir, "--bootstrap", "0"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let empty = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(bin)
        .args(["report", empty.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("no run folders"), "{err}");
}
