//! `scope status` on synthetic run trees (every state, corrupt and partial files, pending array
//! tasks) and on a real finished `scope evolve` run.

use std::fs;
use std::path::Path;
use std::process::Command;

use scope::evolve::Progress;
use scope::status::{self, RunState};

fn this_host() -> String {
    fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

/// A `progress.json` exactly as `scope evolve` writes it (its own struct).
fn progress(dir: &Path, state: &str, generation: u64, generations: u64, error: Option<&str>) {
    fs::create_dir_all(dir).unwrap();
    let p = Progress {
        state: state.into(),
        generation,
        generations,
        evaluations: 100 + 2 * generation,
        pid: std::process::id(),
        host: this_host(),
        updated_unix: 1_700_000_000,
        error: error.map(str::to_string),
    };
    fs::write(
        dir.join("progress.json"),
        serde_json::to_string_pretty(&p).unwrap(),
    )
    .unwrap();
}

fn summary(dir: &Path, finished: bool) {
    fs::write(
        dir.join("summary.json"),
        format!("{{\"finished\": {finished}, \"generations\": 50}}"),
    )
    .unwrap();
}

/// The tree of a 2 × 4 array with runs in every state, plus an extra folder and junk.
///
/// | run | what is on disk | expected |
/// |---|---|---|
/// | scope/run-0 | finished progress + summary | finished, gen 50 |
/// | scope/run-1 | running (this process: alive) | running, gen 20 |
/// | scope/run-2 | interrupted | interrupted, gen 30 |
/// | scope/run-3 | no folder (pending task) | not started |
/// | raw/run-0 | progress.json cut mid-write | unreadable |
/// | raw/run-1 | failed with an error | failed, gen 5 |
/// | raw/run-2 | folder with config.toml only | not started |
/// | raw/run-3 | finished progress, no summary | unreadable |
/// | raw/run-7 | beyond compare.toml: unknown state | unreadable (listed anyway) |
fn tree(root: &Path) {
    fs::create_dir_all(root).unwrap();
    fs::write(
        root.join("compare.toml"),
        "methods = [\"scope\", \"raw\"]\nruns = 4\nseed_base = 1\n[config.run]\ngenerations = 50\n",
    )
    .unwrap();
    let s = root.join("scope");
    progress(&s.join("run-0"), "finished", 50, 50, None);
    summary(&s.join("run-0"), true);
    progress(&s.join("run-1"), "running", 20, 50, None);
    progress(&s.join("run-2"), "interrupted", 30, 50, None);
    let r = root.join("raw");
    progress(&r.join("run-0"), "running", 10, 50, None);
    let full = fs::read(r.join("run-0").join("progress.json")).unwrap();
    fs::write(
        r.join("run-0").join("progress.json"),
        &full[..full.len() / 2],
    )
    .unwrap();
    progress(
        &r.join("run-1"),
        "failed",
        5,
        50,
        Some("simulator fault: NaN in qacc"),
    );
    fs::create_dir_all(r.join("run-2")).unwrap();
    fs::write(r.join("run-2").join("config.toml"), "").unwrap();
    progress(&r.join("run-3"), "finished", 50, 50, None);
    progress(&r.join("run-7"), "paused", 1, 50, None);
    // Not run folders: ignored.
    fs::create_dir_all(root.join("logs")).unwrap();
    fs::create_dir_all(r.join("run-x")).unwrap();
    fs::write(root.join("scope.sbatch"), "#!/bin/bash\n").unwrap();
}

#[test]
fn every_state_is_counted_and_corrupt_files_are_reported_not_fatal() {
    let tmp = tempfile::tempdir().unwrap();
    tree(tmp.path());
    let t = status::scan(tmp.path()).unwrap();
    assert_eq!(t.expected_runs, Some(4));
    assert_eq!(t.spec_problem, None);
    let names: Vec<&str> = t.methods.iter().map(|m| m.method.as_str()).collect();
    assert_eq!(names, ["scope", "raw"]);

    let states = |m: usize| -> Vec<(usize, RunState, Option<u64>)> {
        t.methods[m]
            .runs
            .iter()
            .map(|r| (r.index, r.state, r.generation))
            .collect()
    };
    use RunState::*;
    assert_eq!(
        states(0),
        vec![
            (0, Finished, Some(50)),
            (1, Running, Some(20)),
            (2, Interrupted, Some(30)),
            (3, NotStarted, None),
        ]
    );
    assert_eq!(
        states(1),
        vec![
            (0, Unreadable, None),
            (1, Failed, Some(5)),
            (2, NotStarted, None),
            (3, Unreadable, Some(50)),
            (7, Unreadable, Some(1)),
        ]
    );
    let raw = &t.methods[1];
    assert!(
        raw.runs[0]
            .detail
            .as_deref()
            .unwrap()
            .starts_with("progress.json: ")
    );
    assert_eq!(
        raw.runs[1].detail.as_deref(),
        Some("simulator fault: NaN in qacc")
    );
    assert!(
        raw.runs[3]
            .detail
            .as_deref()
            .unwrap()
            .contains("summary.json")
    );
    assert!(raw.runs[4].detail.as_deref().unwrap().contains("`paused`"));
    // This test process is alive, so the running run is not flagged as stale.
    assert_eq!(t.methods[0].runs[1].detail, None);

    assert_eq!(t.methods[0].count(Finished), 1);
    assert_eq!(t.count(Unreadable), 3);
    assert_eq!(t.count(NotStarted), 2);
    assert_eq!(t.total(), 9);
    // min / lower median / max over the runs that report a generation.
    assert_eq!(t.methods[0].generation_range(), Some((20, 30, 50)));
    assert_eq!(t.methods[1].generation_range(), Some((1, 5, 50)));
}

#[test]
fn table_and_json_agree_with_the_scan() {
    let tmp = tempfile::tempdir().unwrap();
    tree(tmp.path());
    let t = status::scan(tmp.path()).unwrap();
    let table = status::render_table(&t, false);
    let row = |m: &str| {
        table
            .lines()
            .find(|l| l.starts_with(m))
            .unwrap()
            .split_whitespace()
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    // method runs finished running interrupted failed not-started unreadable gen
    assert_eq!(
        row("scope")[..8],
        ["scope", "4", "1", "1", "1", "0", "1", "0"]
    );
    assert_eq!(row("raw")[..8], ["raw", "5", "0", "0", "0", "1", "1", "3"]);
    assert!(table.contains("20/30/50 of 50"), "{table}");
    assert!(
        table.contains("raw/run-1: failed, generation 5 of 50"),
        "{table}"
    );
    assert!(
        !table.contains("scope/run-0:"),
        "finished runs are listed only with --all"
    );
    assert!(status::render_table(&t, true).contains("scope/run-0: finished"));

    let v: serde_json::Value = serde_json::from_str(&status::render_json(&t)).unwrap();
    assert_eq!(v["total"], 9);
    assert_eq!(v["methods"][1]["counts"]["unreadable"], 3);
    assert_eq!(v["methods"][1]["counts"]["not_started"], 1);
    assert_eq!(v["methods"][0]["runs"][2]["state"], "interrupted");
    assert_eq!(
        v["methods"][0]["generation_min_median_max"],
        serde_json::json!([20, 30, 50])
    );
}

#[test]
fn a_running_run_whose_process_is_gone_is_flagged() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("scope").join("run-0");
    progress(&dir, "running", 3, 50, None);
    // A pid that existed and has exited.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let text = fs::read_to_string(dir.join("progress.json")).unwrap();
    let text = text.replace(
        &format!("\"pid\": {}", std::process::id()),
        &format!("\"pid\": {dead}"),
    );
    fs::write(dir.join("progress.json"), text).unwrap();
    let r = status::read_run(&dir, 0);
    assert_eq!(r.state, RunState::Running);
    assert!(r.detail.unwrap().contains(&format!("no process {dead}")));
}

#[test]
fn no_spec_no_runs_and_a_bad_spec_are_handled() {
    let tmp = tempfile::tempdir().unwrap();
    let t = status::scan(tmp.path()).unwrap();
    assert_eq!(t.total(), 0);
    assert!(status::render_table(&t, false).contains("no run folders"));

    fs::write(tmp.path().join("compare.toml"), "runs = [").unwrap();
    progress(&tmp.path().join("raw").join("run-1"), "running", 1, 2, None);
    let t = status::scan(tmp.path()).unwrap();
    assert!(t.spec_problem.as_deref().unwrap().contains("compare.toml"));
    assert_eq!(t.expected_runs, None);
    assert_eq!(t.total(), 1);
    assert!(status::scan(&tmp.path().join("missing")).is_err());
}

#[test]
fn empty_and_non_object_progress_files_are_unreadable() {
    let tmp = tempfile::tempdir().unwrap();
    for (i, text) in ["", "[]", "{\"state\": 3}", "\u{0}\u{1}garbage"]
        .iter()
        .enumerate()
    {
        let dir = tmp.path().join(format!("run-{i}"));
        fs::create_dir_all(&dir).unwrap();
        fs::write(dir.join("progress.json"), text).unwrap();
        let r = status::read_run(&dir, i);
        assert_eq!(r.state, RunState::Unreadable, "{text:?}");
        assert!(r.detail.unwrap().starts_with("progress.json"), "{text:?}");
    }
}

#[test]
fn a_real_evolve_run_reads_as_finished() {
    let tmp = tempfile::tempdir().unwrap();
    let mut cfg = scope::config::Config::preset("quick").unwrap();
    cfg.run.generations = 2;
    cfg.ga.population = 6;
    cfg.sim.trial_steps = cfg.sim.track_steps + 3;
    let dir = tmp.path().join("raw").join("run-0");
    cfg.run.method = scope::config::Method::Raw;
    let opts = scope::evolve::RunOptions {
        resume: false,
        force: false,
        stop: Default::default(),
        observer: None,
        jobs: 1,
    };
    scope::evolve::run(&cfg, &dir, opts).unwrap();
    let t = status::scan(tmp.path()).unwrap();
    let r = &t.methods[0].runs[0];
    assert_eq!(
        (r.state, r.generation, r.generations),
        (RunState::Finished, Some(2), Some(2))
    );
    assert_eq!(r.evaluations, Some(6 + 2 * 2));
    assert_eq!(r.host.as_deref(), Some(this_host().as_str()));
}

#[test]
fn cli_prints_the_table_or_json_and_fails_in_one_line_on_a_missing_folder() {
    let tmp = tempfile::tempdir().unwrap();
    tree(tmp.path());
    let bin = env!("CARGO_BIN_EXE_scope");
    let o = Command::new(bin)
        .arg("status")
        .arg(tmp.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("generation min/median/max"), "{table}");
    let o = Command::new(bin)
        .args(["status", "--json"])
        .arg(tmp.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["methods"][0]["counts"]["finished"], 1);
    let o = Command::new(bin)
        .arg("status")
        .arg(tmp.path().join("nope"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("nope"), "{err}");
}
