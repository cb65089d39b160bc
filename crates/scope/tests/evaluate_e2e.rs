//! `scope evaluate` end to end: a tree of tiny evolved runs through a suite, at one and two
//! threads, with a control arm; bad suites as one-line errors that leave earlier output alone.

use std::fs;
use std::path::Path;
use std::process::Command;

use scope::config::{Config, Method};
use scope::evolve::{self, RunOptions};

fn tiny(method: Method, seed: u64) -> Config {
    let mut c = Config::default();
    c.run.method = method;
    c.run.seed = seed;
    c.run.generations = 2;
    c.ga.population = 6;
    c.ga.tournament = 4;
    // One cycle and a bit: the suite's bookkeeping is under test, not the gait.
    c.sim.trial_steps = 120;
    c
}

fn tree(root: &Path) {
    for (arm, method) in [("scope", Method::Scope), ("open-loop", Method::OpenLoop)] {
        for run in 0..3u64 {
            let dir = root.join(arm).join(format!("run-{run:02}"));
            evolve::run(&tiny(method, 1 + run), &dir, RunOptions::default()).unwrap();
        }
    }
}

const SUITE: &str = r#"
[suite]
trials = 2
control = "scope"
[[condition]]
name = "flat"
[[condition]]
name = "kick"
sim = { push = { velocity_m_s = 1.0, first_s = 1.0 } }
[[condition]]
name = "rm-missing"
sim = { damage = [ { leg = "RM", kind = "missing" } ] }
"#;

/// `scope evaluate --tree TREE --suite SUITE --out OUT` and `extra`.
fn evaluate(tree: &Path, suite: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "evaluate",
        "--tree",
        tree.to_str().unwrap(),
        "--suite",
        suite.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    scope(&args)
}

fn scope(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_scope"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_tree_through_a_suite_gives_the_same_table_for_any_jobs_and_tests_against_the_control() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path().join("tree");
    tree(&t);
    let suite = tmp.path().join("s.toml");
    fs::write(&suite, SUITE).unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for (out, jobs) in [(&a, "1"), (&b, "2")] {
        let o = evaluate(&t, &suite, out, &["--jobs", jobs, "--format", "csv"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let ta = fs::read_to_string(a.join("evaluations.csv")).unwrap();
    assert_eq!(ta, fs::read_to_string(b.join("evaluations.csv")).unwrap());
    // 6 runs × (flat 1 + kick 2 + rm-missing 1) trials, plus the header.
    assert_eq!(ta.lines().count(), 1 + 6 * 4);
    assert!(ta.starts_with("arm,run,seed,condition,trial,distance_m,tipped_over,fault,"));
    let s: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["control"], "scope");
    assert_eq!(s["arms"], serde_json::json!(["open-loop", "scope"]));
    // open-loop against scope under kick and rm-missing (not under the reference).
    let tests = s["tests"].as_array().unwrap();
    assert_eq!(tests.len(), 2);
    assert!(
        tests
            .iter()
            .all(|t| t["arm"] == "open-loop" && t["n"] == serde_json::json!([3, 3]))
    );
    // Retained distance under the reference is 1 for every arm.
    for c in s["cells"].as_array().unwrap() {
        if c["condition"] == "flat" {
            assert_eq!(c["median_retained"], 1.0);
        }
    }
    // The cell's median retained distance is the median over runs of (median over the run's
    // trials) ÷ (its flat distance), recomputed here from the table.
    let rows: Vec<Vec<String>> = ta
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let dist = |arm: &str, run: &str, cond: &str| -> f64 {
        let mut d: Vec<f64> = rows
            .iter()
            .filter(|r| r[0] == arm && r[1] == run && r[3] == cond)
            .map(|r| r[5].parse().unwrap())
            .collect();
        d.sort_by(f64::total_cmp);
        if d.len() % 2 == 1 {
            d[d.len() / 2]
        } else {
            (d[d.len() / 2 - 1] + d[d.len() / 2]) / 2.0
        }
    };
    let mut ret: Vec<f64> = ["0", "1", "2"]
        .iter()
        .map(|r| dist("scope", r, "kick") / dist("scope", r, "flat"))
        .collect();
    ret.sort_by(f64::total_cmp);
    let cell = s["cells"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["arm"] == "scope" && c["condition"] == "kick")
        .unwrap();
    assert!((cell["median_retained"].as_f64().unwrap() - ret[1]).abs() < 1e-12);
    // Along-track retained: each trial's displacement (dx_m, dy_m, the last two columns)
    // projected on the direction of the run's flat displacement, over the flat distance; its
    // median over the run's trials, then over runs. On flat ground it is 1.
    let disp = |r: &Vec<String>| -> (f64, f64) { (r[12].parse().unwrap(), r[13].parse().unwrap()) };
    let mut along: Vec<f64> = ["0", "1", "2"]
        .iter()
        .map(|run| {
            let of = |cond: &str| -> Vec<(f64, f64)> {
                rows.iter()
                    .filter(|r| r[0] == "scope" && r[1] == *run && r[3] == cond)
                    .map(disp)
                    .collect()
            };
            let (fx, fy) = of("flat")[0];
            let a: Vec<f64> = of("kick")
                .iter()
                .map(|(x, y)| (x * fx + y * fy) / (fx * fx + fy * fy))
                .collect();
            (a[0] + a[1]) / 2.0
        })
        .collect();
    along.sort_by(f64::total_cmp);
    assert!((cell["median_along_retained"].as_f64().unwrap() - along[1]).abs() < 1e-9);
    for c in s["cells"].as_array().unwrap() {
        if c["condition"] == "flat" {
            assert!((c["median_along_retained"].as_f64().unwrap() - 1.0).abs() < 1e-12);
        }
    }
    let md = fs::read_to_string(a.join("report.md")).unwrap();
    assert!(md.contains("## Against the control `scope`") && md.contains("heatmap.png"));
    assert!(a.join("heatmap.png").exists());

    // --which final: the final batch's genomes (final.json), not the best ones.
    let f = tmp.path().join("f");
    let o = evaluate(
        &t,
        &suite,
        &f,
        &["--which", "final", "--arms", "scope", "--format", "csv"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let tf = fs::read_to_string(f.join("evaluations.csv")).unwrap();
    let best_scope: Vec<&str> = ta.lines().filter(|l| l.starts_with("scope,")).collect();
    let final_scope: Vec<&str> = tf.lines().skip(1).collect();
    assert_eq!(final_scope.len(), best_scope.len());
    assert_ne!(final_scope, best_scope);

    // Bad suites: one line naming the condition and the field; the folder's files unchanged.
    let before = fs::read(a.join("summary.json")).unwrap();
    for (bad, expect) in [
        (
            SUITE.replace("velocity_m_s = 1.0", "velocity_m_s = -1.0"),
            "sim.push.velocity_m_s = -1",
        ),
        (SUITE.replace("\"RM\"", "\"R9\""), "sim.damage.leg = \"R9\""),
        (
            SUITE.replace("rm-missing", "kick"),
            "\"kick\" is given twice",
        ),
        (SUITE.replace("first_s", "frist_s"), "frist_s"),
        ("[suite]\n".to_string(), "no [[condition]]"),
    ] {
        fs::write(&suite, &bad).unwrap();
        let o = evaluate(&t, &suite, &a, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(err.contains(expect), "{expect}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert_eq!(fs::read(a.join("summary.json")).unwrap(), before);
    }
}

#[test]
fn an_interrupted_evaluation_exits_75_and_the_same_command_finishes_it_identically() {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let tmp = tempfile::tempdir().unwrap();
    let genome = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs/results/default-physics/best-scope.json");
    let suite = tmp.path().join("s.toml");
    fs::write(
        &suite,
        "[suite]\ntrials = 120\n[[condition]]\nname = \"flat\"\n[[condition]]\nname = \"push\"\n\
         sim = { trial_steps = 150, push = { force_n = 300, first_s = 1.0, every_s = 1.0 } }\n",
    )
    .unwrap();
    let args = |out: &Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_scope"));
        c.args(["evaluate", "--genome", genome.to_str().unwrap(), "--suite"])
            .arg(&suite)
            .args(["--jobs", "1", "--format", "csv", "--out"])
            .arg(out)
            .stdin(Stdio::null());
        c
    };
    let a = tmp.path().join("a");
    assert!(args(&a).output().unwrap().status.success());
    let b = tmp.path().join("b");
    let child = args(&b).stderr(Stdio::piped()).spawn().unwrap();
    let t0 = Instant::now();
    while fs::read_to_string(b.join("journal.csv"))
        .map(|s| s.lines().count() < 10)
        .unwrap_or(true)
    {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "evaluation did not start"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(
        Command::new("kill")
            .arg("-INT")
            .arg(child.id().to_string())
            .status()
            .unwrap()
            .success()
    );
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        assert_eq!(out.status.code(), Some(75), "{err}");
        assert!(err.contains("run the same command again"), "{err}");
        assert!(!b.join("evaluations.csv").exists());
        assert!(args(&b).output().unwrap().status.success());
    }
    assert_eq!(
        fs::read(a.join("evaluations.csv")).unwrap(),
        fs::read(b.join("evaluations.csv")).unwrap()
    );
}
