//! Testing evolved gaits under conditions they were not evolved in (`scope evaluate`).
//!
//! A [`Plan`] is subjects (genomes with the config they were evolved under: a run's
//! `best.json` or `final.json`) × the conditions of a [`Suite`]; every (subject, condition)
//! is a unit of one or `trials` reset-mode trials ([`suite`] says which). [`run`] evaluates
//! the units on `jobs` threads through the one door ([`crate::Evaluator`]): trial `t` of a
//! unit is a fresh simulator of the condition's config whose condition and sensor-noise
//! streams are seeded from `t` alone, so a trial is a pure function of (genome, condition, t)
//! and the result is bit-identical for any `jobs`, any order and any interruption.
//!
//! The output folder holds `plan.json` (what is being evaluated; a folder is only continued
//! by the same plan) and `journal.csv`, one line per trial, appended and synced unit by unit:
//! an interrupted evaluation continues where it stopped when the same command is run again.
//! Turning the trials into tables, tests and reports is the caller's (the CLI's).

pub mod suite;

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

pub use suite::{Condition, Suite, SuiteError, is_random};

use crate::config::Config;
use crate::eval::Evaluator;
use crate::inputs::{seeds, sub_seed};
use crate::io::{json_bytes, write_atomic};
use crate::run_folder::BestGenome;
use crate::run_lock::{LockError, RunLock};

/// One genome to test.
#[derive(Clone, Debug)]
pub struct Subject {
    /// The arm (method or experiment arm) it comes from; `genome` for a lone file.
    pub arm: String,
    /// Its run's index within the arm.
    pub run: u64,
    /// The genome, the config it was evolved under and its encoder state.
    pub genome: BestGenome,
}

/// One trial of one subject under one condition: a row of `evaluations`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct TrialRecord {
    /// The subject's arm.
    pub arm: String,
    /// The subject's run index.
    pub run: u64,
    /// The subject's run seed.
    pub seed: u64,
    /// The condition's name.
    pub condition: String,
    /// The trial's number, 1-based (its world's seed).
    pub trial: u64,
    /// Distance walked, m (0 after a fault).
    pub distance_m: f64,
    /// Whether the body tipped over during the trial.
    pub tipped_over: bool,
    /// Why the simulator stopped the trial, if it did (empty: it did not).
    pub fault: String,
    /// Lowest body height, m.
    pub height_min_m: f64,
    /// Highest body height, m.
    pub height_max_m: f64,
    /// Commands clipped by the rate limit.
    pub rate_clamps: u64,
    /// Commands clipped by the joint limits.
    pub limit_clamps: u64,
    /// The body's displacement along x over the trial, m (`distance_m` = √(dx² + dy²)): with
    /// `dy_m`, what tells a walk from a push's slide (a push adds its own displacement).
    pub dx_m: f64,
    /// The body's displacement along y over the trial, m.
    pub dy_m: f64,
}

/// The columns of a trial record, in order (the journal's header).
pub const COLUMNS: [&str; 14] = [
    "arm",
    "run",
    "seed",
    "condition",
    "trial",
    "distance_m",
    "tipped_over",
    "fault",
    "height_min_m",
    "height_max_m",
    "rate_clamps",
    "limit_clamps",
    "dx_m",
    "dy_m",
];

/// Files an evaluation folder holds.
pub mod files {
    /// What is evaluated (suite, subjects, trials).
    pub const PLAN: &str = "plan.json";
    /// One line per trial done, appended unit by unit.
    pub const JOURNAL: &str = "journal.csv";
}

/// Why an evaluation could not be done.
#[derive(Debug, thiserror::Error)]
pub enum RobustnessError {
    /// The suite, or a condition for a subject, is not valid.
    #[error(transparent)]
    Suite(#[from] SuiteError),
    /// A subject cannot be evaluated (its genome does not fit its config).
    #[error("{arm} run {run}: {why}")]
    Subject {
        /// The subject's arm.
        arm: String,
        /// Its run index.
        run: u64,
        /// What is wrong.
        why: String,
    },
    /// The folder holds another evaluation.
    #[error("{dir}: {why}")]
    Folder {
        /// The output folder.
        dir: String,
        /// What is there and what to do.
        why: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Another process writes the folder.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// Stopped on request; the trials done are in the journal.
    #[error("interrupted after {done} of {total} trials; run the same command again to continue")]
    Interrupted {
        /// Trials done (in the journal).
        done: usize,
        /// Trials planned.
        total: usize,
    },
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> RobustnessError + '_ {
    move |source| RobustnessError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// One (subject, condition): its config and how many trials it runs.
#[derive(Clone, Debug)]
pub struct Unit {
    /// Index into [`Plan::subjects`].
    pub subject: usize,
    /// Index into the suite's conditions.
    pub condition: usize,
    /// The condition's config for this subject.
    pub config: Config,
    /// Trials: 1 when nothing in the condition is random, else the suite's.
    pub trials: usize,
}

/// Subjects × conditions, every config resolved and checked.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The suite.
    pub suite: Suite,
    /// The genomes, in output order.
    pub subjects: Vec<Subject>,
    /// Subject-major: unit `s · conditions + c`.
    pub units: Vec<Unit>,
}

/// What `plan.json` records: enough to refuse continuing a folder with another plan.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
struct PlanRecord {
    version: String,
    suite: Suite,
    /// `arm/run seed sha256(genome)` per subject.
    subjects: Vec<String>,
    /// `sha256:` of each unit's config, subject-major.
    configs: Vec<String>,
    trials: Vec<usize>,
}

fn genome_hash(g: &[f64]) -> String {
    let mut h = Sha256::new();
    for x in g {
        h.update(x.to_bits().to_le_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

impl Plan {
    /// Resolves every (subject, condition) config, builds one simulator of each distinct config
    /// and one policy per subject and robot, so a bad condition (an unknown field, a leg the robot does not have, a
    /// negative force) or a genome that does not fit is an error before anything runs.
    /// `trials` overrides the suite's.
    pub fn new(
        mut suite: Suite,
        subjects: Vec<Subject>,
        trials: Option<usize>,
    ) -> Result<Plan, RobustnessError> {
        if let Some(t) = trials {
            if !(1..=suite::MAX_TRIALS).contains(&t) {
                return Err(SuiteError::Invalid {
                    source_name: suite.source_name.clone(),
                    message: format!("--trials {t}: must be in 1..={}", suite::MAX_TRIALS),
                }
                .into());
            }
            suite.suite.trials = t;
        }
        let mut units = Vec::with_capacity(subjects.len() * suite.conditions.len());
        // One simulator per distinct config (it checks the condition: fields, legs, model) and
        // one policy per subject and robot (it checks the genome fits).
        let mut robots: std::collections::BTreeMap<String, scope_sim::RobotLayout> =
            std::collections::BTreeMap::new();
        let mut fitted: std::collections::BTreeSet<(usize, String)> =
            std::collections::BTreeSet::new();
        for (si, s) in subjects.iter().enumerate() {
            for (ci, c) in suite.conditions.iter().enumerate() {
                let config = suite.condition_config(&s.genome.config, c)?;
                let hash = config.hash();
                if !robots.contains_key(&hash) {
                    let sim = scope_sim::Simulator::new(&config.sim).map_err(|e| {
                        RobustnessError::Suite(SuiteError::Condition {
                            source_name: suite.source_name.clone(),
                            condition: c.name.clone(),
                            message: e.to_string(),
                        })
                    })?;
                    robots.insert(hash.clone(), sim.robot().clone());
                }
                let robot = &robots[&hash];
                if fitted.insert((si, robot.model.clone())) {
                    s.genome
                        .policy_for(robot)
                        .map_err(|e| RobustnessError::Subject {
                            arm: s.arm.clone(),
                            run: s.run,
                            why: e.to_string(),
                        })?;
                }
                let trials = if is_random(&config.sim) {
                    suite.suite.trials
                } else {
                    1
                };
                units.push(Unit {
                    subject: si,
                    condition: ci,
                    config,
                    trials,
                });
            }
        }
        Ok(Plan {
            suite,
            subjects,
            units,
        })
    }

    /// Trials in the whole plan.
    pub fn total_trials(&self) -> usize {
        self.units.iter().map(|u| u.trials).sum()
    }

    fn record(&self) -> PlanRecord {
        PlanRecord {
            version: env!("CARGO_PKG_VERSION").into(),
            // Where the suite was read from does not matter, what it says does.
            suite: Suite {
                source_name: String::new(),
                ..self.suite.clone()
            },
            subjects: self
                .subjects
                .iter()
                .map(|s| {
                    format!(
                        "{}/{} {} {}",
                        s.arm,
                        s.run,
                        s.genome.config.run.seed,
                        genome_hash(&s.genome.genome)
                    )
                })
                .collect(),
            configs: self.units.iter().map(|u| u.config.hash()).collect(),
            trials: self.units.iter().map(|u| u.trials).collect(),
        }
    }
}

/// A fresh evaluator for trial `t` of a genome under `config`: the simulator's condition and
/// sensor-noise streams seeded from `t`, the genome's policy with its encoder state.
fn trial_evaluator(config: &Config, genome: &BestGenome, t: u64) -> Result<Evaluator, String> {
    let mut sim = scope_sim::Simulator::new(&config.sim).map_err(|e| format!("simulator: {e}"))?;
    sim.seed_conditions(sub_seed(t, seeds::CONDITIONS));
    sim.seed_sensor_noise(sub_seed(t, seeds::SENSOR_NOISE));
    let policy = genome.policy_for(sim.robot()).map_err(|e| e.to_string())?;
    Ok(Evaluator::from_parts(sim, policy))
}

/// Runs trial `t` of `unit`.
fn run_trial(plan: &Plan, unit: &Unit, t: u64) -> Result<TrialRecord, String> {
    let s = &plan.subjects[unit.subject];
    let mut ev = trial_evaluator(&unit.config, &s.genome, t)?;
    let e = ev
        .evaluate_batch(std::slice::from_ref(&s.genome.genome))
        .map_err(|e| e.to_string())?
        .pop()
        .ok_or("no trial ran")?;
    let r = e.trial;
    Ok(TrialRecord {
        arm: s.arm.clone(),
        run: s.run,
        seed: s.genome.config.run.seed,
        condition: plan.suite.conditions[unit.condition].name.clone(),
        trial: t,
        distance_m: e.fitness,
        tipped_over: r.tipped_over,
        fault: r.fault.unwrap_or_default(),
        height_min_m: r.height_min_m,
        height_max_m: r.height_max_m,
        rate_clamps: r.rate_clamps,
        limit_clamps: r.limit_clamps,
        dx_m: r.displacement_m[0],
        dy_m: r.displacement_m[1],
    })
}

/// How [`run`] goes about it.
pub struct RunOptions<'a> {
    /// Threads.
    pub jobs: usize,
    /// Start over in a folder that holds another (or the same) evaluation.
    pub force: bool,
    /// Set (to a signal number) to stop after the trials in progress.
    pub stop: Option<&'a AtomicUsize>,
    /// Told `(trials done, trials planned)` after each group of units.
    pub progress: Option<&'a mut dyn FnMut(usize, usize)>,
}

/// Evaluates `plan` into `dir` (created if needed), continuing a journal of the same plan, and
/// returns every trial in plan order (subject, condition, trial).
pub fn run(
    plan: &Plan,
    dir: &Path,
    mut opts: RunOptions<'_>,
) -> Result<Vec<TrialRecord>, RobustnessError> {
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let _lock = RunLock::acquire(dir)?;
    let plan_path = dir.join(files::PLAN);
    let journal_path = dir.join(files::JOURNAL);
    let record = plan.record();
    let mut done: Vec<TrialRecord> = Vec::new();
    if plan_path.exists() && !opts.force {
        let text = fs::read_to_string(&plan_path).map_err(io_err(&plan_path))?;
        let old: Option<PlanRecord> = serde_json::from_str(&text).ok();
        if old
            .as_ref()
            .map(|o| (&o.suite, &o.subjects, &o.configs, &o.trials))
            != Some((
                &record.suite,
                &record.subjects,
                &record.configs,
                &record.trials,
            ))
        {
            return Err(RobustnessError::Folder {
                dir: dir.display().to_string(),
                why: "holds an evaluation of another suite or other genomes; use another --out or --force to start over".into(),
            });
        }
        done = read_journal(&journal_path)?;
    } else {
        for f in [&plan_path, &journal_path] {
            if f.exists() {
                fs::remove_file(f).map_err(io_err(f))?;
            }
        }
        write_atomic(&plan_path, &json_bytes(&record)).map_err(io_err(&plan_path))?;
    }
    // Units already complete in the journal; a unit cut short is run again.
    let key = |r: &TrialRecord| (r.arm.clone(), r.run, r.condition.clone());
    let unit_key = |u: &Unit| {
        let s = &plan.subjects[u.subject];
        (
            s.arm.clone(),
            s.run,
            plan.suite.conditions[u.condition].name.clone(),
        )
    };
    let mut complete = std::collections::BTreeMap::<(String, u64, String), Vec<TrialRecord>>::new();
    for r in done {
        complete.entry(key(&r)).or_default().push(r);
    }
    let pending: Vec<usize> = (0..plan.units.len())
        .filter(|&i| {
            let u = &plan.units[i];
            complete.get(&unit_key(u)).map_or(0, |v| v.len()) != u.trials
        })
        .collect();
    for &i in &pending {
        complete.remove(&unit_key(&plan.units[i]));
    }
    // Rewrite the journal with exactly the complete units, so cut-short lines never stay.
    let mut journal = rewrite_journal(&journal_path, complete.values().flatten())?;
    let total = plan.total_trials();
    let mut n_done: usize = complete.values().map(|v| v.len()).sum();
    if let Some(p) = opts.progress.as_mut() {
        p(n_done, total);
    }
    let jobs = opts.jobs.max(1);
    // Groups of whole units with at least 8 trials per thread, so the threads stay busy and
    // the journal is synced every few seconds.
    let mut k = 0;
    while k < pending.len() {
        if opts.stop.is_some_and(|s| s.load(Ordering::SeqCst) != 0) {
            return Err(RobustnessError::Interrupted {
                done: n_done,
                total,
            });
        }
        let mut group = Vec::new();
        let mut trials = 0;
        while k < pending.len() && trials < 8 * jobs {
            group.push(pending[k]);
            trials += plan.units[pending[k]].trials;
            k += 1;
        }
        let items: Vec<(usize, u64)> = group
            .iter()
            .flat_map(|&u| (1..=plan.units[u].trials as u64).map(move |t| (u, t)))
            .collect();
        let results = crate::pool::map(jobs, &items, |_, &(u, t)| {
            run_trial(plan, &plan.units[u], t)
        });
        let mut rows = Vec::with_capacity(results.len());
        for (r, &(u, _)) in results.into_iter().zip(&items) {
            let unit = &plan.units[u];
            let s = &plan.subjects[unit.subject];
            rows.push(r.map_err(|why| RobustnessError::Subject {
                arm: s.arm.clone(),
                run: s.run,
                why: format!(
                    "condition {}: {why}",
                    plan.suite.conditions[unit.condition].name
                ),
            })?);
        }
        append(&mut journal, &journal_path, &rows)?;
        n_done += rows.len();
        for r in rows {
            complete.entry(key(&r)).or_default().push(r);
        }
        if let Some(p) = opts.progress.as_mut() {
            p(n_done, total);
        }
    }
    // Plan order: subjects, then conditions, then trials.
    let mut out = Vec::with_capacity(total);
    for u in &plan.units {
        if let Some(mut v) = complete.remove(&unit_key(u)) {
            v.sort_by_key(|r| r.trial);
            out.extend(v);
        }
    }
    Ok(out)
}

fn read_journal(path: &Path) -> Result<Vec<TrialRecord>, RobustnessError> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let mut bytes = fs::read(path).map_err(io_err(path))?;
    // A line cut by a crash has no newline yet (and might parse as other numbers): it goes.
    let end = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    bytes.truncate(end);
    let mut rd = csv::Reader::from_reader(bytes.as_slice());
    Ok(rd
        .deserialize::<TrialRecord>()
        .map_while(Result::ok)
        .collect())
}

fn rewrite_journal<'a>(
    path: &Path,
    rows: impl Iterator<Item = &'a TrialRecord>,
) -> Result<File, RobustnessError> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    let mut bytes = COLUMNS.join(",").into_bytes();
    bytes.push(b'\n');
    for r in rows {
        w.serialize(r).map_err(|e| RobustnessError::Io {
            path: path.display().to_string(),
            source: std::io::Error::other(e.to_string()),
        })?;
    }
    bytes.extend(w.into_inner().unwrap_or_default());
    write_atomic(path, &bytes).map_err(io_err(path))?;
    OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(io_err(path))
}

fn append(file: &mut File, path: &Path, rows: &[TrialRecord]) -> Result<(), RobustnessError> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| RobustnessError::Io {
            path: path.display().to_string(),
            source: std::io::Error::other(e.to_string()),
        })?;
    }
    let bytes = w.into_inner().unwrap_or_default();
    file.write_all(&bytes).map_err(io_err(path))?;
    file.sync_data().map_err(io_err(path))
}

/// A genome file found in a tree: (arm, run index, path).
pub type TreeGenome = (String, u64, PathBuf);

/// The run folders of a tree (`DIR/<arm>/run-<i>/`) with the genome file `which`
/// (`best.json` or `final.json`): `(arm, run index, path)` in arm then run order, arms limited
/// to `arms` when given. Folders without the file (unfinished runs) are returned in the second
/// list with why.
pub fn tree_genomes(
    dir: &Path,
    which: &str,
    arms: Option<&[String]>,
) -> Result<(Vec<TreeGenome>, Vec<String>), RobustnessError> {
    let mut found = Vec::new();
    let mut skipped = Vec::new();
    let mut arm_dirs: Vec<(String, PathBuf)> = fs::read_dir(dir)
        .map_err(io_err(dir))?
        .filter_map(Result::ok)
        .filter(|e| e.path().is_dir())
        .map(|e| (e.file_name().to_string_lossy().into_owned(), e.path()))
        .collect();
    arm_dirs.sort();
    if let Some(a) = arms {
        for name in a {
            if !arm_dirs.iter().any(|(n, _)| n == name) {
                return Err(RobustnessError::Folder {
                    dir: dir.display().to_string(),
                    why: format!(
                        "--arms: no arm {name:?} (the tree has {})",
                        arm_dirs
                            .iter()
                            .map(|(n, _)| n.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            }
        }
        arm_dirs.retain(|(n, _)| a.contains(n));
        arm_dirs.sort_by_key(|(n, _)| a.iter().position(|x| x == n));
    }
    for (arm, adir) in arm_dirs {
        let mut runs: Vec<(u64, PathBuf)> = fs::read_dir(&adir)
            .map_err(io_err(&adir))?
            .filter_map(Result::ok)
            .filter_map(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.strip_prefix("run-")
                    .and_then(|i| i.parse::<u64>().ok())
                    .map(|i| (i, e.path()))
            })
            .collect();
        runs.sort();
        for (i, rdir) in runs {
            let f = rdir.join(which);
            if f.is_file() {
                found.push((arm.clone(), i, f));
            } else {
                skipped.push(format!("{}: no {which} (not finished?)", rdir.display()));
            }
        }
    }
    Ok((found, skipped))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Method;

    fn subject(arm: &str, run: u64, k: usize) -> Subject {
        let mut c = Config::default();
        c.run.method = Method::OpenLoop;
        c.run.seed = 10 + run;
        // Short trials: this tests the bookkeeping, not the gait.
        c.sim.trial_steps = 60;
        let setup = crate::RunSetup::resolve(&c).unwrap();
        let genome: Vec<f64> = (0..setup.size.genes)
            .map(|i| ((i * 7 + k * 13) as f64 * 0.61).sin() * 0.5)
            .collect();
        Subject {
            arm: arm.into(),
            run,
            genome: BestGenome {
                method: c.run.method,
                fitness: 0.0,
                generation: 0,
                genome,
                config: setup.effective.clone(),
                mask: None,
                inputs: None,
            },
        }
    }

    const SUITE: &str = r#"
[suite]
trials = 3
[[condition]]
name = "flat"
[[condition]]
name = "kick"
sim = { push = { velocity_m_s = 0.5, first_s = 0.5 } }
[[condition]]
name = "rm-missing"
sim = { damage = [ { leg = "RM", kind = "missing" } ] }
"#;

    fn plan() -> Plan {
        let suite = Suite::from_toml(SUITE, "t.toml").unwrap();
        let subjects = vec![subject("a", 0, 1), subject("a", 1, 2), subject("b", 0, 3)];
        Plan::new(suite, subjects, None).unwrap()
    }

    fn opts(jobs: usize) -> RunOptions<'static> {
        RunOptions {
            jobs,
            force: false,
            stop: None,
            progress: None,
        }
    }

    #[test]
    fn results_do_not_depend_on_jobs_and_random_conditions_get_their_trials() {
        let p = plan();
        // flat and rm-missing repeat exactly (1 trial); the random kick gets 3.
        assert_eq!(p.total_trials(), 3 * (1 + 3 + 1));
        let tmp = tempfile::tempdir().unwrap();
        let one = run(&p, &tmp.path().join("1"), opts(1)).unwrap();
        let two = run(&p, &tmp.path().join("2"), opts(2)).unwrap();
        assert_eq!(one, two);
        assert_eq!(one.len(), 15);
        let kick: Vec<f64> = one
            .iter()
            .filter(|r| r.arm == "a" && r.run == 0 && r.condition == "kick")
            .map(|r| r.distance_m)
            .collect();
        assert_eq!(kick.len(), 3);
        assert!(kick[0] != kick[1] || kick[1] != kick[2], "{kick:?}");
        // A trial is the same trial whoever else is in the plan.
        let suite = Suite::from_toml(SUITE, "t.toml").unwrap();
        let alone = Plan::new(suite, vec![subject("b", 0, 3)], None).unwrap();
        let b = run(&alone, &tmp.path().join("3"), opts(2)).unwrap();
        assert_eq!(b[..], one[10..]);
        // The journal holds every trial, and a finished folder is just read back.
        let again = run(&p, &tmp.path().join("2"), opts(2)).unwrap();
        assert_eq!(again, one);
    }

    #[test]
    fn an_interrupted_evaluation_continues_to_the_same_result_and_refuses_another_plan() {
        let p = plan();
        let tmp = tempfile::tempdir().unwrap();
        let full = run(&p, &tmp.path().join("full"), opts(1)).unwrap();
        let dir = tmp.path().join("cut");
        let stop = AtomicUsize::new(0);
        let mut calls = 0;
        let mut progress = |done: usize, _total: usize| {
            calls += 1;
            if done > 0 {
                stop.store(2, Ordering::SeqCst);
            }
        };
        let err = run(
            &p,
            &dir,
            RunOptions {
                jobs: 1,
                force: false,
                stop: Some(&stop),
                progress: Some(&mut progress),
            },
        )
        .unwrap_err();
        assert!(matches!(err, RobustnessError::Interrupted { .. }), "{err}");
        // A crash mid-line: the cut line is dropped, its unit run again.
        let j = dir.join(files::JOURNAL);
        let mut text = fs::read_to_string(&j).unwrap();
        let lines = text.lines().count();
        assert!(lines > 1 && lines < 16, "{lines}");
        text.push_str("a,1,11,kick,1,0.12");
        fs::write(&j, text).unwrap();
        let cont = run(&p, &dir, opts(2)).unwrap();
        assert_eq!(cont, full);
        // A journal from before dx_m and dy_m (12 columns) is not read as displacements of 0:
        // its trials run again, to the same result.
        let old: String = fs::read_to_string(&j)
            .unwrap()
            .lines()
            .map(|l| l.split(',').take(12).collect::<Vec<_>>().join(",") + "\n")
            .collect();
        assert!(old.starts_with("arm,run,seed,condition") && !old.contains("dx_m"));
        fs::write(&j, old).unwrap();
        assert_eq!(run(&p, &dir, opts(1)).unwrap(), full);
        assert!(
            full.iter()
                .all(|r| r.distance_m == (r.dx_m.powi(2) + r.dy_m.powi(2)).sqrt())
        );
        // Another suite in the same folder is refused; --force starts over.
        let other = Suite::from_toml(&SUITE.replace("trials = 3", "trials = 2"), "t.toml").unwrap();
        let p2 = Plan::new(other, vec![subject("a", 0, 1)], None).unwrap();
        let e = run(&p2, &dir, opts(1)).unwrap_err().to_string();
        assert!(e.contains("another suite"), "{e}");
        let forced = run(
            &p2,
            &dir,
            RunOptions {
                force: true,
                ..opts(1)
            },
        )
        .unwrap();
        assert_eq!(forced.len(), 1 + 2 + 1);
    }

    #[test]
    fn a_leg_the_robot_does_not_have_is_named_before_anything_runs() {
        let suite = Suite::from_toml(&SUITE.replace("\"RM\"", "\"XX\""), "t.toml").unwrap();
        let e = Plan::new(suite, vec![subject("a", 0, 1)], None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("condition \"rm-missing\"") && e.contains("sim.damage.leg = \"XX\""),
            "{e}"
        );
    }
}
