//! `scope simulate` as a user runs it.

use std::process::Command;

use serde_json::Value;

fn scope_in(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_scope"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn ok_json(out: &std::process::Output) -> Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn tripod_walks_from_any_directory_and_params_reproduce_it() {
    // Another directory: the binary must find libmujoco (rpath) and its built-in model.
    let dir = tempfile::tempdir().unwrap();
    let v = ok_json(&scope_in(
        dir.path(),
        &["simulate", "--gait", "tripod", "--mode", "reset"],
    ));
    assert_eq!(v["mode"], "reset");
    assert_eq!(v["substeps"], 2);
    let d = v["trials"][0]["distance_m"].as_f64().unwrap();
    assert!(d > 3.0, "{v}");
    assert_eq!(v["total"]["faults"], 0);

    // The same 54 numbers from a file (object form) give the same trial, bit for bit.
    let p = dir.path().join("p.json");
    let params = scope_sim::tripod_gait().0.to_vec();
    std::fs::write(&p, serde_json::json!({ "params": params }).to_string()).unwrap();
    let w = ok_json(&scope_in(
        dir.path(),
        &["simulate", "--params", "p.json", "--mode", "reset"],
    ));
    assert_eq!(w["trials"][0], v["trials"][0]);
    assert_eq!(w["source"], "params p.json");
}

#[test]
fn trace_has_one_row_per_control_step_and_matches_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = scope_in(
        dir.path(),
        &[
            "simulate", "--gait", "stand", "--trials", "2", "--trace", "t.csv",
        ],
    );
    let v = ok_json(&out);
    let trace =
        scope_sim::read_trace_csv(std::fs::File::open(dir.path().join("t.csv")).unwrap()).unwrap();
    let rows = &trace.rows;
    assert_eq!(rows.len(), 2 * 470);
    assert_eq!(rows[470].trial, 1);
    assert_eq!(rows[470].step, 0);
    assert_eq!(
        rows[939].distance_m,
        v["trials"][1]["distance_m"].as_f64().unwrap()
    );
    // Standing still: all feet down at the end, body up.
    assert!(rows[939].contact.iter().all(|&c| c));
    assert!(rows[939].body_pos[2] > 0.25);
    let text = std::fs::read_to_string(dir.path().join("t.csv")).unwrap();
    let header = text.lines().next().unwrap();
    let robot = scope_sim::RobotLayout::load(&scope_sim::SimConfig::default()).unwrap();
    assert_eq!(header, scope_sim::trace_header(&robot).join(","));
}

#[test]
fn bad_inputs_give_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("short.json"), "[1, 2, 3]").unwrap();
    std::fs::write(dir.path().join("bad.json"), "{\"params\": 5}").unwrap();
    for (args, want) in [
        (
            vec!["simulate", "--params", "short.json"],
            "short.json: params has 3 values, expected 54",
        ),
        (
            vec!["simulate", "--params", "bad.json"],
            "no \"params\" array",
        ),
        (
            vec!["simulate", "--params", "missing.json"],
            "cannot read missing.json",
        ),
        (
            vec!["simulate", "--gait", "tripod", "--physics-dt", "-1"],
            "sim.physics_dt_s = -1: must be > 0",
        ),
        (
            vec!["simulate", "--gait", "tripod", "--model", "robot.xml"],
            "cannot load the robot model robot.xml: no such file",
        ),
        (
            vec!["simulate", "--gait", "tripod", "--trials", "0"],
            "--trials = 0",
        ),
    ] {
        let out = scope_in(dir.path(), &args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

/// `scope physics-check` on a tiny suite: a table, a JSON report, a verdict; bad input is one line.
#[test]
fn physics_check_reports_every_metric_and_rejects_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    // 8 ms against a 4 ms reference on 6 random genomes: quick, and close enough to pass or
    // not; the test checks the report, not the verdict.
    let out = scope_in(
        dir.path(),
        &[
            "physics-check",
            "--physics-dt",
            "0.008",
            "--reference-dt",
            "0.004",
            "--genomes",
            "3",
            "--no-genomes",
            "--json",
        ],
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: Vec<&str> = v["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "tripod distance (m)",
            "standing height (m)",
            "stand gait height at 15 s (m)",
            "random genomes q25 (m)",
            "random genomes median (m)",
            "random genomes q75 (m)"
        ]
    );
    assert_eq!(v["setting"]["random"]["n"], 6);
    assert_eq!(v["setting"]["substeps"], 4);
    assert_eq!(v["reference"]["substeps"], 8);
    for m in v["metrics"].as_array().unwrap() {
        let (a, b) = (
            m["value"].as_f64().unwrap(),
            m["reference"].as_f64().unwrap(),
        );
        assert!((m["rel_diff"].as_f64().unwrap() - (a - b) / b).abs() < 1e-12);
    }
    // The exit code follows the verdict.
    assert_eq!(out.status.success(), v["pass"].as_bool().unwrap());

    // A model that breaks the naming convention: a joint renamed.
    let xml = scope_sim::BUILTIN_MODEL_XML
        .replace("<joint name=\"LM_femur\"", "<joint name=\"LM_thigh\"")
        .replace("joint=\"LM_femur\"", "joint=\"LM_thigh\"");
    std::fs::write(dir.path().join("broken.xml"), xml).unwrap();
    for (args, want) in [
        (
            vec!["physics-check", "--model", "nope.xml"],
            "cannot load the robot model nope.xml: no such file",
        ),
        (
            vec!["physics-check", "--model", "broken.xml"],
            "legs must have the same joints: RP has 3 (coxa, femur, tibia), LM has 3 (coxa, thigh, tibia)",
        ),
        (
            vec!["physics-check", "--physics-dt", "0"],
            "sim.physics_dt_s = 0: must be > 0",
        ),
        (
            vec!["physics-check", "--physics-dt", "0.01"],
            "sim.physics_dt_s = 0.01: must divide",
        ),
        (
            vec!["physics-check", "--reference-dt", "-1"],
            "--reference-dt -1",
        ),
        (vec!["physics-check", "--genomes", "0"], "--genomes = 0"),
    ] {
        let out = scope_in(dir.path(), &args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(want),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn under_the_release_preset_the_summary_counts_the_hand_over_windows() {
    // Continuous mode: the first evaluation spans its 470 steps, each later one the 490 steps
    // of whole cycles; the tripod under the release sign walks as under the mirrored one.
    let dir = tempfile::tempdir().unwrap();
    let run = |preset: &str| {
        ok_json(&scope_in(
            dir.path(),
            &[
                "simulate", "--preset", preset, "--gait", "tripod", "--trials", "3",
            ],
        ))
    };
    let rel = run("release");
    assert!(
        (rel["trial_s"].as_f64().unwrap() - 470.0 * 0.032).abs() < 1e-9,
        "{rel}"
    );
    assert!(
        (rel["window_s"].as_f64().unwrap() - 490.0 * 0.032).abs() < 1e-9,
        "{rel}"
    );
    let sim_s = rel["total"]["simulated_s"].as_f64().unwrap();
    assert!(
        (sim_s - (470.0 + 2.0 * 490.0) * 0.032).abs() < 1e-9,
        "{rel}"
    );
    let paper = run("paper");
    assert_eq!(paper["window_s"], paper["trial_s"]);
    // The first trial has no predecessor: the same steps under both, and the tripod's
    // reference angles are converted with the sign, so the same distance to the bit; the
    // later windows are longer, so they walk further.
    let d = |v: &Value, i: usize| v["trials"][i]["distance_m"].as_f64().unwrap();
    assert_eq!(d(&rel, 0), d(&paper, 0));
    assert!(d(&rel, 1) > d(&paper, 1), "{rel} {paper}");
}
