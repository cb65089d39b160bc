//! The replay page: self-contained, small, and carrying the trace's values (end to end through
//! the simulator and the `scope replay` command).

use std::path::Path;
use std::process::Command;

use scope::config::Config;
use scope::evolve::BestGenome;
use scope::replay::{self, ReplayError, ReplayMeta};
use scope_sim::{SimConfig, TraceRow, tripod_gait};

fn tripod(trials: usize) -> replay::Recording {
    replay::record(&SimConfig::default(), &mut tripod_gait(), trials).unwrap()
}

fn meta(rec: &replay::Recording) -> ReplayMeta {
    ReplayMeta {
        title: "t".into(),
        source: "s".into(),
        results: rec.results.clone(),
        ..ReplayMeta::default()
    }
}

fn scope() -> Command {
    Command::new(env!("CARGO_BIN_EXE_scope"))
}

/// Runs `scope` and returns (success, stdout, stderr).
fn run(args: &[&str]) -> (bool, String, String) {
    let out = scope().args(args).output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn page_is_self_contained_small_and_round_trips_the_trace() {
    let rec = tripod(1);
    assert_eq!(rec.trace.len(), 470, "a 15 s trial is 470 control steps");
    let html = replay::render_html(&rec.trace, &rec.robot, &meta(&rec)).unwrap();

    // Self-contained: nothing to fetch, no external script, style, font or image.
    let lower = html.to_ascii_lowercase();
    for banned in [
        "http://",
        "https://",
        "src=",
        "href=",
        "<link",
        "@import",
        "url(",
        "fetch(",
        "xmlhttprequest",
    ] {
        assert!(!lower.contains(banned), "page contains {banned:?}");
    }
    assert_eq!(
        lower.matches("<script").count(),
        2,
        "one data block, one inline script"
    );

    // Light: a 15 s trial well under 2 MB (it is about 0.27 MB).
    assert!(html.len() < 600_000, "page is {} bytes", html.len());

    // The embedded data round-trips the trace: every value within its documented rounding.
    let d = replay::extract_data(&html).expect("data block parses");
    assert_eq!(
        d,
        replay::replay_data(&rec.trace, &rec.robot, &meta(&rec)).unwrap()
    );
    assert_eq!(d.format, replay::FORMAT);
    let close =
        |a: f64, b: f64, decimals: i32| (a - b).abs() <= 0.5 * 10f64.powi(-decimals) * (1.0 + 1e-9);
    let mut param_set = 0;
    for (i, row) in rec.trace.iter().enumerate() {
        assert_eq!(d.step[i], row.step);
        assert!(close(d.t_s[i], row.t_s, replay::TIME_DECIMALS));
        for a in 0..3 {
            assert!(close(
                d.body[3 * i + a],
                row.body_pos[a],
                replay::POSITION_DECIMALS
            ));
        }
        for a in 0..4 {
            assert!(close(
                d.quat[4 * i + a],
                row.body_quat[a],
                replay::QUAT_DECIMALS
            ));
        }
        for (k, p) in row.points.iter().enumerate() {
            for (a, &x) in p.iter().enumerate() {
                let embedded = d.points[72 * i + 3 * k + a];
                assert!(close(embedded, x, replay::POSITION_DECIMALS));
            }
        }
        for (l, &c) in row.contact.iter().enumerate() {
            assert_eq!((d.contact[i] >> l) & 1 == 1, c, "row {i} leg {l}");
        }
        assert_eq!(
            d.distance_m[i], row.distance_m,
            "distances are kept exactly"
        );
        while param_set + 1 < d.params.len() && d.params[param_set + 1].frame <= i {
            param_set += 1;
        }
        let p = &d.params[param_set];
        assert!(p.frame <= i);
        for k in 0..54 {
            assert!(close(p.p[k], row.params[k], replay::PARAM_DECIMALS));
        }
    }
    // The distance at the end of the trial is the simulator's fitness, exactly.
    assert_eq!(d.trials.len(), 1);
    assert_eq!((d.trials[0].start, d.trials[0].end), (0, 470));
    assert_eq!(d.trials[0].distance_m, rec.results[0].distance_m);
    assert_eq!(d.distance_m[469], rec.results[0].distance_m);
    assert!(rec.results[0].distance_m > 1.0, "the tripod gait walks");
    // Contacts happen and change (the feet are really stepping).
    assert!(d.contact.iter().any(|&c| c != 0) && d.contact.windows(2).any(|w| w[0] != w[1]));
}

#[test]
fn title_cannot_break_out_of_the_page() {
    let rec = tripod(1);
    let evil = "</script><script>alert(1)</script> & \u{2028}";
    let m = ReplayMeta {
        title: evil.into(),
        source: evil.into(),
        results: vec![],
        ..ReplayMeta::default()
    };
    let html = replay::render_html(&rec.trace[..10], &rec.robot, &m).unwrap();
    assert_eq!(html.to_ascii_lowercase().matches("<script").count(), 2);
    let d = replay::extract_data(&html).unwrap();
    assert_eq!(d.title, evil);
    assert_eq!(
        d.trials[0].distance_m, rec.trace[9].distance_m,
        "no results: last row's distance"
    );
}

#[test]
fn bad_traces_give_typed_errors() {
    let m = ReplayMeta::default();
    let rec = tripod(1);
    assert!(matches!(
        replay::render_html(&[], &rec.robot, &m),
        Err(ReplayError::Empty)
    ));
    let mut rows: Vec<TraceRow> = rec.trace[..3].to_vec();
    rows[2].points[4 * 3 + 2][1] = f64::NAN; // LP's tibia joint (its third point), y
    let err = replay::render_html(&rows, &rec.robot, &m)
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        "trace row 2 (trial 0, step 2): LP_tibia_y is not finite"
    );
    assert!(matches!(
        replay::record(&SimConfig::default(), &mut tripod_gait(), 0),
        Err(ReplayError::Trials(0))
    ));
}

#[test]
fn trials_are_split_and_continuous_distances_restart() {
    let rec = tripod(2);
    let d = replay::replay_data(&rec.trace, &rec.robot, &meta(&rec)).unwrap();
    assert_eq!(d.trials.len(), 2);
    assert_eq!((d.trials[1].start, d.trials[1].end), (470, 940));
    for (k, t) in d.trials.iter().enumerate() {
        assert_eq!(t.distance_m, rec.results[k].distance_m);
        assert_eq!(d.distance_m[t.end - 1], rec.results[k].distance_m);
    }
    // Each trial measures from its own start: small at its first step.
    assert!(d.distance_m[470] < 0.1);
}

#[test]
fn cli_writes_pages_from_a_gait_a_trace_and_a_genome() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().into_owned();

    // --gait, saving the trace.
    let (ok, _, err) = run(&[
        "replay",
        "--gait",
        "tripod",
        "--trials",
        "2",
        "--save-trace",
        &p("t.csv"),
        "--out",
        &p("a.html"),
    ]);
    assert!(ok, "{err}");
    let a = replay::extract_data(&std::fs::read_to_string(p("a.html")).unwrap()).unwrap();
    assert_eq!(a.trials.len(), 2);
    let two = tripod(2);
    assert_eq!(
        a.trials[1].distance_m, two.results[1].distance_m,
        "CLI = library = simulator"
    );

    // --trace of that file, keeping the first trial: the same frames.
    let (ok, _, err) = run(&[
        "replay",
        "--trace",
        &p("t.csv"),
        "--trials",
        "1",
        "--out",
        &p("b.html"),
    ]);
    assert!(ok, "{err}");
    let b = replay::extract_data(&std::fs::read_to_string(p("b.html")).unwrap()).unwrap();
    assert_eq!(b.trials.len(), 1);
    assert_eq!(b.points, a.points[..72 * 470].to_vec());
    assert_eq!(b.trials[0].distance_m, two.results[0].distance_m);

    // --params with the tripod's own parameters: the same replay as --gait tripod.
    let params = serde_json::to_string(&tripod_gait().0.to_vec()).unwrap();
    std::fs::write(p("p.json"), params).unwrap();
    let (ok, _, err) = run(&[
        "replay",
        "--params",
        &p("p.json"),
        "--trials",
        "2",
        "--out",
        &p("d.html"),
    ]);
    assert!(ok, "{err}");
    let d = replay::extract_data(&std::fs::read_to_string(p("d.html")).unwrap()).unwrap();
    assert_eq!((&d.points, &d.trials), (&a.points, &a.trials));

    // --genome: a best.json whose zero genome holds every joint at 0 rad (offsets 0).
    let cfg = Config::default();
    let best = BestGenome {
        method: cfg.run.method,
        fitness: 1.5,
        generation: 7,
        genome: vec![0.0; scope::RunSetup::resolve(&cfg).unwrap().size.genes],
        config: cfg,
        mask: None,
        inputs: None,
    };
    std::fs::write(p("best.json"), serde_json::to_string(&best).unwrap()).unwrap();
    let (ok, _, err) = run(&["replay", "--genome", &p("best.json"), "--out", &p("c.html")]);
    assert!(ok, "{err}");
    let html = std::fs::read_to_string(p("c.html")).unwrap();
    let c = replay::extract_data(&html).unwrap();
    assert!(c.source.contains("generation 7"), "{}", c.source);
    assert!(
        c.params
            .iter()
            .skip(1)
            .all(|s| s.p.iter().all(|&v| v == 0.0))
    );
    // The library's page for report: the same replay.
    let lib = replay::extract_data(&replay::render_best(&best, 1).unwrap()).unwrap();
    assert_eq!(
        (lib.points, lib.distance_m, lib.trials),
        (c.points, c.distance_m, c.trials)
    );
}

#[test]
fn cli_errors_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.html");
    let out = out.to_string_lossy();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "trial,step\n0,0\n").unwrap();
    let bad = bad.to_string_lossy();
    // A gait the robot does not have: one line that lists the ones it has.
    let (ok, _, err) = run(&["replay", "--gait", "wave", "--out", &out]);
    assert!(!ok);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("--gait wave: the robot mantis has the gaits stand, tripod"),
        "{err}"
    );
    for (args, needle) in [
        (
            vec![
                "replay", "--gait", "tripod", "--trials", "0", "--out", &*out,
            ],
            "--trials = 0: allowed 1..=200",
        ),
        (
            vec!["replay", "--trace", "/nonexistent/t.csv", "--out", &*out],
            "--trace /nonexistent/t.csv",
        ),
        (
            vec!["replay", "--trace", &*bad, "--out", &*out],
            "unexpected header",
        ),
        (
            vec![
                "replay",
                "--genome",
                "/nonexistent/best.json",
                "--out",
                &*out,
            ],
            "--genome /nonexistent/best.json",
        ),
    ] {
        let (ok, _, err) = run(&args);
        assert!(!ok, "{args:?} should fail");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!Path::new(&*out).exists(), "no page on error");
    }
}

#[test]
fn missing_legs_are_listed_for_the_page_to_leave_out() {
    let rec = tripod(1);
    let m = ReplayMeta {
        damage: vec![
            scope_sim::Damage {
                leg: "RM".into(),
                kind: scope_sim::DamageKind::Missing,
                fraction: None,
            },
            scope_sim::Damage {
                leg: "LA".into(),
                kind: scope_sim::DamageKind::Unpowered,
                fraction: None,
            },
        ],
        ..meta(&rec)
    };
    let html = replay::render_html(&rec.trace[..10], &rec.robot, &m).unwrap();
    let d = replay::extract_data(&html).unwrap();
    // RM is leg 1; an unpowered leg is still there.
    assert_eq!(d.missing_legs, vec![1]);
    let plain = replay::extract_data(
        &replay::render_html(&rec.trace[..10], &rec.robot, &meta(&rec)).unwrap(),
    )
    .unwrap();
    assert!(plain.missing_legs.is_empty());
    assert!(html.contains("MISSING.has(leg)"));
}

#[test]
fn pushes_are_marked_in_the_frames_they_act_in() {
    use scope_sim::{Push, PushDirection};
    let pushed = |force_n, velocity_m_s| {
        let sim = SimConfig {
            push: Some(Push {
                force_n,
                velocity_m_s,
                duration_s: 0.2,
                first_s: 5.0,
                every_s: Some(5.0),
                direction: PushDirection::Degrees(90.0),
            }),
            ..SimConfig::default()
        };
        let rec = replay::record(&sim, &mut tripod_gait(), 1).unwrap();
        let html = replay::render_html(&rec.trace, &rec.robot, &meta(&rec)).unwrap();
        (rec, replay::extract_data(&html).unwrap())
    };
    let dt = SimConfig::default().control_dt_s;
    // A 100 N push along +y for 0.2 s every 5 s: ⌈0.2 / dt⌉ = 7 frames from the first control
    // step at or after 5 s and 10 s, and the one step that starts at 15 s.
    let (rec, d) = pushed(Some(100.0), None);
    let frames: Vec<usize> = d.pushes.iter().map(|m| m.frame).collect();
    let first = (5.0 / dt).ceil() as usize;
    let second = (10.0 / dt).ceil() as usize;
    let mut want: Vec<usize> = (first..first + 7).chain(second..second + 7).collect();
    want.extend(((15.0 / dt).ceil() as usize..rec.trace.len()).take(7));
    assert_eq!(frames, want);
    for m in &d.pushes {
        assert_eq!((m.force_n, m.kick_m_s), ([0.0, 100.0], [0.0, 0.0]), "{m:?}");
        assert_eq!(rec.trace[m.frame].push_n[1], 100.0);
    }
    // The trace rows between pushes carry no force.
    assert!(
        rec.trace[first + 7..second]
            .iter()
            .all(|r| r.push_n == [0.0; 2])
    );
    // A 0.5 m/s kick is one frame per push, as a velocity.
    let (_, d) = pushed(None, Some(0.5));
    assert_eq!(d.pushes.len(), 3, "{:?}", d.pushes);
    assert!(
        d.pushes
            .iter()
            .all(|m| m.kick_m_s == [0.0, 0.5] && m.force_n == [0.0; 2])
    );
    // Without sim.push the page has no push data at all (pages of other runs are unchanged).
    let rec = tripod(1);
    let html = replay::render_html(&rec.trace, &rec.robot, &meta(&rec)).unwrap();
    assert!(replay::extract_data(&html).unwrap().pushes.is_empty());
    assert!(!html.contains("\"pushes\""));
    assert!(html.contains("drawPush(frame)"));
}
