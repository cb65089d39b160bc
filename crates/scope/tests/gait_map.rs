//! Gait maps: `optimizer.algorithm = "map-elites"` with a `[qd]` table through `scope evolve`'s
//! executor — the archive against the run's own evaluations, threads, resume, and bad input.

use std::fs;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use scope::config::{Config, QdConfig, TrialMode};
use scope::evolve::{self, EvolveError, Outcome, RunOptions};

/// A tiny gait map: batches of 6 (6 random genomes first), 4 batches after the first, 1-cycle
/// trials in reset mode, 2 bins per leg (2⁶ = 64 cells on the Mantis).
fn tiny_map() -> Config {
    let mut c = Config::default();
    c.run.seed = 11;
    c.run.generations = 4;
    c.run.checkpoint_every = 2;
    c.optimizer.algorithm = scope::config::Algorithm::MapElites;
    c.qd = Some(QdConfig {
        bins: 2,
        batch: 6,
        initial: 6,
        iso_sigma: 0.2,
        ..QdConfig::default()
    });
    c.sim.mode = TrialMode::Reset;
    c.sim.trial_steps = 2 * (c.sim.read_steps + c.sim.track_steps);
    c
}

fn run(cfg: &Config, dir: &Path, jobs: usize) {
    let out = evolve::run(
        cfg,
        dir,
        RunOptions {
            jobs,
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert!(matches!(out, Outcome::Finished(_)), "{out:?}");
}

#[derive(serde::Deserialize)]
struct Elite {
    cell: usize,
    fitness: f64,
    descriptor: Vec<f64>,
    genome: Vec<f64>,
}

#[derive(serde::Deserialize)]
struct Archive {
    bins: Vec<usize>,
    legs: Vec<String>,
    elites: Vec<Elite>,
}

#[test]
fn the_archive_holds_the_best_evaluation_of_each_cell_and_qd_csv_counts_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("map");
    let cfg = tiny_map();
    run(&cfg, &dir, 2);
    let a: Archive = serde_json::from_slice(&fs::read(dir.join("archive.json")).unwrap()).unwrap();
    assert_eq!(a.bins, vec![2; 6]);
    assert_eq!(a.legs.len(), 6);
    assert!(!a.elites.is_empty());
    // Each elite's descriptor is a duty factor per leg in [0, 1], and its cell is the grid's
    // row-major index of those values (2 bins: below or above 0.5).
    for e in &a.elites {
        assert_eq!(e.descriptor.len(), 6);
        assert!(e.descriptor.iter().all(|d| (0.0..=1.0).contains(d)));
        let cell = e
            .descriptor
            .iter()
            .fold(0, |acc, d| acc * 2 + usize::from(*d >= 0.5));
        assert_eq!(e.cell, cell, "{:?}", e.descriptor);
        assert!(e.genome.iter().all(|g| (-1.0..=1.0).contains(g)));
    }
    // The best elite is the run's best evaluation (an elite is only ever replaced by a better
    // one), and the number of elites never exceeds the evaluations.
    let summary: evolve::RunSummary =
        serde_json::from_slice(&fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let max = a.elites.iter().map(|e| e.fitness).fold(f64::MIN, f64::max);
    assert_eq!(max, summary.best_so_far);
    assert_eq!(summary.evaluations, 6 * 5);
    let rows = fs::read_to_string(dir.join("qd.csv")).unwrap();
    let lines: Vec<&str> = rows.lines().collect();
    assert!(lines[0].starts_with("batch,evaluations,elites,coverage,qd_score"));
    assert_eq!(lines.len(), 1 + 5);
    let last: Vec<&str> = lines[5].split(',').collect();
    assert_eq!(last[1], "30");
    assert_eq!(last[2].parse::<usize>().unwrap(), a.elites.len());
    let qd: f64 = last[4].parse().unwrap();
    let sum: f64 = a.elites.iter().map(|e| e.fitness).sum();
    assert!((qd - sum).abs() < 1e-9 * sum.max(1.0), "{qd} vs {sum}");
    // Elites per batch never decrease.
    let filled: Vec<usize> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert!(filled.windows(2).all(|w| w[0] <= w[1]), "{filled:?}");
}

#[test]
fn threads_do_not_change_the_map_and_a_resumed_map_equals_an_uninterrupted_one() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_map();
    let (one, two, resumed) = (
        tmp.path().join("one"),
        tmp.path().join("two"),
        tmp.path().join("resumed"),
    );
    run(&cfg, &one, 1);
    run(&cfg, &two, 2);
    let stop = Arc::new(AtomicUsize::new(0));
    let s2 = stop.clone();
    let mut obs = move |b: &evolve::BatchInfo| {
        if b.generation == 1 {
            s2.store(2, Ordering::SeqCst);
        }
    };
    let err = evolve::run(
        &cfg,
        &resumed,
        RunOptions {
            stop,
            observer: Some(&mut obs),
            jobs: 2,
            ..RunOptions::default()
        },
    )
    .unwrap_err();
    assert!(matches!(err, EvolveError::Interrupted(_)), "{err}");
    evolve::run(
        &cfg,
        &resumed,
        RunOptions {
            resume: true,
            ..RunOptions::default()
        },
    )
    .unwrap();
    for f in ["archive.json", "qd.csv", "evaluations.csv", "best.json"] {
        let want = fs::read(one.join(f)).unwrap();
        assert_eq!(want, fs::read(two.join(f)).unwrap(), "{f}: jobs 1 vs 2");
        assert_eq!(want, fs::read(resumed.join(f)).unwrap(), "{f}: resumed");
    }
}

/// A change to a good config.
type Edit = Box<dyn Fn(&mut Config)>;

#[test]
fn bad_map_configs_are_one_line_errors_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: Vec<(&str, Edit)> = vec![
        ("optimizer.algorithm", Box::new(|c| c.qd = None)),
        (
            "qd = a [qd] table",
            Box::new(|c| c.optimizer.algorithm = scope::config::Algorithm::Ssga),
        ),
        ("sim.mode", Box::new(|c| c.sim.mode = TrialMode::Continuous)),
        ("sim =", Box::new(|c| c.sim.sensor_noise_rad = 0.05)),
        ("qd.bins = 0", Box::new(|c| c.qd.as_mut().unwrap().bins = 0)),
        // 20⁶ = 6.4·10⁷ cells: over the 10⁷ guard.
        (
            "qd.bins = 20",
            Box::new(|c| c.qd.as_mut().unwrap().bins = 20),
        ),
        (
            "qd.bounds",
            Box::new(|c| c.qd.as_mut().unwrap().bounds = [1.0, -1.0]),
        ),
        // A CVT's options on a grid, or out of range.
        (
            "qd.cells",
            Box::new(|c| c.qd.as_mut().unwrap().cells = Some(10)),
        ),
        (
            "qd.samples",
            Box::new(|c| {
                let q = c.qd.as_mut().unwrap();
                q.archive = scope::config::QdArchive::Cvt;
                q.cells = Some(100);
                q.samples = Some(50);
            }),
        ),
        (
            "qd.cells",
            Box::new(|c| {
                let q = c.qd.as_mut().unwrap();
                q.archive = scope::config::QdArchive::Cvt;
                q.cells = Some(0);
            }),
        ),
    ];
    for (i, (field, edit)) in cases.iter().enumerate() {
        let mut cfg = tiny_map();
        edit(&mut cfg);
        let dir = tmp.path().join(format!("bad-{i}"));
        let err = evolve::run(&cfg, &dir, RunOptions::default())
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{field}: {err}");
        assert!(!err.contains('\n'), "{err}");
        assert!(
            !dir.join("evaluations.csv").exists(),
            "{field}: wrote a run"
        );
    }
}

#[test]
fn every_elite_replays_to_its_map_fitness_and_cells_are_named_by_index_or_bins() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("map");
    run(&tiny_map(), &dir, 2);
    let map = scope::adapt::GaitMap::read(&dir).unwrap();
    // A reset-mode trial is a function of (config, genome): the map's number is reproducible.
    let setup = scope::RunSetup::resolve(&map.best.config).unwrap();
    for e in &map.archive.elites {
        let g = map.genome_of(e);
        let mut ev = scope::Evaluator::from_parts(
            setup.simulator().unwrap(),
            g.policy_for(&setup.robot).unwrap(),
        );
        let got = ev.evaluate_batch(std::slice::from_ref(&g.genome)).unwrap()[0].fitness;
        assert_eq!(got, e.fitness, "cell {}", e.cell);
    }
    let e = &map.archive.elites[0];
    let bins: Vec<String> = scope::map_table::cell_bins(e.cell, &map.archive.bins)
        .iter()
        .map(usize::to_string)
        .collect();
    assert_eq!(map.cell_index(&bins.join(",")).unwrap(), e.cell);
    assert_eq!(map.cell_index(&e.cell.to_string()).unwrap(), e.cell);
    for bad in ["64", "0,0", "0,0,0,0,0,2", "x"] {
        let err = map.cell_index(bad).unwrap_err();
        assert!(
            err.starts_with(&format!("--cell {bad}:")) && !err.contains('\n'),
            "{err}"
        );
    }
}

fn adapt_once(map: &scope::adapt::GaitMap, out: &Path, jobs: usize) -> scope::adapt::AdaptReport {
    let opts = scope::adapt::AdaptOptions {
        damage: vec![scope::adapt::parse_damage("RM=missing").unwrap()],
        ite: scope_evo::IteConfig {
            max_trials: 5,
            ..scope_evo::IteConfig::default()
        },
        seed: 4,
        scratch_factor: 2,
        jobs,
    };
    scope::adapt::adapt(map, &opts, out, &mut |_| {}).unwrap()
}

#[test]
fn adaptation_starts_at_the_maps_best_is_deterministic_and_runs_its_baselines() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("map");
    run(&tiny_map(), &dir, 2);
    let map = scope::adapt::GaitMap::read(&dir).unwrap();
    let a = adapt_once(&map, &tmp.path().join("s1"), 1);
    // The prior is the map: the first trial is its best elite, which is baseline (a) too.
    assert_eq!(a.trials[0].cell, map.best_elite().cell);
    assert_eq!(a.trials[0].predicted, map.best_elite().fitness);
    assert_eq!(a.map_best.best_distance, a.trials[0].distance);
    assert!(a.trials.len() <= 5);
    let cells: std::collections::BTreeSet<usize> = a.trials.iter().map(|t| t.cell).collect();
    assert_eq!(cells.len(), a.trials.len(), "a cell tried twice");
    let best = a.trials.iter().map(|t| t.distance).fold(f64::MIN, f64::max);
    assert_eq!(
        (a.best_distance, a.trials[a.trials_to_best - 1].distance),
        (best, best)
    );
    if a.stop == scope_evo::IteStop::MaxTrials {
        assert_eq!(a.trials.len(), 5);
    }
    // (b): as many distinct elites as the search tried; (c): 2 × 5 evaluations.
    assert_eq!(a.random.cells.len(), a.trials.len());
    let rc: std::collections::BTreeSet<usize> = a.random.cells.iter().copied().collect();
    assert_eq!(rc.len(), a.random.cells.len());
    let c = a.scratch.as_ref().unwrap();
    assert!(c.trials >= 10, "{}", c.trials);
    // Threads do not change anything but the scratch folder's name.
    let b = adapt_once(&map, &tmp.path().join("s2"), 2);
    assert_eq!(a.trials, b.trials);
    assert_eq!(a.random, b.random);
    assert_eq!(c.best_distance, b.scratch.unwrap().best_distance);
    // A leg the robot does not have is a one-line error.
    let opts = scope::adapt::AdaptOptions {
        damage: vec![scope::adapt::parse_damage("XX=missing").unwrap()],
        ite: scope_evo::IteConfig::default(),
        seed: 0,
        scratch_factor: 0,
        jobs: 1,
    };
    let err = scope::adapt::adapt(&map, &opts, &tmp.path().join("s3"), &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("XX") && !err.contains('\n'), "{err}");
}

#[test]
fn the_report_of_a_map_tree_has_a_qd_section_from_the_runs_qd_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let tree = tmp.path().join("tree");
    let mut cfg = tiny_map();
    for (arm, method) in [("scope-map", "scope"), ("open-loop-map", "open-loop")] {
        cfg.run.method = scope::config::Method::parse(method).unwrap();
        for i in 0..2 {
            cfg.run.seed = 20 + i;
            run(&cfg, &tree.join(arm).join(format!("run-{i}")), 2);
        }
    }
    let opts = scope::report::ReportOptions {
        control: Some("scope-map".into()),
        bootstrap: 200,
        ..scope::report::ReportOptions::default()
    };
    let (rep, _) = scope::report::write_report(&tree, &opts).unwrap();
    let qd = rep.qd.expect("a qd section");
    assert_eq!(qd.arms.len(), 2);
    for a in &qd.arms {
        for (k, i) in a.run_indices.iter().enumerate() {
            let text =
                fs::read_to_string(tree.join(&a.name).join(format!("run-{i}/qd.csv"))).unwrap();
            let last: Vec<f64> = text
                .lines()
                .last()
                .unwrap()
                .split(',')
                .map(|v| v.parse().unwrap())
                .collect();
            assert_eq!(a.final_values[0][k], last[4], "qd_score");
            assert_eq!(a.final_values[1][k], last[3], "coverage");
            assert_eq!(a.final_values[2][k], last[6], "max_fitness");
        }
    }
    // One test per measure for the one non-control arm.
    assert_eq!(qd.tests.len(), 3);
    let md = fs::read_to_string(tree.join("report.md")).unwrap();
    assert!(md.contains("## Gait maps (MAP-Elites)"), "{md}");
    let stats = fs::read_to_string(tree.join("stats.json")).unwrap();
    assert!(stats.contains("\"qd\""));
}

fn scope_bin(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_scope"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_cli_writes_archive_parquet_adapts_and_refuses_bad_input_in_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("map.toml");
    fs::write(&cfg, tiny_map().to_toml()).unwrap();
    let map = tmp.path().join("map");
    let s = |p: &Path| p.display().to_string();
    let out = scope_bin(&[
        "evolve",
        "--config",
        &s(&cfg),
        "--out",
        &s(&map),
        "--jobs",
        "2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(map.join("archive.parquet").is_file());
    let dir = tmp.path().join("adapt");
    let out = scope_bin(&[
        "adapt",
        "--archive",
        &s(&map),
        "--damage",
        "LA=shortened:0.6",
        "--max-trials",
        "3",
        "--scratch-factor",
        "0",
        "--out",
        &s(&dir),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("intelligent trial and error") && stdout.contains("(b)"),
        "{stdout}"
    );
    let rep: serde_json::Value =
        serde_json::from_slice(&fs::read(dir.join("adapt.json")).unwrap()).unwrap();
    let trials = rep["trials"].as_array().unwrap().len();
    assert!((1..=3).contains(&trials));
    let csv = fs::read_to_string(dir.join("trials.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + trials);
    for (args, says) in [
        (
            vec![
                "adapt",
                "--archive",
                &s(&map),
                "--damage",
                "RM=broken",
                "--out",
                &s(&dir),
            ],
            "--damage RM=broken",
        ),
        (
            vec![
                "adapt",
                "--archive",
                &s(&dir),
                "--damage",
                "RM=missing",
                "--out",
                &s(&dir),
            ],
            "archive.json",
        ),
        (
            vec![
                "adapt",
                "--archive",
                &s(&map),
                "--damage",
                "RM=missing",
                "--max-trials",
                "0",
                "--out",
                &s(&dir),
            ],
            "--max-trials",
        ),
        (
            vec![
                "replay",
                "--archive",
                &s(&map),
                "--cell",
                "64",
                "--out",
                &s(&dir.join("r.html")),
            ],
            "--cell 64",
        ),
    ] {
        let out = scope_bin(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(says) && err.trim_end().lines().count() == 1,
            "{args:?}: {err}"
        );
    }
}

#[derive(serde::Deserialize)]
struct CvtArchive {
    bins: Vec<usize>,
    centroids: Vec<Vec<f64>>,
    elites: Vec<Elite>,
}

#[test]
fn a_cvt_map_stores_its_centroids_places_each_elite_at_the_nearest_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let mut cfg = tiny_map();
    {
        let q = cfg.qd.as_mut().unwrap();
        q.archive = scope::config::QdArchive::Cvt;
        q.cells = Some(12);
        q.samples = Some(600);
    }
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    run(&cfg, &one, 1);
    let a: CvtArchive =
        serde_json::from_slice(&fs::read(one.join("archive.json")).unwrap()).unwrap();
    assert!(a.bins.is_empty());
    assert_eq!(a.centroids.len(), 12);
    assert!(!a.elites.is_empty());
    for c in &a.centroids {
        assert_eq!(c.len(), 6);
        assert!(c.iter().all(|v| (0.0..=1.0).contains(v)), "{c:?}");
    }
    // The elite's cell is its descriptor's nearest centroid (naive scan).
    for e in &a.elites {
        let d2 = |c: &Vec<f64>| -> f64 {
            c.iter()
                .zip(&e.descriptor)
                .map(|(x, y)| (x - y) * (x - y))
                .sum()
        };
        let best = a.centroids.iter().map(d2).fold(f64::INFINITY, f64::min);
        assert_eq!(d2(&a.centroids[e.cell]), best, "cell {}", e.cell);
    }
    // Another thread count: the same centroids and map, byte for byte.
    run(&cfg, &two, 2);
    for f in ["archive.json", "qd.csv", "best.json"] {
        assert_eq!(
            fs::read(one.join(f)).unwrap(),
            fs::read(two.join(f)).unwrap(),
            "{f}"
        );
    }
    // Cells are named by index only.
    let map = scope::adapt::GaitMap::read(&one).unwrap();
    assert_eq!(map.cells(), 12);
    assert!(
        map.cell_index("0,1,0,1,0,1")
            .unwrap_err()
            .contains("no bins")
    );
    assert!(map.cell_index("12").is_err());
    // The parquet table has no bin columns and carries the centroids.
    let p = scope::map_table::convert_run(&one).unwrap().unwrap();
    let b = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(
        fs::File::open(&p).unwrap(),
    )
    .unwrap();
    let kv = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .clone();
    let centroids = kv.iter().find(|k| k.key == "centroids").unwrap();
    let back: Vec<Vec<f64>> = serde_json::from_str(centroids.value.as_deref().unwrap()).unwrap();
    assert_eq!(back, a.centroids);
    let names: Vec<String> = b
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with("bin_")), "{names:?}");
    assert_eq!(names.len(), 1 + 6 + 2);
}
