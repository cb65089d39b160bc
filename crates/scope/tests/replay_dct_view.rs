//! `scope dct-view`: the three pictures from a real trace, and one-line errors for bad input.

use std::process::Command;

use scope::dct_view::{self, DctView, PNG_NAMES};
use scope_sim::{SimConfig, tripod_gait};

/// Runs `scope` and returns (success, stdout, stderr).
fn run(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_scope"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

#[test]
fn writes_three_pngs_from_a_trace_and_matches_the_simulators_history() {
    let cfg = SimConfig::default();
    let rec = scope::replay::record(&cfg, &mut tripod_gait(), 2).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let mut buf = Vec::new();
    scope_sim::write_trace_csv(&mut buf, &rec.robot, &rec.trace).unwrap();
    std::fs::write(&csv, &buf).unwrap();
    let trace = scope_sim::read_trace_csv(buf.as_slice()).unwrap();

    // The rebuilt history is the simulator's own (same sensor, same schedule, same clock).
    let mut sim = scope_sim::Simulator::new(&cfg).unwrap();
    sim.run_trial(&mut tripod_gait());
    sim.run_trial(&mut tripod_gait());
    let traced = dct_view::pose_history_from_trace(&trace, &cfg).unwrap();
    assert_eq!(traced.frames_taken, 10, "five cycles per 470-step trial");
    assert_eq!(traced.history.as_slice(), sim.history().as_slice());

    let out = dir.path().join("pictures");
    let (ok, stdout, err) = run(&[
        "dct-view",
        "--trace",
        &csv.to_string_lossy(),
        "--keep",
        "6x9",
        "--out",
        &out.to_string_lossy(),
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("kept 6x9: rho = "), "{err}");
    for name in PNG_NAMES {
        let path = out.join(name);
        assert!(stdout.contains(&*path.to_string_lossy()), "{stdout}");
        let bytes = std::fs::read(&path).unwrap();
        let (w, h) = png_size(&bytes);
        assert!(w >= 800 && h >= 400, "{name}: {w}x{h}");
        assert!(
            bytes.len() > 10_000,
            "{name} is nearly empty ({} bytes)",
            bytes.len()
        );
    }
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 3, "no temporary files left: {names:?}");

    // The printed ratio is the kept block's energy share, computed here from scratch.
    let v = DctView::new(&traced.history, (6, 9)).unwrap();
    let total: f64 = v.coeffs.iter().map(|c| c * c).sum();
    let kept: f64 = (0..6)
        .flat_map(|u| (0..9).map(move |w| u * 450 + w))
        .map(|i| v.coeffs[i].powi(2))
        .sum();
    assert!(err.contains(&format!("rho = {:.4}", kept / total)), "{err}");
}

#[test]
fn reset_mode_history_matches_the_simulator_too() {
    // A reset trial starts over (history, sensor, clock): the rebuild of trial 2 must too.
    let cfg = SimConfig {
        mode: scope_sim::TrialMode::Reset,
        ..SimConfig::default()
    };
    let rec = scope::replay::record(&cfg, &mut tripod_gait(), 2).unwrap();
    let mut sim = scope_sim::Simulator::new(&cfg).unwrap();
    sim.run_trial(&mut tripod_gait());
    sim.run_trial(&mut tripod_gait());
    let mut buf = Vec::new();
    scope_sim::write_trace_csv(&mut buf, &rec.robot, &rec.trace).unwrap();
    let trace = scope_sim::read_trace_csv(buf.as_slice()).unwrap();
    let traced = dct_view::pose_history_from_trace(&trace, &cfg).unwrap();
    assert_eq!(traced.history.as_slice(), sim.history().as_slice());
}

#[test]
fn bad_input_gives_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let out = out.to_string_lossy();
    let garbage = dir.path().join("garbage.csv");
    std::fs::write(&garbage, "not,a,trace\n1,2,3\n").unwrap();
    let garbage = garbage.to_string_lossy();
    let header_only = dir.path().join("empty.csv");
    let rec = scope::replay::record(&SimConfig::default(), &mut tripod_gait(), 1).unwrap();
    std::fs::write(
        &header_only,
        scope_sim::trace_header(&rec.robot).join(",") + "\n",
    )
    .unwrap();
    let header_only = header_only.to_string_lossy();
    let mut buf = Vec::new();
    scope_sim::write_trace_csv(&mut buf, &rec.robot, &rec.trace[..5]).unwrap();
    let good = dir.path().join("good.csv");
    std::fs::write(&good, &buf).unwrap();
    let good = good.to_string_lossy();
    for (args, needle) in [
        (
            vec!["dct-view", "--trace", "/nonexistent.csv", "--out", &*out],
            "--trace /nonexistent.csv",
        ),
        (
            vec!["dct-view", "--trace", &*garbage, "--out", &*out],
            "unexpected header",
        ),
        (
            vec!["dct-view", "--trace", &*header_only, "--out", &*out],
            "no pose-sensor step",
        ),
        (
            vec![
                "dct-view", "--trace", &*good, "--keep", "7x9", "--out", &*out,
            ],
            "--keep 7x9",
        ),
        (
            vec![
                "dct-view", "--trace", &*good, "--keep", "6by9", "--out", &*out,
            ],
            "expected K1xK2",
        ),
    ] {
        let (ok, _, err) = run(&args);
        assert!(!ok, "{args:?} should fail");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
