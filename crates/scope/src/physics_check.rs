//! `scope physics-check`: does a physics setting behave like a fine reference step?
//!
//! A setting (a `[sim]` table: model, physics step, servo, …) and the same setting with a fine
//! physics step (2 ms by default) run the same fixed suite, and each metric is compared:
//!
//! | metric | what | tolerance |
//! |---|---|---|
//! | reference gait | mean distance of 3 reset-mode trials of the model's reference gait (the tripod for the Mantis) | 5% |
//! | standing height | body height held in the keyframe pose, mean over the last second of 5 s | 5% |
//! | stand gait | body height at the end of one reset-mode trial of the stand gait (every joint driven from the keyframe to the middle of its control range and held): a slow move under the robot's whole weight, which the other metrics lack; the setting must end with as many feet on the ground as the reference (on flat ground with every leg: all) | 5% |
//! | random genomes q25 / median / q75 | distance quartiles of seeded random genomes (U(−1, 1), continuous mode — reset mode on a pyramid or a randomised world, which need it: the GA's generation 0 of seed `seed` for `scope` and for `raw`, pooled), paired: each of the setting's trials starts from the state the reference's trial started from | 5% |
//! | each evolved genome | mean distance of 3 reset-mode trials of a `best.json` (by default the reproduction's `docs/results/best-scope.json` and `best-raw.json`, built in) | 10% |
//!
//! Why paired: in continuous mode each trial starts where the last one left the robot, so two
//! physics steps soon walk different trajectories and their 200 distances are in effect two
//! independent samples, whose quartiles differ by 5–10% from sampling alone (measured: a 4 ms
//! step against the 2 ms reference, unpaired, failed q25 and q75). Starting each of the
//! setting's trials from the reference's start state keeps the continuous-mode distribution of
//! start states and leaves only the physics of the 15 s trial to differ.
//!
//! The reference gait must also have no fault and no tip-over in either setting. Faults and
//! tip-overs of every part and the CPU time per trial are reported. The relative difference is
//! `(setting − reference) / reference`.
//!
//! With [`CheckOptions::calibration`] the setting's initial-population quantiles (q10, q25,
//! median, q75, q90 and the mean over the GA's generation 0, 100 genomes per seed, for scope and
//! raw, as `scope evolve` runs them) are compared with the authors' released initial populations
//! ([`AUTHORS_GEN0`], SCOPE-reference.md §9), within ±15%, on two samples:
//! - the **selection sample**, seeds `seed + 1 ..= seed + calibration_seeds` (800 evaluations by
//!   default): the seeds on which the default physics (kv) was chosen, so optimistic for it, shown
//!   for the record;
//! - the **held-out sample**, seeds [`CheckOptions::held_out_seeds`] (201–215 by default: 3000
//!   evaluations), never used to choose anything: the one the pass/fail is on.
//!
//! Each quantile carries a 95% percentile-bootstrap interval (2000 resamples of the trials,
//! a fixed seed), so the sampling error of a calibration is stated with it.
//!
//! Every part runs on its own simulator, so the numbers do not depend on how many threads run
//! them.

use std::collections::BTreeMap;

use scope_evo::SteadyStateGa;
use scope_sim::{ConstantGait, Controller, SimConfig, SimSnapshot, Simulator, TrialMode};
use serde::Serialize;

use crate::config::{Config, ConfigError, Method};
use crate::evolve::BestGenome;
use crate::policy::Policy;

/// The evolved genomes of the reproduction (docs/results/), built in so that the check runs
/// from any directory.
pub const BUILTIN_GENOMES: [(&str, &str); 2] = [
    (
        "best-scope",
        include_str!("../../../docs/results/best-scope.json"),
    ),
    (
        "best-raw",
        include_str!("../../../docs/results/best-raw.json"),
    ),
];

/// The authors' initial populations (115 500 evaluations of U(−1, 1) genomes, continuous mode,
/// both methods pooled; SCOPE-reference.md §9): q10, q25, median, q75, q90 in metres.
pub const AUTHORS_GEN0: [(&str, f64); 5] = [
    ("q10", 0.134),
    ("q25", 0.289),
    ("median", 0.573),
    ("q75", 1.025),
    ("q90", 1.686),
];

/// The mean of the authors' initial populations (m), SCOPE-reference.md §9.
pub const AUTHORS_MEAN_GEN0: f64 = 0.777;

/// Options of a check.
#[derive(Clone, Debug)]
pub struct CheckOptions {
    /// The reference physics step (s): 0.002.
    pub reference_dt_s: f64,
    /// Random genomes per method (scope and raw): 1000 (2000 in all; see the CLI for why).
    pub genomes_per_method: usize,
    /// Seed of the random genomes (the GA's initial population of this seed).
    pub seed: u64,
    /// Evolved genomes to replay, by name.
    pub genomes: Vec<(String, BestGenome)>,
    /// Tolerance of the gait, height and quartile metrics (relative): 0.05.
    pub tolerance: f64,
    /// Tolerance of the evolved genomes (relative): 0.10 (they saturate their clamps).
    pub genome_tolerance: f64,
    /// Also compare the initial-population quantiles with the authors' ([`AUTHORS_GEN0`]).
    pub calibration: bool,
    /// Seeds (runs × 100 genomes × 2 methods) of the selection sample: 4, i.e. 800 evaluations.
    pub calibration_seeds: usize,
    /// Seeds of the held-out calibration sample (100 genomes × 2 methods each): 201–215, i.e.
    /// 3000 evaluations. Must not overlap `seed ..= seed + calibration_seeds`.
    pub held_out_seeds: Vec<u64>,
    /// Tolerance of the calibration (relative): 0.15.
    pub calibration_tolerance: f64,
    /// Worker threads.
    pub jobs: usize,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            reference_dt_s: 0.002,
            genomes_per_method: 1000,
            seed: 1,
            genomes: Vec::new(),
            tolerance: 0.05,
            genome_tolerance: 0.10,
            calibration: false,
            calibration_seeds: 4,
            held_out_seeds: (201..=215).collect(),
            calibration_tolerance: 0.15,
            jobs: 1,
        }
    }
}

impl CheckOptions {
    /// The reproduction's two evolved genomes ([`BUILTIN_GENOMES`]).
    pub fn builtin_genomes() -> Result<Vec<(String, BestGenome)>, CheckError> {
        BUILTIN_GENOMES
            .iter()
            .map(|(name, text)| {
                serde_json::from_str(text)
                    .map(|g| (name.to_string(), g))
                    .map_err(|e| CheckError::Genome(format!("built-in {name}: {e}")))
            })
            .collect()
    }
}

/// Why a check could not run (a failing metric is not an error: see [`CheckReport::pass`]).
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    /// The setting or an option is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The simulator could not be built (unknown model, broken convention, bad dt).
    #[error("{0}")]
    Sim(String),
    /// A genome cannot be replayed on this robot.
    #[error("{0}")]
    Genome(String),
}

/// Distance quantiles of a set of trials (linear interpolation, numpy's default).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Quantiles {
    /// Trials.
    pub n: usize,
    /// 10th percentile (m).
    pub q10: f64,
    /// 25th percentile (m).
    pub q25: f64,
    /// Median (m).
    pub median: f64,
    /// 75th percentile (m).
    pub q75: f64,
    /// 90th percentile (m).
    pub q90: f64,
    /// Mean (m).
    pub mean: f64,
    /// Trials that ended in a fault (scored 0).
    pub faults: usize,
    /// Trials in which the body tipped over.
    pub tipped_over: usize,
    /// 95% percentile-bootstrap intervals of q10, q25, median, q75, q90 and the mean, in that
    /// order (for the calibration samples; see [`Quantiles::with_cis`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ci95: Option<[[f64; 2]; 6]>,
    /// The distances, in trial order (pairs the setting's with the reference's).
    #[serde(skip)]
    pub distances: Vec<f64>,
}

impl Quantiles {
    fn of(dist: &[f64], faults: usize, tipped_over: usize) -> Quantiles {
        let q = |p: f64| crate::stats::quantile(dist, p).unwrap_or(f64::NAN);
        Quantiles {
            n: dist.len(),
            q10: q(0.10),
            q25: q(0.25),
            median: q(0.50),
            q75: q(0.75),
            q90: q(0.90),
            mean: dist.iter().sum::<f64>() / dist.len().max(1) as f64,
            faults,
            tipped_over,
            ci95: None,
            distances: dist.to_vec(),
        }
    }

    /// The same, with the 95% percentile-bootstrap interval of each statistic: 2000 resamples of
    /// the trials with replacement (seeded, so the intervals repeat), the 2.5% and 97.5%
    /// quantiles of each statistic over the resamples.
    pub fn with_cis(mut self) -> Quantiles {
        use rand::{Rng, SeedableRng};
        let d = &self.distances;
        if d.len() < 2 {
            return self;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed);
        let mut stats: [Vec<f64>; 6] = Default::default();
        let mut r = vec![0.0; d.len()];
        for _ in 0..2000 {
            for x in r.iter_mut() {
                *x = d[rng.random_range(0..d.len())];
            }
            // One sort per resample for all five quantiles.
            r.sort_by(f64::total_cmp);
            for (k, p) in [0.10, 0.25, 0.50, 0.75, 0.90].into_iter().enumerate() {
                stats[k].push(crate::stats::quantile_sorted(&r, p));
            }
            stats[5].push(r.iter().sum::<f64>() / r.len() as f64);
        }
        let ci = |v: &[f64]| {
            [
                crate::stats::quantile(v, 0.025).unwrap_or(f64::NAN),
                crate::stats::quantile(v, 0.975).unwrap_or(f64::NAN),
            ]
        };
        self.ci95 = Some(std::array::from_fn(|k| ci(&stats[k])));
        self
    }

    /// The named statistic (`q10`, `q25`, `median`, `q75`, `q90`, `mean`).
    pub fn get(&self, name: &str) -> f64 {
        match name {
            "q10" => self.q10,
            "q25" => self.q25,
            "median" => self.median,
            "q75" => self.q75,
            "mean" => self.mean,
            _ => self.q90,
        }
    }

    /// The bootstrap interval of the named statistic, if computed.
    pub fn ci(&self, name: &str) -> Option<[f64; 2]> {
        let k = ["q10", "q25", "median", "q75", "q90", "mean"]
            .iter()
            .position(|n| *n == name)?;
        self.ci95.map(|c| c[k])
    }
}

/// A set of trials of one controller.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialsStats {
    /// What ran.
    pub name: String,
    /// Trials.
    pub trials: usize,
    /// Mean distance (m).
    pub distance_m: f64,
    /// Trials that ended in a fault.
    pub faults: usize,
    /// Trials in which the body tipped over.
    pub tipped_over: usize,
}

/// Everything measured for one physics setting.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Measurement {
    /// The physics step used (s).
    pub physics_dt_s: f64,
    /// Physics steps per control step.
    pub substeps: usize,
    /// The model's reference gait (reset mode, 3 trials), if the model has one.
    pub gait: Option<TrialsStats>,
    /// Body height held in the keyframe pose (m).
    pub standing_height_m: f64,
    /// Body height at the end of a stand-gait trial (m).
    pub stand_gait_height_m: f64,
    /// Feet touching the ground at the end of the stand-gait trial, and the legs.
    pub stand_gait_feet_down: [usize; 2],
    /// The random genomes.
    pub random: Quantiles,
    /// The evolved genomes (reset mode, 3 trials each).
    pub genomes: Vec<TrialsStats>,
    /// The calibration's selection sample (the seeds kv was chosen on), if asked for.
    pub calibration: Option<Quantiles>,
    /// The calibration's held-out sample ([`CheckOptions::held_out_seeds`]), if asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibration_held_out: Option<Quantiles>,
    /// Trials run in all.
    pub trials: usize,
    /// CPU seconds per trial, over every trial of the suite (the standing hold excluded).
    pub cpu_ms_per_trial: f64,
}

/// One compared number.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metric {
    /// What it is.
    pub name: String,
    /// The setting's value.
    pub value: f64,
    /// The reference's value (the authors' for calibration metrics).
    pub reference: f64,
    /// `(value − reference) / reference`.
    pub rel_diff: f64,
    /// The allowed |rel_diff|.
    pub tolerance: f64,
    /// Whether |rel_diff| ≤ tolerance (and, for the gait, no fault or tip-over).
    pub pass: bool,
    /// For the random-genome quartiles: the 95% paired-bootstrap interval of `rel_diff`
    /// (genomes resampled with their pairs), which shows how much of the difference is sampling.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ci95: Option<[f64; 2]>,
}

/// The 95% percentile-bootstrap interval of `Q_p(a) / Q_p(b) − 1` for paired samples (the same
/// resampled indices for both), 2000 resamples, a fixed seed.
fn paired_quantile_ci(a: &[f64], b: &[f64], p: f64) -> Option<[f64; 2]> {
    use rand::{Rng, SeedableRng};
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed);
    let (mut ra, mut rb) = (vec![0.0; a.len()], vec![0.0; b.len()]);
    let mut ratios = Vec::with_capacity(2000);
    for _ in 0..2000 {
        for k in 0..a.len() {
            let i = rng.random_range(0..a.len());
            ra[k] = a[i];
            rb[k] = b[i];
        }
        let (qa, qb) = (
            crate::stats::quantile(&ra, p).ok()?,
            crate::stats::quantile(&rb, p).ok()?,
        );
        if qb != 0.0 {
            ratios.push(qa / qb - 1.0);
        }
    }
    Some([
        crate::stats::quantile(&ratios, 0.025).ok()?,
        crate::stats::quantile(&ratios, 0.975).ok()?,
    ])
}

/// The result of a check: both measurements, the compared metrics and the verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckReport {
    /// The robot (`mantis` when built in by default).
    pub model: String,
    /// The setting under test.
    pub setting: Measurement,
    /// The same setting at the reference physics step.
    pub reference: Measurement,
    /// Every compared number.
    pub metrics: Vec<Metric>,
    /// Whether every metric passed.
    pub pass: bool,
    /// `reference.cpu_ms_per_trial / setting.cpu_ms_per_trial`.
    pub speedup_vs_reference: f64,
}

/// The model's reference gait (its first `scope_gait_*`: the tripod for the Mantis).
fn reference_gait(sim: &SimConfig) -> Option<(String, ConstantGait)> {
    let robot = scope_sim::RobotLayout::load(sim).ok()?;
    robot.reference_gait().map(|(n, g)| (n.to_string(), g))
}

fn sim_err(e: impl std::fmt::Display) -> CheckError {
    CheckError::Sim(e.to_string())
}

/// CPU time of the calling thread, from the scheduler (robust to other load on the machine).
fn thread_cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

/// What one part of the suite produced.
enum Part {
    Gait(TrialsStats),
    Stand(f64),
    StandGait(f64, [usize; 2]),
    Population(Method, u64, Vec<Trial>, Starts),
    Genome(usize, TrialsStats),
}

struct PartResult {
    part: Part,
    trials: usize,
    cpu_s: f64,
}

/// The setting in reset mode for the check's isolated trials (the gaits, standing, the stand
/// gait; `SimConfig::set_mode`: their window is the trial's own, the continuous-mode
/// populations keep a hand-over window).
fn isolated(sim_cfg: &SimConfig) -> SimConfig {
    let mut cfg = sim_cfg.clone();
    cfg.set_mode(TrialMode::Reset);
    cfg
}

/// Runs `trials` reset-mode trials of `ctrl`.
fn reset_trials(
    sim_cfg: &SimConfig,
    name: &str,
    ctrl: &mut dyn Controller,
    trials: usize,
) -> Result<TrialsStats, CheckError> {
    let cfg = isolated(sim_cfg);
    let mut sim = Simulator::new(&cfg).map_err(sim_err)?;
    let mut dist = 0.0;
    let (mut faults, mut tipped) = (0, 0);
    for _ in 0..trials {
        let r = sim.run_trial(ctrl);
        dist += if r.fault.is_some() { 0.0 } else { r.distance_m };
        faults += usize::from(r.fault.is_some());
        tipped += usize::from(r.tipped_over);
    }
    Ok(TrialsStats {
        name: name.into(),
        trials,
        distance_m: dist / trials as f64,
        faults,
        tipped_over: tipped,
    })
}

/// The start state of every trial of a population, recorded by the reference.
pub type Starts = Vec<SimSnapshot>;

/// One random-genome trial: distance (0 after a fault), faulted, tipped over.
type Trial = (f64, bool, bool);

/// The GA's generation 0 of `seed` for `method`, evaluated in continuous mode: (distance,
/// fault, tipped over) per genome, and the state each trial started from. With `starts`, trial
/// `i` starts from `starts[i]` (the reference's state: paired trials) instead of where trial
/// `i − 1` left the robot.
fn population(
    base: &Config,
    method: Method,
    seed: u64,
    size: usize,
    starts: Option<&Starts>,
) -> Result<(Vec<Trial>, Starts), CheckError> {
    let mut cfg = base.clone();
    cfg.run.method = method;
    cfg.run.seed = seed;
    // Continuous mode, the GA's; a world that needs reset mode (a pyramid, a randomised world)
    // keeps it, and the pairing is then moot (every trial starts from the keyframe).
    if !(cfg.sim.terrain.is_pyramid() || cfg.sim.randomize.is_some()) {
        cfg.sim.mode = TrialMode::Continuous;
    }
    cfg.ga.population = size.max(scope_evo::MIN_TOURNAMENT);
    cfg.ga.tournament = cfg.ga.tournament.min(cfg.ga.population);
    let mut sim = Simulator::new(&cfg.sim).map_err(sim_err)?;
    let mut policy = Policy::new(&cfg, sim.robot())?;
    let mut ga = SteadyStateGa::new(cfg.ga.clone(), policy.genome_len(), seed)
        .map_err(|e| CheckError::Sim(e.to_string()))?;
    let batch = ga.ask().map_err(|e| CheckError::Sim(e.to_string()))?;
    let mut out = Vec::with_capacity(size);
    let mut recorded = Vec::new();
    for (i, g) in batch.genomes.iter().take(size).enumerate() {
        policy.set_genome(g)?;
        match starts.and_then(|s| s.get(i)) {
            Some(snap) => sim.transplant(snap).map_err(sim_err)?,
            None => recorded.push(sim.snapshot()),
        }
        let r = sim.run_trial(&mut policy);
        let d = if r.fault.is_some() || !r.distance_m.is_finite() {
            0.0
        } else {
            r.distance_m
        };
        out.push((d, r.fault.is_some(), r.tipped_over));
    }
    Ok((out, recorded))
}

/// One reset-mode trial of the stand gait (every joint to the middle of its control range):
/// the body height at the end and the feet on the ground.
fn stand_gait(sim_cfg: &SimConfig) -> Result<(f64, [usize; 2]), CheckError> {
    let cfg = isolated(sim_cfg);
    let mut sim = Simulator::new(&cfg).map_err(sim_err)?;
    let mut stand = sim.robot().stand_gait();
    let mut trace = Vec::new();
    let r = sim.run_trial_traced(&mut stand, &mut trace);
    if let Some(f) = r.fault {
        return Err(CheckError::Sim(format!("the stand gait faulted: {f}")));
    }
    let last = trace
        .last()
        .ok_or_else(|| CheckError::Sim("the stand gait ran no step".into()))?;
    let down = last.contact.iter().filter(|&&c| c).count();
    Ok((last.body_pos[2], [down, last.contact.len()]))
}

/// Holds the keyframe for 5 s (reset mode) and returns the mean body height of the last second.
fn standing_height(sim_cfg: &SimConfig) -> Result<f64, CheckError> {
    let cfg = isolated(sim_cfg);
    let mut sim = Simulator::new(&cfg).map_err(sim_err)?;
    let steps_1s = (1.0 / cfg.control_dt_s).round() as usize;
    if let Some(f) = sim.hold(4 * steps_1s) {
        return Err(CheckError::Sim(format!(
            "standing in the keyframe pose faulted: {f}"
        )));
    }
    let mut sum = 0.0;
    for _ in 0..steps_1s {
        if let Some(f) = sim.hold(1) {
            return Err(CheckError::Sim(format!(
                "standing in the keyframe pose faulted: {f}"
            )));
        }
        sum += sim.body_pose().0[2];
    }
    Ok(sum / steps_1s as f64)
}

/// One part of the suite.
enum Task {
    Gait,
    Stand,
    StandGait,
    Population(Method, u64),
    Genome(usize),
}

/// The calibration's selection seeds: `seed + 1 ..= seed + calibration_seeds`.
fn selection_seeds(opts: &CheckOptions) -> Vec<u64> {
    (1..=opts.calibration_seeds as u64)
        .map(|k| opts.seed.wrapping_add(k))
        .collect()
}

/// The parts of a check of `opts`, in the order their results are reported.
fn tasks_of(opts: &CheckOptions, selection: &[u64]) -> Result<Vec<Task>, CheckError> {
    let mut tasks = vec![Task::Gait, Task::Stand, Task::StandGait];
    for m in [Method::Scope, Method::Raw] {
        tasks.push(Task::Population(m, opts.seed));
    }
    if opts.calibration {
        if let Some(s) = opts
            .held_out_seeds
            .iter()
            .find(|s| **s == opts.seed || selection.contains(s))
        {
            return Err(CheckError::Sim(format!(
                "calibration seeds: held-out seed {s} is one of the selection seeds {}..={} (or the check's own seed): a held-out sample must not share them",
                opts.seed,
                opts.seed.wrapping_add(opts.calibration_seeds as u64)
            )));
        }
        for &s in selection.iter().chain(&opts.held_out_seeds) {
            for m in [Method::Scope, Method::Raw] {
                tasks.push(Task::Population(m, s));
            }
        }
    }
    tasks.extend((0..opts.genomes.len()).map(Task::Genome));
    Ok(tasks)
}

/// Runs one part on its own simulators, timing its CPU.
fn run_part(
    cfg: &Config,
    opts: &CheckOptions,
    starts: Option<&BTreeMap<&'static str, Starts>>,
    t: &Task,
) -> Result<PartResult, CheckError> {
    let c0 = thread_cpu_s();
    let (part, trials) = match t {
        Task::Gait => match reference_gait(&cfg.sim) {
            Some((name, mut g)) => (Part::Gait(reset_trials(&cfg.sim, &name, &mut g, 3)?), 3),
            None => (Part::Stand(f64::NAN), 0),
        },
        Task::Stand => (Part::Stand(standing_height(&cfg.sim)?), 0),
        Task::StandGait => {
            let (h, feet) = stand_gait(&cfg.sim)?;
            (Part::StandGait(h, feet), 1)
        }
        Task::Population(m, s) => {
            let size = if *s == opts.seed {
                opts.genomes_per_method
            } else {
                100
            };
            let paired = starts
                .filter(|_| *s == opts.seed)
                .and_then(|st| st.get(m.name()));
            let (p, rec) = population(cfg, *m, *s, size, paired)?;
            let n = p.len();
            (Part::Population(*m, *s, p, rec), n)
        }
        Task::Genome(k) => {
            let (name, g) = &opts.genomes[*k];
            let mut gcfg = g.config.clone();
            gcfg.sim = cfg.sim.clone();
            let genome = BestGenome {
                config: gcfg,
                ..g.clone()
            };
            let mut policy = genome
                .policy()
                .map_err(|e| CheckError::Genome(format!("{name}: {e}")))?;
            // A genome evolved for another robot cannot drive this one.
            (
                Part::Genome(*k, reset_trials(&cfg.sim, name, &mut policy, 3)?),
                3,
            )
        }
    };
    let cpu_s = if matches!(t, Task::Stand) {
        0.0
    } else {
        thread_cpu_s() - c0
    };
    Ok(PartResult {
        part,
        trials,
        cpu_s,
    })
}

/// Measures the suite for the physics of `cfg` (its `[sim]` table), `jobs` parts at a time.
///
/// Without `starts`, the random genomes run as the GA's generation 0 runs them (each trial
/// starts where the last one left the robot), and the start state of every trial of the main
/// population (seed `opts.seed`) is returned; with `starts` (another measurement's), each of
/// those trials starts from that state instead, so the two measurements are paired.
pub fn measure(
    cfg: &Config,
    opts: &CheckOptions,
    starts: Option<&BTreeMap<&'static str, Starts>>,
) -> Result<(Measurement, BTreeMap<&'static str, Starts>), CheckError> {
    cfg.sim.validate().map_err(sim_err)?;
    // Fail early, on one line, if the model cannot load at all.
    Simulator::new(&cfg.sim).map_err(sim_err)?;
    let selection = selection_seeds(opts);
    let tasks = tasks_of(opts, &selection)?;
    // Every part on its own simulator: the results do not depend on `jobs`.
    let results = scope_run::pool::map(opts.jobs, &tasks, |_, t| run_part(cfg, opts, starts, t));
    let mut gait = None;
    let mut stand = f64::NAN;
    let mut stand_gait_h = (f64::NAN, [0, 0]);
    let mut main_pop = Vec::new();
    let mut calib_pop = Vec::new();
    let mut held_out_pop = Vec::new();
    let mut genomes = vec![None; opts.genomes.len()];
    let mut recorded = BTreeMap::new();
    let (mut trials, mut cpu_s) = (0, 0.0);
    for r in results {
        let r = r?;
        trials += r.trials;
        cpu_s += r.cpu_s;
        match r.part {
            Part::Gait(g) => gait = Some(g),
            Part::StandGait(h, feet) => stand_gait_h = (h, feet),
            Part::Stand(h) => {
                if !h.is_nan() {
                    stand = h;
                }
            }
            Part::Population(m, s, p, rec) => {
                if s == opts.seed {
                    main_pop.extend(p.iter().copied());
                    if !rec.is_empty() {
                        recorded.insert(m.name(), rec);
                    }
                }
                // The calibration is about the setting's own continuous runs, never paired.
                if selection.contains(&s) {
                    calib_pop.extend(p);
                } else if s != opts.seed {
                    held_out_pop.extend(p);
                }
            }
            Part::Genome(k, g) => genomes[k] = Some(g),
        }
    }
    let quant = |p: &[Trial]| {
        let d: Vec<f64> = p.iter().map(|x| x.0).collect();
        Quantiles::of(
            &d,
            p.iter().filter(|x| x.1).count(),
            p.iter().filter(|x| x.2).count(),
        )
    };
    let m = Measurement {
        physics_dt_s: cfg.sim.effective_physics_dt_s(),
        substeps: cfg.sim.substeps(),
        gait,
        standing_height_m: stand,
        stand_gait_height_m: stand_gait_h.0,
        stand_gait_feet_down: stand_gait_h.1,
        random: quant(&main_pop),
        genomes: genomes.into_iter().flatten().collect(),
        calibration: opts.calibration.then(|| quant(&calib_pop).with_cis()),
        calibration_held_out: opts.calibration.then(|| quant(&held_out_pop).with_cis()),
        trials,
        cpu_ms_per_trial: if trials > 0 {
            1e3 * cpu_s / trials as f64
        } else {
            0.0
        },
    };
    Ok((m, recorded))
}

fn metric(name: &str, value: f64, reference: f64, tolerance: f64, extra_ok: bool) -> Metric {
    let rel_diff = if reference != 0.0 {
        (value - reference) / reference
    } else if value == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    Metric {
        name: name.into(),
        value,
        reference,
        rel_diff,
        tolerance,
        pass: extra_ok && rel_diff.abs() <= tolerance,
        ci95: None,
    }
}

/// Compares two measurements (and the setting's calibration with the authors').
pub fn compare(
    model: &str,
    setting: Measurement,
    reference: Measurement,
    opts: &CheckOptions,
) -> CheckReport {
    let tol = opts.tolerance;
    let mut metrics = Vec::new();
    if let (Some(a), Some(b)) = (&setting.gait, &reference.gait) {
        let clean = a.faults + a.tipped_over + b.faults + b.tipped_over == 0;
        metrics.push(metric(
            &format!("{} distance (m)", a.name),
            a.distance_m,
            b.distance_m,
            tol,
            clean,
        ));
    }
    metrics.push(metric(
        "standing height (m)",
        setting.standing_height_m,
        reference.standing_height_m,
        tol,
        true,
    ));
    // The setting must end with as many feet down as the reference: all of them on flat
    // ground (a stalled slow move leaves feet in the air), fewer where a foot may rightly hang
    // (a missing leg, a dip of rough ground).
    let feet_ok = setting.stand_gait_feet_down == reference.stand_gait_feet_down;
    metrics.push(metric(
        "stand gait height at 15 s (m)",
        setting.stand_gait_height_m,
        reference.stand_gait_height_m,
        tol,
        feet_ok,
    ));
    for (q, p) in [("q25", 0.25), ("median", 0.5), ("q75", 0.75)] {
        let mut m = metric(
            &format!("random genomes {q} (m)"),
            setting.random.get(q),
            reference.random.get(q),
            tol,
            true,
        );
        m.ci95 = paired_quantile_ci(&setting.random.distances, &reference.random.distances, p);
        metrics.push(m);
    }
    for (a, b) in setting.genomes.iter().zip(&reference.genomes) {
        metrics.push(metric(
            &format!("{} distance (m)", a.name),
            a.distance_m,
            b.distance_m,
            opts.genome_tolerance,
            true,
        ));
    }
    // The verdict is on the held-out sample; the selection sample is reported beside it.
    if let Some(c) = setting
        .calibration_held_out
        .as_ref()
        .or(setting.calibration.as_ref())
    {
        for (q, authors) in AUTHORS_GEN0 {
            let mut m = metric(
                &format!("held-out generation 0 {q} vs the authors' (m)"),
                c.get(q),
                authors,
                opts.calibration_tolerance,
                true,
            );
            m.ci95 = c
                .ci(q)
                .map(|[lo, hi]| [lo / authors - 1.0, hi / authors - 1.0]);
            metrics.push(m);
        }
    }
    let pass = metrics.iter().all(|m| m.pass);
    let speedup_vs_reference = if setting.cpu_ms_per_trial > 0.0 {
        reference.cpu_ms_per_trial / setting.cpu_ms_per_trial
    } else {
        0.0
    };
    CheckReport {
        model: model.into(),
        setting,
        reference,
        metrics,
        pass,
        speedup_vs_reference,
    }
}

/// Measures the setting of `cfg` and the same setting at `opts.reference_dt_s`, and compares
/// them.
pub fn check(cfg: &Config, opts: &CheckOptions) -> Result<CheckReport, CheckError> {
    // A bad seed choice is refused before the reference runs.
    tasks_of(opts, &selection_seeds(opts))?;
    let mut reference = cfg.clone();
    reference.sim.physics_dt_s = opts.reference_dt_s;
    reference
        .sim
        .validate()
        .map_err(|e| CheckError::Sim(format!("--reference-dt {}: {e}", opts.reference_dt_s)))?;
    // The reference runs first and records where each random-genome trial started; the setting
    // then runs every such trial from the same state (paired trials).
    let ref_opts = CheckOptions {
        calibration: false,
        ..opts.clone()
    };
    let (b, starts) = measure(&reference, &ref_opts, None)?;
    let (a, _) = measure(cfg, opts, Some(&starts))?;
    let model = cfg
        .sim
        .model
        .as_ref()
        .map_or("mantis".to_string(), |p| p.display().to_string());
    Ok(compare(&model, a, b, opts))
}

/// The report as a plain-text table.
pub fn render_table(r: &CheckReport) -> String {
    let mut s = format!(
        "physics check: {} at {} ms ({} substep{} per control step) vs a {} ms reference\n\n",
        r.model,
        fmt_ms(r.setting.physics_dt_s),
        r.setting.substeps,
        if r.setting.substeps == 1 { "" } else { "s" },
        fmt_ms(r.reference.physics_dt_s),
    );
    s.push_str(&format!(
        "{:<42} {:>9} {:>9} {:>7} {:>5}  {:<6} {}\n",
        "metric", "setting", "reference", "diff", "tol", "result", "95% CI of diff (paired)"
    ));
    for m in &r.metrics {
        let ci = m.ci95.map_or(String::new(), |[lo, hi]| {
            format!("[{:+.1}%, {:+.1}%]", 100.0 * lo, 100.0 * hi)
        });
        s.push_str(&format!(
            "{:<42} {:>9.4} {:>9.4} {:>+6.1}% {:>4.0}%  {:<6} {}\n",
            m.name,
            m.value,
            m.reference,
            100.0 * m.rel_diff,
            100.0 * m.tolerance,
            if m.pass { "ok" } else { "FAIL" },
            ci
        ));
    }
    let faults = |m: &Measurement| {
        let g = m
            .gait
            .as_ref()
            .map_or((0, 0), |g| (g.faults, g.tipped_over));
        let e: (usize, usize) = m
            .genomes
            .iter()
            .fold((0, 0), |a, g| (a.0 + g.faults, a.1 + g.tipped_over));
        format!(
            "gait {}/{}, random genomes {}/{} of {}, evolved genomes {}/{}; stand gait: {} of {} feet down",
            g.0,
            g.1,
            m.random.faults,
            m.random.tipped_over,
            m.random.n,
            e.0,
            e.1,
            m.stand_gait_feet_down[0],
            m.stand_gait_feet_down[1]
        )
    };
    s.push_str(&format!(
        "\nfaults/tip-overs: setting: {}\n                  reference: {}\n",
        faults(&r.setting),
        faults(&r.reference)
    ));
    s.push_str(&format!(
        "CPU time per 15 s trial: setting {:.2} ms, reference {:.2} ms ({:.1}x)\n",
        r.setting.cpu_ms_per_trial, r.reference.cpu_ms_per_trial, r.speedup_vs_reference
    ));
    if r.setting.calibration.is_some() {
        s.push_str(&render_calibration(r));
    }
    s.push_str(if r.pass {
        "\nresult: PASS\n"
    } else {
        "\nresult: FAIL\n"
    });
    s
}

fn fmt_ms(s: f64) -> String {
    let ms = s * 1e3;
    if (ms - ms.round()).abs() < 1e-9 {
        format!("{}", ms.round())
    } else {
        format!("{ms:.3}")
    }
}

/// The calibration table: the authors' generation 0, the selection sample and the held-out
/// sample, each statistic with its bootstrap interval and its ratio to the authors'.
pub fn render_calibration(r: &CheckReport) -> String {
    const STATS: [&str; 6] = ["q10", "q25", "median", "q75", "q90", "mean"];
    let mut s = format!(
        "\n{:<34} {}\n",
        "generation 0 (m)",
        STATS.map(|q| format!("{q:>21}")).join("")
    );
    let authors = |q: &str| {
        AUTHORS_GEN0
            .iter()
            .find(|(n, _)| *n == q)
            .map_or(AUTHORS_MEAN_GEN0, |(_, v)| *v)
    };
    s.push_str(&format!(
        "{:<34} {}\n",
        "authors (115 500 evaluations)",
        STATS.map(|q| format!("{:>21.3}", authors(q))).join("")
    ));
    let samples = [
        ("selection", r.setting.calibration.as_ref()),
        ("held-out", r.setting.calibration_held_out.as_ref()),
    ];
    for (name, c) in samples {
        let Some(c) = c else { continue };
        let label = format!("{name} ({} evaluations)", c.n);
        let cells = STATS.map(|q| match c.ci(q) {
            Some([lo, hi]) => format!("{:>7.3} [{lo:.3}, {hi:.3}]", c.get(q)),
            None => format!("{:>21.3}", c.get(q)),
        });
        s.push_str(&format!("{label:<34} {}\n", cells.join("")));
        let ratios = STATS.map(|q| format!("{:>+20.1}%", 100.0 * (c.get(q) / authors(q) - 1.0)));
        s.push_str(&format!(
            "{:<34} {}\n",
            "  vs the authors'",
            ratios.join("")
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::Quantiles;

    #[test]
    fn bootstrap_intervals_bracket_each_statistic_and_repeat() {
        // A skewed sample, like trial distances.
        let d: Vec<f64> = (1..=3000)
            .map(|i| (i as f64 / 3000.0).powi(3) * 4.0)
            .collect();
        let q = Quantiles::of(&d, 0, 0).with_cis();
        for name in ["q10", "q25", "median", "q75", "q90", "mean"] {
            let [lo, hi] = q.ci(name).unwrap();
            let v = q.get(name);
            assert!(lo < v && v < hi, "{name}: {v} outside [{lo}, {hi}]");
            // The interval of a quantile of n = 3000 spans a few percent of the sample, not all.
            assert!(
                hi - lo < 0.1 * (q.q90 - q.q10),
                "{name}: [{lo}, {hi}] too wide"
            );
        }
        assert_eq!(Quantiles::of(&d, 0, 0).with_cis().ci95, q.ci95);
        // With n = 300 the median's interval is wider than with n = 3000 (√10 by theory).
        let small: Vec<f64> = d.iter().step_by(10).copied().collect();
        let qs = Quantiles::of(&small, 0, 0).with_cis();
        let width = |q: &Quantiles| q.ci("median").map(|[l, h]| h - l).unwrap();
        let ratio = width(&qs) / width(&q);
        assert!((2.0..5.0).contains(&ratio), "width ratio {ratio}");
    }
}
