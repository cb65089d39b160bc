//! The CLI's config handling: presets, overrides, and one-line errors for bad configs.

use std::process::Command;

fn scope(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_scope"))
        .args(args)
        .output()
        .expect("run scope");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `scope evolve` on a config text and returns (exit code, stderr).
fn evolve_with(config: &str) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, config).unwrap();
    let out = dir.path().join("run");
    let (code, _, err) = scope(&[
        "evolve",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    // Nothing is written for a config that is rejected.
    assert!(!out.join("evaluations.csv").exists());
    (code, err)
}

fn assert_one_line_error(code: i32, err: &str, needles: &[&str]) {
    assert_ne!(code, 0, "expected failure, stderr: {err}");
    assert_ne!(code, 101, "panicked: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` missing from: {err}");
    }
}

#[test]
fn config_show_prints_the_resolved_preset_with_overrides() {
    let (code, out, err) = scope(&["config", "show", "--preset", "paper"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("generations = 5000"), "{out}");
    assert!(out.contains("population = 100"), "{out}");
    let (code, out, _) = scope(&[
        "config",
        "show",
        "--preset",
        "quick",
        "--generations",
        "7",
        "--mode",
        "reset",
    ]);
    assert_eq!(code, 0);
    assert!(out.contains("generations = 7"), "{out}");
    assert!(out.contains("mode = \"reset\""), "{out}");
}

#[test]
fn config_show_names_the_release_conventions_whether_written_or_not() {
    // Under paper the three switches hold their defaults: not in the TOML (the hash of every
    // existing config is unchanged) but listed in the closing comment.
    let (code, out, err) = scope(&["config", "show", "--preset", "paper"]);
    assert_eq!(code, 0, "{err}");
    let (toml_part, comment) = out
        .split_once("\n# [sim] defaults not written")
        .expect(&out);
    for f in ["coxa_sign", "history_layout", "window ="] {
        assert!(!toml_part.contains(f), "{f} written under paper: {out}");
        assert!(comment.contains(f), "{f} not listed: {out}");
    }
    // Under release they are written, and the comment is gone.
    let (code, out, err) = scope(&["config", "show", "--preset", "release"]);
    assert_eq!(code, 0, "{err}");
    for line in [
        "coxa_sign = \"release\"",
        "history_layout = \"release\"",
        "window = \"handover\"",
    ] {
        assert!(out.contains(line), "{line} missing: {out}");
    }
    assert!(!out.contains("defaults not written"), "{out}");
    // And the printout reads back as the same config.
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("r.toml");
    std::fs::write(&cfg, &out).unwrap();
    let (code, again, err) = scope(&["config", "show", "--config", cfg.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(again, out);
}

#[test]
fn unknown_field_is_a_one_line_error() {
    let (code, err) = evolve_with("[ga]\npopulaton = 10\n");
    assert_one_line_error(code, &err, &["populaton", "line 2"]);
}

#[test]
fn negative_population_is_a_one_line_error() {
    let (code, err) = evolve_with("[ga]\npopulation = -5\n");
    assert_one_line_error(code, &err, &["-5"]);
}

#[test]
fn tournament_larger_than_population_is_a_one_line_error() {
    let (code, err) = evolve_with("[ga]\npopulation = 10\ntournament = 20\n");
    assert_one_line_error(code, &err, &["tournament", "20"]);
}

#[test]
fn block_larger_than_the_input_is_a_one_line_error() {
    let (code, err) = evolve_with("[compression]\nk1 = 6\nk2 = 451\n");
    assert_one_line_error(code, &err, &["compression.k2", "451", "450"]);
}

#[test]
fn mutation_rate_outside_unit_interval_is_a_one_line_error() {
    let (code, err) = evolve_with("[ga]\nmutation_rate = 1.5\n");
    assert_one_line_error(code, &err, &["mutation_rate", "1.5"]);
}

#[test]
fn unknown_preset_and_method_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let (code, _, err) = scope(&["evolve", "--preset", "nope", "--out", out.to_str().unwrap()]);
    assert_one_line_error(code, &err, &["nope", "paper", "quick"]);
    let (code, _, err) = scope(&[
        "evolve",
        "--preset",
        "quick",
        "--method",
        "dct",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(code, &err, &["dct", "scope, raw"]);
}

#[test]
fn missing_config_file_is_a_one_line_error() {
    let (code, _, err) = scope(&[
        "evolve",
        "--config",
        "/nonexistent/c.toml",
        "--out",
        "/tmp/never",
    ]);
    assert_one_line_error(code, &err, &["/nonexistent/c.toml"]);
}

#[test]
fn an_evolved_genome_replays_with_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(
        &cfg,
        "[run]\ngenerations = 2\n[ga]\npopulation = 4\ntournament = 4\n[sim]\ntrial_steps = 98\n",
    )
    .unwrap();
    let out = dir.path().join("run");
    let (code, _, err) = scope(&[
        "evolve",
        "--config",
        cfg.to_str().unwrap(),
        "--method",
        "raw",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let best = out.join("best.json");
    let (code, json, err) = scope(&["simulate", "--genome", best.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["source"].as_str().unwrap().contains("raw"), "{json}");
    // The run's own [sim] table is used: its 98-step trials, not the default 470.
    assert!(
        (v["trial_s"].as_f64().unwrap() - 98.0 * 0.032).abs() < 1e-9,
        "{json}"
    );
    // A file that is not a genome is a one-line error.
    let (code, _, err) = scope(&["simulate", "--genome", cfg.to_str().unwrap()]);
    assert_one_line_error(code, &err, &["not a best.json genome file"]);
}

/// `scope experiment show` on an arm with a bad config: one line, the cause said once.
#[test]
fn a_bad_arm_config_is_said_once() {
    let dir = tempfile::tempdir().unwrap();
    for (arm, needle) in [
        ("run = { methd = \"raw\" }", "unknown field `methd`"),
        ("ga = { population = 1 }", "ga.population"),
        (
            "sim = { model = \"no-such-model.xml\" }",
            "no-such-model.xml",
        ),
    ] {
        let file = dir.path().join("e.toml");
        std::fs::write(
            &file,
            format!(
                "[experiment]\npreset = \"quick\"\nruns = 1\n\n[[arm]]\nname = \"a\"\nconfig = {{ {arm} }}\n"
            ),
        )
        .unwrap();
        let (code, _, err) = scope(&["experiment", "show", file.to_str().unwrap()]);
        assert_one_line_error(code, &err, &["arm `a`", needle]);
        assert_eq!(err.matches(needle).count(), 1, "said twice: {err}");
    }
}

/// `scope experiment run --arms`: a stage of an experiment runs only the named arms, into the
/// folders and with the seeds the whole experiment gives them; an unknown arm writes nothing.
#[test]
fn experiment_run_with_arms_runs_a_stage_of_the_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("e.toml");
    std::fs::write(
        &file,
        "[experiment]\npreset = \"quick\"\nruns = 2\nseed_base = 40\ngenerations = 1\n\n\
         [[arm]]\nname = \"a\"\nconfig = { ga = { population = 10, tournament = 4 }, \
         sim = { trial_steps = 40 } }\n\n\
         [[arm]]\nname = \"b\"\nconfig = { run = { method = \"open-loop\" }, \
         ga = { population = 10, tournament = 4 }, sim = { trial_steps = 40 } }\n",
    )
    .unwrap();
    let out = dir.path().join("tree");
    let (o, f) = (out.to_str().unwrap(), file.to_str().unwrap());
    let (code, _, err) = scope(&[
        "experiment",
        "run",
        f,
        "--out",
        o,
        "--arms",
        "nope",
        "--no-report",
    ]);
    assert_one_line_error(code, &err, &["--arms", "nope", "a, b"]);
    assert!(!out.exists(), "an unknown arm wrote {}", out.display());
    let (code, _, err) = scope(&[
        "experiment",
        "run",
        f,
        "--out",
        o,
        "--arms",
        "b",
        "--no-report",
    ]);
    assert_eq!(code, 0, "{err}");
    let seed = |arm: &str, i: usize| -> Option<u64> {
        let text =
            std::fs::read_to_string(out.join(arm).join(format!("run-{i}/summary.json"))).ok()?;
        serde_json::from_str::<serde_json::Value>(&text).ok()?["seed"].as_u64()
    };
    assert_eq!((seed("b", 0), seed("b", 1)), (Some(40), Some(41)));
    assert_eq!(seed("a", 0), None, "arm a was not asked for");
    // The next stage fills in the rest of the same tree.
    let (code, _, err) = scope(&["experiment", "run", f, "--out", o, "--no-report"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!((seed("a", 0), seed("a", 1)), (Some(40), Some(41)));
}
