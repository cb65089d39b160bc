//! `scope._scope`: the Python extension module of scope (PyO3, abi3 for CPython ≥ 3.9).
//!
//! A thin layer over the run engine ([`scope_run`]): configs ([`Config`]), the DCT block
//! ([`compress`]), batched evaluation on Rust threads with the GIL released ([`Evaluator`]),
//! one robot ([`Simulator`]) and the CLI's run loop ([`evolve`]). The Python package
//! (`python/scope/`) re-exports these with docstrings and adds what is plain Python (reading
//! run trees into pyarrow, the examples). Errors a user can cause are `ValueError` (a bad value,
//! naming the field) or `TypeError` (a wrong type or dtype), never a crash.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use scope_run::config::{Config as RunConfig, merge_tables};
use scope_run::evolve::{self, Outcome, RunOptions};
use scope_run::{Eval, RunSetup};

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(python_advice(&e.to_string()))
}

/// The run engine's messages advise the command line's flags ("use --force to overwrite it");
/// a Python caller passes arguments instead, so those words are said as Python.
fn python_advice(msg: &str) -> String {
    [
        ("use --force", "pass force=True"),
        ("use --resume", "pass resume=True"),
        ("with --resume", "with resume=True"),
        ("--force", "force=True"),
        ("--resume", "resume=True"),
        ("pass a file with --config", "use Config.from_toml(path)"),
    ]
    .iter()
    .fold(msg.to_string(), |m, (cli, py)| m.replace(cli, py))
}

/// A config made in Python, validated, and its `sim.model` checked now rather than when a
/// simulator first loads it: a typo (`mantsi`) is neither a built-in model nor a file.
fn checked(inner: RunConfig) -> PyResult<Config> {
    inner.validate().map_err(value_err)?;
    if let Some(p) = &inner.sim.model
        && p.to_str().and_then(scope_sim::builtin_model).is_none()
        && !p.is_file()
    {
        return Err(value_err(format!(
            "sim.model = {:?}: neither a built-in model ({}) nor a file",
            p.display().to_string(),
            scope_sim::builtin_model_names()
        )));
    }
    Ok(Config { inner })
}

/// A resolved, validated scope configuration (the CLI's `config.toml`).
#[pyclass(module = "scope._scope", frozen, from_py_object)]
#[derive(Clone)]
struct Config {
    inner: RunConfig,
}

impl Config {
    fn setup(&self) -> PyResult<RunSetup> {
        RunSetup::resolve(&self.inner).map_err(value_err)
    }
}

#[pymethods]
impl Config {
    /// A built-in preset: `paper`, `quick`, `physics-16ms` or `release`.
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Config> {
        checked(RunConfig::preset(name).map_err(value_err)?)
    }

    /// A config file (TOML), over the defaults.
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Config> {
        checked(RunConfig::from_file(&path).map_err(value_err)?)
    }

    /// A config from TOML text.
    #[staticmethod]
    fn from_toml_str(text: &str) -> PyResult<Config> {
        checked(RunConfig::from_toml(text, "<string>").map_err(value_err)?)
    }

    /// This config with `overrides` (a JSON object of the config's tables, e.g.
    /// `{"run": {"method": "raw"}}`) merged in; the result is validated.
    fn with_overrides_json(&self, overrides: &str) -> PyResult<Config> {
        let over: toml::Table =
            serde_json::from_str(overrides).map_err(|e| value_err(format!("overrides: {e}")))?;
        let mut t = self.inner.to_table().map_err(value_err)?;
        merge_tables(&mut t, &over);
        checked(RunConfig::from_table(t, "overrides").map_err(value_err)?)
    }

    /// Genes of the policy this config evolves.
    #[getter]
    fn genome_len(&self) -> PyResult<usize> {
        Ok(self.setup()?.size.genes)
    }

    /// Genes that can change the gait (fewer than `genome_len` for raw `first54`).
    #[getter]
    fn active_genes(&self) -> PyResult<usize> {
        Ok(self.setup()?.size.active_genes)
    }

    /// Policy inputs per control cycle (54 for SCOPE's 6×9 block).
    #[getter]
    fn inputs(&self) -> PyResult<usize> {
        Ok(self.setup()?.size.inputs)
    }

    /// The input kind (`scope`, `raw`, `open-loop`, …).
    #[getter]
    fn method(&self) -> String {
        self.inner.run.method.to_string()
    }

    /// `continuous` (the paper's) or `reset`.
    #[getter]
    fn mode(&self) -> &'static str {
        match self.inner.sim.mode {
            scope_sim::TrialMode::Continuous => "continuous",
            scope_sim::TrialMode::Reset => "reset",
        }
    }

    /// The run seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.run.seed
    }

    /// The config as TOML (what `scope config show` prints; readable by `from_toml`).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// `sha256:` of the config, as run folders record it.
    fn hash(&self) -> String {
        self.inner.hash()
    }

    fn __repr__(&self) -> String {
        format!(
            "Config(method={:?}, mode={:?}, seed={}, hash={:?})",
            self.method(),
            self.mode(),
            self.inner.run.seed,
            &self.inner.hash()[..15]
        )
    }
}

/// `x` (float64, N × M, row-major) → its orthonormal 2D DCT-II's top-left k1 × k2 block,
/// row-major (as scope-dct).
#[pyfunction]
fn compress<'py>(
    py: Python<'py>,
    x: PyReadonlyArray2<'py, f64>,
    k1: usize,
    k2: usize,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (n, m) = (x.shape()[0], x.shape()[1]);
    let data: Vec<f64> = match x.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => x.as_array().iter().copied().collect(),
    };
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(value_err(format!(
            "x[{}, {}] = {} is not finite",
            i / m,
            i % m,
            data[i]
        )));
    }
    let out = py
        .detach(|| {
            let mut plan = scope_dct::Dct2Plan::new(n, m, k1, k2)?;
            let mut out = vec![0.0; k1 * k2];
            plan.process(&data, &mut out)?;
            Ok::<_, scope_dct::DctError>(out)
        })
        .map_err(value_err)?;
    Ok(PyArray1::from_vec(py, out))
}

/// The genomes of a (B, genome_len) float64 array, checked.
fn genomes_of(g: &PyReadonlyArray2<'_, f64>, len: usize) -> PyResult<Vec<Vec<f64>>> {
    let a = g.as_array();
    if a.ncols() != len {
        return Err(value_err(format!(
            "genomes: shape ({}, {}), the config's genome has {len} genes: need (B, {len})",
            a.nrows(),
            a.ncols()
        )));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (i, row) in a.rows().into_iter().enumerate() {
        if let Some(j) = row.iter().position(|v| !v.is_finite()) {
            return Err(value_err(format!(
                "genomes[{i}, {j}] = {} is not finite",
                row[j]
            )));
        }
        out.push(row.to_vec());
    }
    Ok(out)
}

/// The per-trial records as a dict of numpy arrays.
fn details<'py>(py: Python<'py>, evals: &[Eval]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let col = |f: fn(&Eval) -> f64| PyArray1::from_vec(py, evals.iter().map(f).collect());
    d.set_item("distance_m", col(|e| e.fitness))?;
    d.set_item("raw_distance_m", col(|e| e.trial.distance_m))?;
    d.set_item("height_min_m", col(|e| e.trial.height_min_m))?;
    d.set_item("height_max_m", col(|e| e.trial.height_max_m))?;
    d.set_item("dx_m", col(|e| e.trial.displacement_m[0]))?;
    d.set_item("dy_m", col(|e| e.trial.displacement_m[1]))?;
    let b = |f: fn(&Eval) -> bool| PyArray1::from_vec(py, evals.iter().map(f).collect());
    d.set_item("tipped_over", b(|e| e.trial.tipped_over))?;
    d.set_item("fault", b(|e| e.trial.fault.is_some()))?;
    d.set_item("tip_reset", b(|e| e.trial.tip_reset))?;
    let u = |f: fn(&Eval) -> u64| PyArray1::from_vec(py, evals.iter().map(f).collect());
    d.set_item("rate_clamps", u(|e| e.trial.rate_clamps))?;
    d.set_item("limit_clamps", u(|e| e.trial.limit_clamps))?;
    let reasons: Vec<String> = evals
        .iter()
        .map(|e| e.trial.fault.clone().unwrap_or_default())
        .collect();
    d.set_item("fault_reason", reasons)?;
    Ok(d)
}

/// A pool of simulators that evaluates batches of genomes on Rust threads.
#[pyclass(module = "scope._scope")]
struct Evaluator {
    setup: Arc<RunSetup>,
    jobs: usize,
    /// Continuous mode: one evaluator per thread, each carrying its robot from trial to trial.
    pool: Vec<Arc<Mutex<scope_run::Evaluator>>>,
}

#[pymethods]
impl Evaluator {
    #[new]
    #[pyo3(signature = (config, jobs=None, seed=None))]
    fn new(config: &Config, jobs: Option<usize>, seed: Option<u64>) -> PyResult<Evaluator> {
        let mut cfg = config.inner.clone();
        if let Some(s) = seed {
            cfg.run.seed = s;
        }
        if jobs == Some(0) {
            return Err(value_err("jobs = 0: must be at least 1"));
        }
        let setup = Arc::new(RunSetup::resolve(&cfg).map_err(value_err)?);
        let jobs = scope_run::pool::threads(jobs);
        let pool = if cfg.sim.mode == scope_sim::TrialMode::Continuous {
            (0..jobs)
                .map(|_| {
                    scope_run::Evaluator::new(&setup)
                        .map(|e| Arc::new(Mutex::new(e)))
                        .map_err(value_err)
                })
                .collect::<PyResult<_>>()?
        } else {
            Vec::new()
        };
        Ok(Evaluator { setup, jobs, pool })
    }

    /// Genes per genome.
    #[getter]
    fn genome_len(&self) -> usize {
        self.setup.size.genes
    }

    /// Threads.
    #[getter]
    fn jobs(&self) -> usize {
        self.jobs
    }

    /// One trial per genome; see the Python docstring.
    #[pyo3(signature = (genomes, details=false, progress=None, seed=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        genomes: PyReadonlyArray2<'py, f64>,
        details: bool,
        progress: Option<Py<PyAny>>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let g = genomes_of(&genomes, self.setup.size.genes)?;
        let total = g.len();
        let watch = scope_run::Watch::default();
        // A per-call stream seed: reset-mode trials are fresh simulators, so this call's
        // noise is that seed's and the evaluator is left as it was. A continuous-mode
        // evaluator's robots carry their streams from call to call, so it has none.
        let reseeded = match seed {
            None => None,
            Some(_) if !self.pool.is_empty() => {
                return Err(value_err(
                    "seed: a per-call seed needs sim.mode = \"reset\" (a continuous-mode \
                     evaluator's robots carry their noise streams from call to call; make a \
                     new Evaluator(config, seed=...) instead)",
                ));
            }
            Some(s) => Some(self.setup.with_stream_seed(s)),
        };
        let setup = reseeded.as_ref().unwrap_or(&self.setup);
        let (jobs, pool) = (self.jobs, &self.pool);
        // The trials run on a thread of their own while this one, every 100 ms, takes the GIL
        // to run Python's signal handlers (Ctrl-C: `KeyboardInterrupt` within a trial, the
        // trials stopping before their next one) and to report progress.
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let evals = py.detach(move || {
            std::thread::scope(|s| {
                let work = s.spawn(|| {
                    let r = run_batch(setup, jobs, pool, &g, &watch);
                    let _ = tx.send(());
                    r
                });
                let mut reported = None;
                loop {
                    let finished = !matches!(
                        rx.recv_timeout(std::time::Duration::from_millis(100)),
                        Err(std::sync::mpsc::RecvTimeoutError::Timeout)
                    );
                    let done = watch.done.load(Ordering::SeqCst);
                    let checked = Python::attach(|py| -> PyResult<()> {
                        py.check_signals()?;
                        if let Some(cb) = &progress
                            && reported != Some(done)
                        {
                            cb.bind(py).call1((done, total))?;
                        }
                        Ok(())
                    });
                    reported = Some(done);
                    if let Err(e) = checked {
                        watch.stop.store(true, Ordering::SeqCst);
                        let _ = work.join();
                        return Err(e);
                    }
                    if finished {
                        break;
                    }
                }
                match work.join() {
                    Ok(r) => r
                        .map_err(value_err)?
                        .ok_or_else(|| PyRuntimeError::new_err("evaluation stopped")),
                    Err(panic) => std::panic::resume_unwind(panic),
                }
            })
        })?;
        if details {
            Ok(self::details(py, &evals)?.into_any())
        } else {
            let f: Vec<f64> = evals.iter().map(|e| e.fitness).collect();
            Ok(PyArray1::from_vec(py, f).into_any())
        }
    }
}

/// The trials of `g`: in parallel and independent (reset mode, no `pool`), or genome i on
/// continuous-mode simulator i mod J, each in order (deterministic for a given J). `None` if
/// `watch` stopped them.
fn run_batch(
    setup: &RunSetup,
    jobs: usize,
    pool: &[Arc<Mutex<scope_run::Evaluator>>],
    g: &[Vec<f64>],
    watch: &scope_run::Watch,
) -> Result<Option<Vec<Eval>>, scope_run::config::ConfigError> {
    if pool.is_empty() {
        return scope_run::par_evaluate_watched(setup, jobs, g, watch);
    }
    let parts: Vec<Vec<usize>> = (0..pool.len())
        .map(|s| (s..g.len()).step_by(pool.len()).collect())
        .collect();
    let results = scope_run::pool::map(pool.len(), &parts, |s, idx| {
        let batch: Vec<Vec<f64>> = idx.iter().map(|&i| g[i].clone()).collect();
        let mut ev = pool[s].lock().unwrap_or_else(|e| e.into_inner());
        ev.evaluate_batch_watched(&batch, watch)
    });
    let mut out: Vec<Option<Eval>> = vec![None; g.len()];
    for (idx, r) in parts.iter().zip(results) {
        let Some(r) = r? else { return Ok(None) };
        for (&i, e) in idx.iter().zip(r) {
            out[i] = Some(e);
        }
    }
    Ok(Some(out.into_iter().flatten().collect()))
}

/// One robot of a config, for single trials.
#[pyclass(module = "scope._scope")]
struct Simulator {
    /// Behind a lock: a Python object may be shared between threads.
    state: Mutex<SimState>,
    genes: usize,
}

struct SimState {
    sim: scope_sim::Simulator,
    policy: scope_run::policy::Policy,
}

fn trial_dict<'py>(py: Python<'py>, r: &scope_sim::TrialResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("distance_m", r.distance_m)?;
    d.set_item("height_min_m", r.height_min_m)?;
    d.set_item("height_max_m", r.height_max_m)?;
    d.set_item("dx_m", r.displacement_m[0])?;
    d.set_item("dy_m", r.displacement_m[1])?;
    d.set_item("tipped_over", r.tipped_over)?;
    d.set_item("rate_clamps", r.rate_clamps)?;
    d.set_item("limit_clamps", r.limit_clamps)?;
    d.set_item("fault", r.fault.clone())?;
    d.set_item("tip_reset", r.tip_reset)?;
    Ok(d)
}

#[pymethods]
impl Simulator {
    #[new]
    fn new(config: &Config) -> PyResult<Simulator> {
        let setup = RunSetup::resolve(&config.inner).map_err(value_err)?;
        let sim = setup.simulator().map_err(value_err)?;
        let policy = setup.policy().map_err(value_err)?;
        Ok(Simulator {
            state: Mutex::new(SimState { sim, policy }),
            genes: setup.size.genes,
        })
    }

    /// One trial of a genome (the config's policy) or of constant gait parameters.
    #[pyo3(signature = (genome=None, params=None))]
    fn run_trial<'py>(
        &mut self,
        py: Python<'py>,
        genome: Option<PyReadonlyArray1<'py, f64>>,
        params: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let check = |what: &str, v: &[f64], len: usize| -> PyResult<()> {
            if v.len() != len {
                return Err(value_err(format!("{what}: {} values, need {len}", v.len())));
            }
            if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                return Err(value_err(format!("{what}[{j}] = {} is not finite", v[j])));
            }
            Ok(())
        };
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let st = &mut *st;
        let r = match (genome, params) {
            (Some(g), None) => {
                let g = g.as_array().to_vec();
                check("genome", &g, self.genes)?;
                st.policy.set_genome(&g).map_err(value_err)?;
                let (sim, policy) = (&mut st.sim, &mut st.policy);
                py.detach(|| sim.run_trial(policy))
            }
            (None, Some(p)) => {
                let p = p.as_array().to_vec();
                check("params", &p, st.sim.robot().gait_params())?;
                let sim = &mut st.sim;
                py.detach(|| sim.run_trial(&mut scope_sim::ConstantGait(p)))
            }
            _ => return Err(value_err("give exactly one of genome= and params=")),
        };
        trial_dict(py, &r)
    }

    /// Trials run so far.
    #[getter]
    fn trials(&self) -> u64 {
        self.lock().sim.trials()
    }

    /// The robot's legs, in order.
    #[getter]
    fn legs(&self) -> Vec<String> {
        self.lock().sim.robot().legs.clone()
    }

    /// The current joint angles (rad), motor order.
    fn joint_angles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.lock().sim.joint_angles())
    }

    /// The pose history the policy sees (legs × 9·frames, newest frame first), row-major.
    fn pose_history<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.lock().sim.history().as_slice().to_vec())
    }
}

impl Simulator {
    fn lock(&self) -> std::sync::MutexGuard<'_, SimState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The CLI's run loop (`scope evolve`) into `out`; returns `summary.json` as JSON text.
#[pyfunction]
#[pyo3(signature = (config, out, resume=false, force=false, progress=true))]
fn evolve_json(
    py: Python<'_>,
    config: &Config,
    out: PathBuf,
    resume: bool,
    force: bool,
    progress: bool,
) -> PyResult<String> {
    let cfg = config.inner.clone();
    let stop = Arc::new(AtomicUsize::new(0));
    let stop2 = stop.clone();
    let result = py.detach(move || {
        let every = cfg.run.checkpoint_every.max(1);
        let mut observer = |b: &evolve::BatchInfo| {
            // Ctrl-C reaches Python only when it runs: look once per batch, and ask the run
            // to checkpoint and stop (as SIGINT does for the CLI).
            let interrupted = Python::attach(|py| py.check_signals().is_err());
            if interrupted {
                stop2.store(2, Ordering::SeqCst);
            }
            if progress && (b.generation.is_multiple_of(every) || b.generation == b.generations) {
                eprintln!(
                    "gen {}/{}  best {:.3} m  mean {:.3} m",
                    b.generation, b.generations, b.best_so_far, b.batch_mean
                );
            }
        };
        evolve::run(
            &cfg,
            &out,
            RunOptions {
                resume,
                force,
                stop: stop2.clone(),
                observer: Some(&mut observer),
                ..RunOptions::default()
            },
        )
    });
    match result {
        Ok(Outcome::Finished(s) | Outcome::AlreadyFinished(s)) => {
            serde_json::to_string(&s).map_err(|e| PyRuntimeError::new_err(e.to_string()))
        }
        Err(evolve::EvolveError::Interrupted(i)) if stop.load(Ordering::SeqCst) != 0 => {
            Err(PyKeyboardInterrupt::new_err(python_advice(&i.to_string())))
        }
        Err(e) => Err(value_err(e)),
    }
}

/// The observation an environment gives.
#[derive(Clone, Copy, PartialEq, Eq)]
enum ObsKind {
    /// The config's policy inputs (SCOPE's 54 DCT coefficients).
    Encoded,
    /// The whole pose history (legs × 9·frames, row-major).
    Raw,
}

/// One robot driven one control step at a time: the state behind a Gymnasium environment.
struct EnvCore {
    sim: scope_sim::Simulator,
    policy: scope_run::policy::Policy,
    setup: RunSetup,
    obs: ObsKind,
    /// Per gait parameter: the action's [−1, 1] maps to `mid + half·a`.
    mid: Vec<f64>,
    half: Vec<f64>,
    params: Vec<f64>,
    last_distance: f64,
    episode: Episode,
    /// The observation, recomputed only when the pose history changes (once per cycle).
    obs_cache: Vec<f64>,
}

impl EnvCore {
    fn new(cfg: &RunConfig, obs: ObsKind, seed: u64) -> Result<EnvCore, String> {
        let mut cfg = cfg.clone();
        cfg.run.seed = seed;
        // An episode is one trial from the keyframe.
        cfg.sim.set_mode(scope_sim::TrialMode::Reset);
        let setup = RunSetup::resolve(&cfg).map_err(|e| e.to_string())?;
        let sim = setup.simulator().map_err(|e| e.to_string())?;
        let policy = setup.policy().map_err(|e| e.to_string())?;
        let (mut mid, mut half) = (Vec::new(), Vec::new());
        for [lo, hi] in &sim.robot().limits_rad {
            let (m, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            // phase: π·a; amplitude: half the control range·a; offset: its middle + half·a.
            mid.extend([0.0, 0.0, m]);
            half.extend([std::f64::consts::PI, h, h]);
        }
        let n = mid.len();
        Ok(EnvCore {
            sim,
            policy,
            setup,
            obs,
            mid,
            half,
            params: vec![0.0; n],
            last_distance: 0.0,
            episode: Episode::NotStarted,
            obs_cache: Vec::new(),
        })
    }

    fn observation(&mut self) -> Vec<f64> {
        self.obs_cache = match self.obs {
            ObsKind::Encoded => self.policy.encode(self.sim.history()).to_vec(),
            ObsKind::Raw => self.sim.history().as_slice().to_vec(),
        };
        self.obs_cache.clone()
    }

    fn obs_len(&self) -> usize {
        match self.obs {
            ObsKind::Encoded => self.setup.size.inputs,
            ObsKind::Raw => self.sim.history().as_slice().len(),
        }
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<Vec<f64>, String> {
        if let Some(s) = seed {
            *self = EnvCore::new(&self.setup.config, self.obs, s)?;
        }
        self.last_distance = 0.0;
        self.episode = Episode::Running;
        if let Some(r) = self.sim.start_trial() {
            self.episode = Episode::Ended;
            return Err(r.fault.unwrap_or_else(|| "the trial ended at once".into()));
        }
        Ok(self.observation())
    }

    /// Why `action` cannot be stepped (`what` names it in the message): a wrong length or a
    /// value that is not finite (Gymnasium's environments refuse NaN actions rather than step
    /// a robot whose gait is then undefined).
    fn check_action(&self, what: &str, action: &[f64]) -> Result<(), EnvError> {
        if action.len() != self.params.len() {
            return Err(EnvError::Value(format!(
                "{what}: {} values, need {} (3 per motor)",
                action.len(),
                self.params.len()
            )));
        }
        if let Some(j) = action.iter().position(|a| !a.is_finite()) {
            return Err(EnvError::Value(format!(
                "{what}[{j}] = {} is not finite",
                action[j]
            )));
        }
        Ok(())
    }

    /// One control step. Only between a reset and the episode's end (Gymnasium's order: a
    /// step before `reset`, or after `terminated`/`truncated`, is an error, not a silent new
    /// episode).
    fn step(&mut self, action: &[f64]) -> Result<Step, EnvError> {
        match self.episode {
            Episode::NotStarted => {
                return Err(EnvError::NeedsReset(
                    "step before reset: call reset() first".into(),
                ));
            }
            Episode::Ended => {
                return Err(EnvError::NeedsReset(
                    "step after the episode ended (terminated or truncated): call reset() first"
                        .into(),
                ));
            }
            Episode::Running => {}
        }
        self.check_action("action", action)?;
        for (i, a) in action.iter().enumerate() {
            // Outside [−1, 1] is clipped, as a Box space's bounds say.
            self.params[i] = self.mid[i] + self.half[i] * a.clamp(-1.0, 1.0);
        }
        let o = self
            .sim
            .step_trial(&self.params)
            .map_err(|e| EnvError::Value(e.to_string()))?;
        let fault = o.finished.as_ref().and_then(|r| r.fault.clone());
        let terminated = o.tipped_over || fault.is_some();
        let truncated = !terminated && o.finished.is_some();
        let reward = o.distance_m - self.last_distance;
        self.last_distance = o.distance_m;
        if terminated || truncated {
            self.episode = Episode::Ended;
        }
        // Tipped over mid-trial: the episode ends here; the next reset (or step) starts a new one.
        // The history (hence the observation) changes only with a frame or a new trial.
        let obs = if o.frame || o.step == 0 || self.obs_cache.is_empty() {
            self.observation()
        } else {
            self.obs_cache.clone()
        };
        Ok(Step {
            obs,
            reward,
            terminated,
            truncated,
            distance_m: o.distance_m,
            step: o.step,
            frame: o.frame,
            fault: fault.unwrap_or_default(),
        })
    }
}

/// Where an environment is in its episode.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Episode {
    /// Made, never reset.
    NotStarted,
    Running,
    /// Terminated or truncated: the next call must be a reset.
    Ended,
}

/// Why a step was refused.
enum EnvError {
    /// A bad action (or the simulator's refusal): `ValueError`.
    Value(String),
    /// Out of Gymnasium's order (before `reset` or after the end): `RuntimeError`, which
    /// `scope.envs` raises as `gymnasium.error.ResetNeeded`.
    NeedsReset(String),
}

impl From<EnvError> for PyErr {
    fn from(e: EnvError) -> PyErr {
        match e {
            EnvError::Value(m) => value_err(m),
            EnvError::NeedsReset(m) => PyRuntimeError::new_err(m),
        }
    }
}

struct Step {
    obs: Vec<f64>,
    reward: f64,
    terminated: bool,
    truncated: bool,
    distance_m: f64,
    step: usize,
    frame: bool,
    fault: String,
}

fn obs_kind(obs: &str) -> PyResult<ObsKind> {
    match obs {
        "scope" => Ok(ObsKind::Encoded),
        "raw" => Ok(ObsKind::Raw),
        other => Err(value_err(format!(
            "obs = {other:?}: allowed are \"scope\" (the config's policy inputs) and \"raw\" (the pose history)"
        ))),
    }
}

fn info<'py>(py: Python<'py>, s: &Step) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("distance_m", s.distance_m)?;
    d.set_item("step", s.step)?;
    d.set_item("frame", s.frame)?;
    d.set_item("fault", s.fault.clone())?;
    Ok(d)
}

/// One robot, stepped one 32 ms control step at a time (`scope.envs.MantisEnv`'s core).
#[pyclass(module = "scope._scope")]
struct Env {
    core: Mutex<EnvCore>,
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (config, obs="scope", seed=0))]
    fn new(config: &Config, obs: &str, seed: u64) -> PyResult<Env> {
        let core = EnvCore::new(&config.inner, obs_kind(obs)?, seed).map_err(value_err)?;
        Ok(Env {
            core: Mutex::new(core),
        })
    }

    /// Length of an observation.
    #[getter]
    fn obs_len(&self) -> usize {
        self.core
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .obs_len()
    }

    /// Length of an action (3 per motor).
    #[getter]
    fn action_len(&self) -> usize {
        self.core
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .params
            .len()
    }

    /// Control steps per episode.
    #[getter]
    fn max_steps(&self) -> usize {
        let c = self.core.lock().unwrap_or_else(|e| e.into_inner());
        c.setup.config.sim.trial_steps
    }

    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut guard = self.core.lock().unwrap_or_else(|e| e.into_inner());
        let c = &mut *guard;
        let obs = py.detach(|| c.reset(seed)).map_err(value_err)?;
        Ok(PyArray1::from_vec(py, obs))
    }

    fn step<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<EnvStep<'py>> {
        let a = action.as_array().to_vec();
        let mut guard = self.core.lock().unwrap_or_else(|e| e.into_inner());
        let c = &mut *guard;
        let s = py.detach(|| c.step(&a))?;
        let i = info(py, &s)?;
        Ok((
            PyArray1::from_vec(py, s.obs),
            s.reward,
            s.terminated,
            s.truncated,
            i,
        ))
    }
}

/// N robots stepped together on Rust threads, with next-step autoreset (Gymnasium's vector
/// convention): the step after an episode ends resets that robot and returns its first
/// observation with reward 0.
#[pyclass(module = "scope._scope")]
struct VecEnv {
    cores: Vec<Arc<Mutex<EnvCore>>>,
    needs_reset: Mutex<Vec<bool>>,
    jobs: usize,
}

/// `(observation, reward, terminated, truncated, info)` of one environment step.
type EnvStep<'py> = (
    Bound<'py, PyArray1<f64>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// The same for N environments, as arrays.
type VecStep<'py> = (
    Bound<'py, PyAny>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyDict>,
);

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (config, num_envs, obs="scope", seed=0, jobs=None))]
    fn new(
        config: &Config,
        num_envs: usize,
        obs: &str,
        seed: u64,
        jobs: Option<usize>,
    ) -> PyResult<VecEnv> {
        if num_envs == 0 {
            return Err(value_err("num_envs = 0: must be at least 1"));
        }
        let kind = obs_kind(obs)?;
        let cores = (0..num_envs)
            .map(|i| {
                EnvCore::new(&config.inner, kind, seed.wrapping_add(i as u64))
                    .map(|c| Arc::new(Mutex::new(c)))
                    .map_err(value_err)
            })
            .collect::<PyResult<_>>()?;
        Ok(VecEnv {
            cores,
            needs_reset: Mutex::new(vec![false; num_envs]),
            jobs: scope_run::pool::threads(jobs),
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.cores.len()
    }

    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyAny>> {
        let cores = self.cores.clone();
        let obs: Vec<Result<Vec<f64>, String>> = py.detach(|| {
            scope_run::pool::map(self.jobs, &cores, |i, c| {
                let mut c = c.lock().unwrap_or_else(|e| e.into_inner());
                c.reset(seed.map(|s| s.wrapping_add(i as u64)))
            })
        });
        let obs: Vec<Vec<f64>> = obs
            .into_iter()
            .collect::<Result<_, _>>()
            .map_err(value_err)?;
        self.needs_reset
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter_mut()
            .for_each(|r| *r = false);
        numpy::PyArray2::from_vec2(py, &obs)
            .map(|a| a.into_any())
            .map_err(value_err)
    }

    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<VecStep<'py>> {
        let a = actions.as_array();
        if a.nrows() != self.cores.len() {
            return Err(value_err(format!(
                "actions: {} rows, need one per environment ({})",
                a.nrows(),
                self.cores.len()
            )));
        }
        let rows: Vec<Vec<f64>> = a.rows().into_iter().map(|r| r.to_vec()).collect();
        // Every row is checked before any robot moves, so a refused step changes nothing.
        let need = self.cores[0]
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .params
            .len();
        if a.ncols() != need {
            return Err(value_err(format!(
                "actions: {} columns, need {need} (3 per motor)",
                a.ncols()
            )));
        }
        for (i, r) in rows.iter().enumerate() {
            if let Some(j) = r.iter().position(|v| !v.is_finite()) {
                return Err(value_err(format!(
                    "actions[{i}, {j}] = {} is not finite",
                    r[j]
                )));
            }
        }
        let resets = self
            .needs_reset
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone();
        let cores = self.cores.clone();
        let items: Vec<usize> = (0..cores.len()).collect();
        let out: Vec<Result<(Step, bool), EnvError>> = py.detach(|| {
            scope_run::pool::map(self.jobs, &items, |_, &i| {
                let mut c = cores[i].lock().unwrap_or_else(|e| e.into_inner());
                if resets[i] {
                    let obs = c.reset(None).map_err(EnvError::Value)?;
                    return Ok((
                        Step {
                            obs,
                            reward: 0.0,
                            terminated: false,
                            truncated: false,
                            distance_m: 0.0,
                            step: 0,
                            frame: false,
                            fault: String::new(),
                        },
                        true,
                    ));
                }
                c.step(&rows[i]).map(|s| (s, false))
            })
        });
        let out: Vec<(Step, bool)> = out.into_iter().collect::<Result<_, _>>()?;
        {
            let mut nr = self.needs_reset.lock().unwrap_or_else(|e| e.into_inner());
            for (i, (s, _)) in out.iter().enumerate() {
                nr[i] = s.terminated || s.truncated;
            }
        }
        let obs: Vec<Vec<f64>> = out.iter().map(|(s, _)| s.obs.clone()).collect();
        let info = PyDict::new(py);
        info.set_item(
            "distance_m",
            PyArray1::from_vec(py, out.iter().map(|(s, _)| s.distance_m).collect()),
        )?;
        info.set_item(
            "step",
            PyArray1::from_vec(py, out.iter().map(|(s, _)| s.step as u64).collect()),
        )?;
        info.set_item(
            "frame",
            PyArray1::from_vec(py, out.iter().map(|(s, _)| s.frame).collect()),
        )?;
        // Why each robot's simulator stopped its episode ("" when it did not): a list here,
        // an object array in `scope.envs` (numpy has no fixed-width type for these).
        let faults: Vec<String> = out.iter().map(|(s, _)| s.fault.clone()).collect();
        info.set_item("fault", faults)?;
        info.set_item(
            "autoreset",
            PyArray1::from_vec(py, out.iter().map(|(_, r)| *r).collect()),
        )?;
        Ok((
            numpy::PyArray2::from_vec2(py, &obs)
                .map_err(value_err)?
                .into_any(),
            PyArray1::from_vec(py, out.iter().map(|(s, _)| s.reward).collect()),
            PyArray1::from_vec(py, out.iter().map(|(s, _)| s.terminated).collect()),
            PyArray1::from_vec(py, out.iter().map(|(s, _)| s.truncated).collect()),
            info,
        ))
    }
}

/// A `best.json` / `final.json` of a run: its config (the run's effective one) and genome.
#[pyfunction]
fn load_genome<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<(Config, Bound<'py, PyArray1<f64>>)> {
    let g = scope_run::run_folder::BestGenome::read(&path).map_err(value_err)?;
    if g.inputs.is_some() || g.mask.is_some() {
        return Err(value_err(format!(
            "{}: the genome's input encoder has fitted or drawn state (a mask, projection or PCA basis), which the Python layer does not load yet",
            path.display()
        )));
    }
    g.config.validate().map_err(value_err)?;
    Ok((Config { inner: g.config }, PyArray1::from_vec(py, g.genome)))
}

/// `_load_runs`'s answer: the table, the runs skipped `(folder, why)`, the notes.
type LoadedRuns<'py> = (Bound<'py, PyAny>, Vec<(String, String)>, Vec<String>);

/// Every evaluation under `path` (a run folder, an arm folder or a run tree) as a
/// `pyarrow.Table`, with the runs skipped `(folder, why)` and the notes: [`scope_table::load`]
/// builds the Arrow batches in Rust with the GIL released, and pyarrow takes them through the
/// Arrow C stream interface, without a copy and without a Python object per row.
#[pyfunction]
fn _load_runs<'py>(py: Python<'py>, path: PathBuf) -> PyResult<LoadedRuns<'py>> {
    use arrow_array::RecordBatchIterator;
    use arrow_array::ffi_stream::FFI_ArrowArrayStream;

    let t = py.detach(|| scope_table::load(&path)).map_err(value_err)?;
    let skipped = t
        .skipped
        .iter()
        .map(|s| (s.path.display().to_string(), s.reason.clone()))
        .collect();
    let reader = RecordBatchIterator::new(t.batches.into_iter().map(Ok), t.schema);
    let mut stream = Box::new(FFI_ArrowArrayStream::new(Box::new(reader)));
    // pyarrow moves the stream out of this struct (leaving it released), so dropping the box
    // afterwards frees nothing pyarrow holds; the batches' buffers now belong to pyarrow.
    let addr = std::ptr::from_mut::<FFI_ArrowArrayStream>(&mut stream) as usize;
    let reader = py
        .import("pyarrow")?
        .getattr("RecordBatchReader")?
        .call_method1("_import_from_c", (addr,))?;
    let table = reader.call_method0("read_all")?;
    drop(stream);
    Ok((table, skipped, t.notes))
}

/// The MuJoCo version this extension was built against (`3.17.0`).
#[pyfunction]
fn mujoco_version() -> String {
    let v = scope_sim::mujoco_rs::mujoco_c::mjVERSION_HEADER;
    format!("{}.{}.{}", v / 1_000_000, (v / 1000) % 1000, v % 1000)
}

#[pymodule]
fn _scope(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The workspace's version, which maturin also gives the wheel (`scope.__version__`).
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Config>()?;
    m.add_class::<Evaluator>()?;
    m.add_class::<Simulator>()?;
    m.add_class::<Env>()?;
    m.add_class::<VecEnv>()?;
    m.add_function(wrap_pyfunction!(compress, m)?)?;
    m.add_function(wrap_pyfunction!(evolve_json, m)?)?;
    m.add_function(wrap_pyfunction!(mujoco_version, m)?)?;
    m.add_function(wrap_pyfunction!(load_genome, m)?)?;
    m.add_function(wrap_pyfunction!(_load_runs, m)?)?;
    Ok(())
}
