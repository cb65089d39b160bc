//! End to end: tiny evolve runs, interrupted and resumed, against uninterrupted ones.

use std::fs;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use scope::config::{Config, Method, TrialMode};
use scope::evolve::{self, EvolveError, Outcome, RunOptions, RunSummary};

/// A run small enough for a test: 8 individuals, 6 generations, 1-cycle trials.
fn tiny(mode: TrialMode, method: Method) -> Config {
    let mut c = Config::default();
    c.run.method = method;
    c.run.seed = 7;
    c.run.generations = 6;
    c.run.checkpoint_every = 2;
    c.ga.population = 8;
    c.ga.tournament = 4;
    // Large enough that some genes mutate in six generations.
    c.ga.mutation_rate = 0.05;
    c.sim.mode = mode;
    c.sim.trial_steps = 2 * (c.sim.read_steps + c.sim.track_steps);
    c
}

fn run_plain(cfg: &Config, dir: &Path) -> RunSummary {
    match evolve::run(cfg, dir, RunOptions::default()).unwrap() {
        Outcome::Finished(s) => s,
        other => panic!("expected a fresh finish, got {other:?}"),
    }
}

/// Runs with a stop request raised after generation `stop_at`, then resumes.
fn run_interrupted(cfg: &Config, dir: &Path, stop_at: u64) -> RunSummary {
    let stop = Arc::new(AtomicUsize::new(0));
    let s2 = stop.clone();
    let mut obs = move |b: &evolve::BatchInfo| {
        if b.generation == stop_at {
            s2.store(10, Ordering::SeqCst);
        }
    };
    let err = evolve::run(
        cfg,
        dir,
        RunOptions {
            stop,
            observer: Some(&mut obs),
            ..RunOptions::default()
        },
    )
    .unwrap_err();
    assert!(matches!(err, EvolveError::Interrupted(_)), "{err}");
    assert!(dir.join("checkpoint.json").exists());
    let progress = fs::read_to_string(dir.join("progress.json")).unwrap();
    assert!(progress.contains("\"interrupted\""), "{progress}");
    match evolve::run(
        cfg,
        dir,
        RunOptions {
            resume: true,
            ..RunOptions::default()
        },
    )
    .unwrap()
    {
        Outcome::Finished(s) => s,
        other => panic!("expected the resumed run to finish, got {other:?}"),
    }
}

fn assert_same_files(a: &Path, b: &Path) {
    for f in ["evaluations.csv", "best.json", "config.toml"] {
        assert_eq!(
            fs::read(a.join(f)).unwrap(),
            fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
    let sa: RunSummary =
        serde_json::from_slice(&fs::read(a.join("summary.json")).unwrap()).unwrap();
    let mut sb: RunSummary =
        serde_json::from_slice(&fs::read(b.join("summary.json")).unwrap()).unwrap();
    sb.timing = sa.timing.clone();
    assert_eq!(sa, sb, "summary.json differs beyond timing");
    assert!(!a.join("checkpoint.json").exists());
}

fn resume_equals_uninterrupted(mode: TrialMode, method: Method) {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny(mode, method);
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    let sa = run_plain(&cfg, &a);
    // Stop at an odd generation, between two periodic checkpoints, so the resume has to drop
    // rows written after the last periodic checkpoint... unless the signal checkpoint is used.
    let sb = run_interrupted(&cfg, &b, 3);
    assert_eq!(sa.evaluations, 8 + 2 * 6);
    assert_eq!(sb.evaluations, sa.evaluations);
    assert_same_files(&a, &b);
    let rows = fs::read_to_string(a.join("evaluations.csv")).unwrap();
    assert_eq!(rows.lines().count(), 1 + 8 + 12);
    assert!(rows.starts_with("Generation,Individual,DistanceDifference,"));
}

#[test]
fn resumed_run_equals_uninterrupted_in_continuous_mode() {
    resume_equals_uninterrupted(TrialMode::Continuous, Method::Scope);
}

#[test]
fn a_run_under_the_release_conventions_resumes_bit_identically() {
    // The hand-over window carries a begun window (and the predecessor's decision) across a
    // checkpoint; 150 steps is not a whole number of cycles, so later windows start mid-cycle.
    let tmp = tempfile::tempdir().unwrap();
    let mut cfg = tiny(TrialMode::Continuous, Method::Scope);
    cfg.sim.trial_steps = 150;
    cfg.sim.coxa_sign = scope_sim::CoxaSign::Release;
    cfg.sim.history_layout = scope_sim::HistoryLayout::Release;
    cfg.sim.window = scope_sim::Window::Handover;
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_plain(&cfg, &a);
    run_interrupted(&cfg, &b, 3);
    assert_same_files(&a, &b);
    // ...and the conventions changed the run.
    let mut plain = cfg.clone();
    plain.sim.coxa_sign = scope_sim::CoxaSign::Mirrored;
    plain.sim.history_layout = scope_sim::HistoryLayout::Fifty;
    plain.sim.window = scope_sim::Window::Trial;
    let c = tmp.path().join("c");
    run_plain(&plain, &c);
    assert_ne!(
        fs::read(a.join("evaluations.csv")).unwrap(),
        fs::read(c.join("evaluations.csv")).unwrap()
    );
}

#[test]
fn resumed_run_equals_uninterrupted_in_reset_mode() {
    resume_equals_uninterrupted(TrialMode::Reset, Method::Raw);
}

#[test]
fn a_run_under_randomised_worlds_resumes_bit_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let mut cfg = tiny(TrialMode::Reset, Method::Scope);
    cfg.sim.randomize = Some(scope_sim::Randomize {
        push_force_n: Some([0.0, 300.0]),
        friction_scale: Some([0.5, 1.25]),
        terrain_level: Some([0, 3]),
        damage_probability: Some(0.3),
        ..Default::default()
    });
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_plain(&cfg, &a);
    run_interrupted(&cfg, &b, 3);
    assert_same_files(&a, &b);
    // The worlds differ from trial to trial: a plain reset-mode run of the same seed does not
    // give the same evaluations.
    let mut plain = cfg.clone();
    plain.sim.randomize = None;
    let c = tmp.path().join("c");
    run_plain(&plain, &c);
    assert_ne!(
        fs::read(a.join("evaluations.csv")).unwrap(),
        fs::read(c.join("evaluations.csv")).unwrap()
    );
}

#[test]
fn same_seed_twice_gives_identical_files_and_another_seed_does_not() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny(TrialMode::Continuous, Method::Scope);
    run_plain(&cfg, &tmp.path().join("a"));
    run_plain(&cfg, &tmp.path().join("b"));
    assert_same_files(&tmp.path().join("a"), &tmp.path().join("b"));
    let mut other = cfg.clone();
    other.run.seed = 8;
    run_plain(&other, &tmp.path().join("c"));
    assert_ne!(
        fs::read(tmp.path().join("a/evaluations.csv")).unwrap(),
        fs::read(tmp.path().join("c/evaluations.csv")).unwrap()
    );
}

#[test]
fn csv_rows_agree_with_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny(TrialMode::Continuous, Method::Scope);
    let s = run_plain(&cfg, tmp.path());
    let mut rdr = csv::Reader::from_path(tmp.path().join("evaluations.csv")).unwrap();
    let rows: Vec<(u64, f64)> = rdr
        .records()
        .map(|r| {
            let r = r.unwrap();
            (r[0].parse().unwrap(), r[2].parse().unwrap())
        })
        .collect();
    let best = rows.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(s.best_so_far, best);
    let last: Vec<f64> = rows.iter().filter(|r| r.0 == 6).map(|r| r.1).collect();
    assert_eq!(last.len(), 2);
    assert_eq!(s.final_mean, (last[0] + last[1]) / 2.0);
    assert_eq!(s.genome_len, 108);
    assert_eq!(s.best_genome.len(), 108);
}

#[test]
fn folder_rules_protect_existing_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny(TrialMode::Reset, Method::Scope);
    run_plain(&cfg, tmp.path());
    // A finished run is not overwritten without --force...
    let err = evolve::run(&cfg, tmp.path(), RunOptions::default()).unwrap_err();
    assert!(err.to_string().contains("--force"), "{err}");
    // ...is returned as it is with --resume...
    let again = evolve::run(
        &cfg,
        tmp.path(),
        RunOptions {
            resume: true,
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert!(matches!(again, Outcome::AlreadyFinished(_)));
    // ...and a resume with another config is refused.
    let mut other = cfg.clone();
    other.ga.mutation_sigma = 0.25;
    let err = evolve::run(
        &other,
        tmp.path(),
        RunOptions {
            resume: true,
            ..RunOptions::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("another config"), "{err}");
}

#[test]
fn corrupt_or_foreign_checkpoints_are_reported_not_crashed_on() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny(TrialMode::Continuous, Method::Scope);
    let dir = tmp.path().join("r");
    let stop = Arc::new(AtomicUsize::new(10));
    let err = evolve::run(
        &cfg,
        &dir,
        RunOptions {
            stop,
            ..RunOptions::default()
        },
    )
    .unwrap_err();
    assert!(matches!(err, EvolveError::Interrupted(_)));
    let ck = dir.join("checkpoint.json");
    let full = fs::read(&ck).unwrap();

    // Another config's checkpoint.
    let mut other = cfg.clone();
    other.ga.mutation_rate = 0.5;
    let resume = || RunOptions {
        resume: true,
        ..RunOptions::default()
    };
    let err = evolve::run(&other, &dir, resume()).unwrap_err();
    assert!(err.to_string().contains("another config"), "{err}");

    // A truncated checkpoint.
    fs::write(&ck, &full[..full.len() / 2]).unwrap();
    let err = evolve::run(&cfg, &dir, resume()).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("corrupt or truncated"), "{msg}");
    assert!(!msg.contains('\n'), "{msg}");

    // Restored, it resumes and finishes.
    fs::write(&ck, &full).unwrap();
    assert!(matches!(
        evolve::run(&cfg, &dir, resume()).unwrap(),
        Outcome::Finished(_)
    ));
}

#[test]
fn a_crash_after_a_checkpoint_drops_the_later_rows_and_regenerates_them() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny(TrialMode::Continuous, Method::Scope);
    let a = tmp.path().join("a");
    run_plain(&cfg, &a);
    // A run stopped at generation 2 leaves a checkpoint; keep a copy of it.
    let b = tmp.path().join("b");
    let stop = Arc::new(AtomicUsize::new(0));
    let s2 = stop.clone();
    let mut obs = move |i: &evolve::BatchInfo| {
        if i.generation == 2 {
            s2.store(15, Ordering::SeqCst);
        }
    };
    let opts = RunOptions {
        stop,
        observer: Some(&mut obs),
        ..RunOptions::default()
    };
    assert!(evolve::run(&cfg, &b, opts).is_err());
    let ck = fs::read(b.join("checkpoint.json")).unwrap();
    // Pretend the process then ran on to the end but crashed before writing its summary: the
    // CSV holds rows the checkpoint does not know about.
    fs::copy(a.join("evaluations.csv"), b.join("evaluations.csv")).unwrap();
    fs::write(b.join("checkpoint.json"), ck).unwrap();
    let resumed = evolve::run(
        &cfg,
        &b,
        RunOptions {
            resume: true,
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert!(matches!(resumed, Outcome::Finished(_)));
    assert_same_files(&a, &b);
}

#[test]
fn a_frozen_top_k_mask_survives_resume_and_reaches_best_json() {
    let tmp = tempfile::tempdir().unwrap();
    let mut cfg = tiny(TrialMode::Continuous, Method::Scope);
    cfg.compression.selection = scope::config::Selection::TopK {
        k: 10,
        freeze: true,
    };
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    let sa = run_plain(&cfg, &a);
    assert_eq!(sa.genome_len, 10 + 54);
    // Interrupted after generation 3: the resumed run must use the mask chosen at the start of
    // the run, not one chosen from the history at the time of the resume.
    run_interrupted(&cfg, &b, 3);
    assert_same_files(&a, &b);
    let best = scope::evolve::BestGenome::read(&a.join("best.json")).unwrap();
    let Some(scope::inputs::EncoderState::TopK { mask }) = best.inputs.clone() else {
        panic!("top-K run records its mask: {:?}", best.inputs);
    };
    assert_eq!(mask.len(), 10);
    let policy = best.policy().unwrap();
    assert_eq!(
        policy.encoder_state(),
        Some(scope::inputs::EncoderState::TopK { mask })
    );
}

/// Every input kind, policy head and optimiser with state of its own (a noise stream, a drawn
/// projection, a PCA basis fitted after the first batch, sensor noise, an energy-chosen block,
/// the ESs' distributions) resumes from a checkpoint in the middle of the run exactly as the
/// uninterrupted run goes on, and its best.json replays with the run's inputs.
#[test]
fn every_kind_and_optimiser_resumes_bit_identically_and_replays() {
    use scope::config::Algorithm;
    type Tweak = fn(&mut Config);
    let kinds: Vec<(&str, Tweak)> = vec![
        ("noise-inputs", |c| c.run.method = Method::NoiseInputs),
        ("random-projection", |c| {
            c.run.method = Method::RandomProjection
        }),
        ("pca", |c| {
            c.run.method = Method::Pca;
            // 8 genomes x 2 cycles = 16 histories: at most 15 components.
            c.compression.k1 = 3;
            c.compression.k2 = 4;
        }),
        ("haar", |c| c.run.method = Method::Haar),
        ("dct3", |c| c.run.method = Method::Dct3),
        ("weight-dct", |c| {
            c.run.method = Method::WeightDct;
            c.policy.raw_reduction = scope::config::RawReduction::Mean;
        }),
        ("conv", |c| c.run.method = Method::Conv),
        ("open-loop", |c| c.run.method = Method::OpenLoop),
        ("channel-major", |c| {
            c.compression.layout = scope::config::Layout::ChannelMajor
        }),
        ("energy", |c| c.compression.energy = Some(0.5)),
        ("sensor-noise", |c| c.sim.sensor_noise_rad = 0.05),
        ("cmaes", |c| c.optimizer.algorithm = Algorithm::Cmaes),
        ("sep-cmaes", |c| c.optimizer.algorithm = Algorithm::SepCmaes),
        ("snes", |c| c.optimizer.algorithm = Algorithm::Snes),
    ];
    for (name, tweak) in kinds {
        let tmp = tempfile::tempdir().unwrap();
        let mut cfg = tiny(TrialMode::Continuous, Method::Scope);
        tweak(&mut cfg);
        cfg.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
        let sa = run_plain(&cfg, &a);
        let sb = run_interrupted(&cfg, &b, 3);
        assert_eq!(sa.generations_done, 6, "{name}");
        assert_same_files(&a, &b);
        assert_eq!(sb.best_genome, sa.best_genome, "{name}");
        // best.json replays with the run's inputs (its state restores into a fresh policy).
        let best = scope::evolve::BestGenome::read(&a.join("best.json"))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut p = best.policy().unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut sim = scope_sim::Simulator::new(&best.config.sim).unwrap();
        let r = sim.run_trial(&mut p);
        assert!(r.distance_m.is_finite(), "{name}");
        if name == "energy" {
            let chosen = fs::read_to_string(a.join("inputs.json")).unwrap();
            assert!(chosen.contains("energy_k2"), "{name}: {chosen}");
            assert_eq!(best.config.compression.energy, None);
        }
    }
}
