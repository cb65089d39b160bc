//! One evolutionary run, the executor (as in argmin): the loop owns the optimiser (ask/tell),
//! the evaluator, the run folder, checkpoints and observers, so the algorithm stays pure in
//! `scope-evo` and the trial in `scope-sim`.
//!
//! Each batch: ask → evaluate ([`crate::eval::Evaluator`], in order) → tell → observers (the
//! `evaluations.csv` rows, then the caller's, e.g. a progress bar) → checkpoint (every
//! `run.checkpoint_every` generations, and on a stop request). A checkpoint is the optimiser's
//! state, the whole simulator snapshot (physics and pose history), the encoder's fitted state and
//! the length of `evaluations.csv` at that point, so a resumed run truncates the CSV to that
//! length and continues exactly as the uninterrupted run would have. The folder's records are
//! [`crate::run_folder`]'s; the config is resolved once into a [`RunSetup`].

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use scope_evo::{AnyOptimizer, Evaluation, Optimizer};

use crate::Interrupted;
use crate::config::Config;
use crate::error::io_err;
use crate::eval::{Evaluator, par_evaluate};
use crate::io::write_atomic;
use crate::run_folder::{ArchiveFile, Checkpoint, EvaluationsCsv, QdRow, RunFolder, read_summary};
use crate::setup::RunSetup;

// The records, the error and the choices, where the first releases had them.
pub use crate::error::EvolveError;
pub use crate::eval::fitness;
pub use crate::run_folder::{
    BestGenome, CSV_HEADER, Progress, RunStats, RunSummary, Timing, files, finished_summary,
};
pub use crate::setup::{Choices, generations_for_budget};

/// What an observer is told after every batch (initial population, then each generation).
#[derive(Clone, Debug)]
pub struct BatchInfo {
    /// Generations completed.
    pub generation: u64,
    /// Generations asked for.
    pub generations: u64,
    /// Evaluations in this batch.
    pub batch_evaluations: u64,
    /// Evaluations done in the run.
    pub evaluations: u64,
    /// Mean fitness of this batch.
    pub batch_mean: f64,
    /// Best fitness so far.
    pub best_so_far: f64,
}

/// Options of [`run`].
pub struct RunOptions<'a> {
    /// Continue from a checkpoint if there is one; a finished run is returned as it is.
    pub resume: bool,
    /// Start over even if the folder holds a run.
    pub force: bool,
    /// Set to a signal number (non-zero) to ask the run to checkpoint and stop at the next
    /// batch boundary.
    pub stop: Arc<AtomicUsize>,
    /// Called after every batch.
    pub observer: Option<&'a mut dyn FnMut(&BatchInfo)>,
    /// Threads for a batch of independent trials (a gait map's: MAP-Elites in reset mode);
    /// the other optimisers evaluate in order on one thread. Results do not depend on it.
    pub jobs: usize,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        RunOptions {
            resume: false,
            force: false,
            stop: Arc::new(AtomicUsize::new(0)),
            observer: None,
            jobs: 1,
        }
    }
}

/// How a call to [`run`] ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The run was completed by this call.
    Finished(RunSummary),
    /// The run had already finished (with `resume`): nothing was done.
    AlreadyFinished(RunSummary),
}

impl Outcome {
    /// The run's summary.
    pub fn summary(&self) -> &RunSummary {
        match self {
            Outcome::Finished(s) | Outcome::AlreadyFinished(s) => s,
        }
    }
}

/// The loop's state: what a checkpoint saves.
struct Loop {
    opt: AnyOptimizer,
    eval: Evaluator,
    stats: RunStats,
    csv: EvaluationsCsv,
    choices: Choices,
}

/// Runs (or resumes) one evolutionary run of `cfg` in the folder `dir`.
///
/// Errors with [`EvolveError::Interrupted`] after writing a checkpoint when `opts.stop` is set.
/// A config that does not resolve ([`RunSetup::resolve`]) is refused before anything is
/// written.
pub fn run(cfg: &Config, dir: &Path, mut opts: RunOptions<'_>) -> Result<Outcome, EvolveError> {
    let folder = RunFolder::new(dir);
    let resuming = |f: &RunFolder| opts.resume && !opts.force && f.path(files::CHECKPOINT).exists();
    // A new run resolves its config (every check, the robot's included) before the folder is
    // touched; a resumed one resolves it with the choices its checkpoint recorded.
    let fresh = if resuming(&folder) {
        cfg.validate()?;
        None
    } else {
        Some(RunSetup::resolve(cfg)?)
    };
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let _lock = crate::run_lock::RunLock::acquire(dir)?; // one writer per folder, until return
    let hash = cfg.hash();
    if let Some(done) = admit(&folder, &hash, &opts)? {
        return Ok(done);
    }
    let (setup, mut state) = if resuming(&folder) {
        resume_state(cfg, &folder, &hash)?
    } else {
        folder.clear()?;
        // Resolved above, unless the folder changed between the look and the lock.
        let setup = match fresh {
            Some(s) => s,
            None => RunSetup::resolve(cfg)?,
        };
        fresh_state(setup, &folder)?
    };
    let eff = &setup.effective;
    folder.write_json(
        files::PROGRESS,
        &Progress::now(
            "running",
            state.opt.generation(),
            eff,
            state.stats.evaluations,
        ),
    )?;
    let result = evolve_loop(&setup, &folder, &mut state, &hash, &mut opts);
    if let Err(e) = &result
        && !matches!(e, EvolveError::Interrupted(_))
    {
        let mut p = Progress::now(
            "failed",
            state.opt.generation(),
            eff,
            state.stats.evaluations,
        );
        p.error = Some(e.to_string());
        let _ = folder.write_json(files::PROGRESS, &p);
    }
    result
}

/// What the folder already holds decides what this call may do: `Some` when the call is done
/// (a finished run, with `resume`), an error when it would overwrite a run it was not told to.
fn admit(
    folder: &RunFolder,
    hash: &str,
    opts: &RunOptions<'_>,
) -> Result<Option<Outcome>, EvolveError> {
    let dir_s = folder.dir().display().to_string();
    if let Some(summary) = read_summary(folder.dir()).filter(|s| s.finished) {
        if opts.force {
            folder.clear()?;
        } else if opts.resume {
            if summary.config_hash != hash {
                return Err(EvolveError::Folder {
                    dir: dir_s,
                    why: format!(
                        "holds a finished run of another config ({}); use --force to overwrite it",
                        summary.config_hash
                    ),
                });
            }
            return Ok(Some(Outcome::AlreadyFinished(summary)));
        } else {
            return Err(EvolveError::Folder {
                dir: dir_s,
                why: "holds a finished run; use --force to overwrite it".into(),
            });
        }
    }
    let has_run =
        folder.path(files::EVALUATIONS).exists() || folder.path(files::CHECKPOINT).exists();
    if has_run && !opts.resume && !opts.force {
        return Err(EvolveError::Folder {
            dir: dir_s,
            why: "holds an unfinished run; use --resume to continue it or --force to start over"
                .into(),
        });
    }
    Ok(None)
}

/// A new run of a resolved setup: `config.toml`, the run-time choices (`inputs.json`), a fresh
/// optimiser, evaluator and CSV.
fn fresh_state(setup: RunSetup, folder: &RunFolder) -> Result<(RunSetup, Loop), EvolveError> {
    let cfg = &setup.config;
    write_atomic(&folder.path(files::CONFIG), cfg.to_toml().as_bytes())
        .map_err(io_err(&folder.path(files::CONFIG)))?;
    if setup.choices != Choices::default() {
        folder.write_json(files::INPUTS, &setup.choices)?;
    }
    let eval = Evaluator::new(&setup)?;
    let opt = match setup.map_elites() {
        Some(me) => AnyOptimizer::map_elites(me, setup.size.genes, cfg.run.seed),
        None => AnyOptimizer::new(
            cfg.optimizer.algorithm,
            &cfg.ga,
            &cfg.optimizer.es(),
            setup.size.genes,
            cfg.run.seed,
        ),
    }
    .map_err(|e| EvolveError::Ga(e.to_string()))?;
    let csv = EvaluationsCsv::create(&folder.path(files::EVALUATIONS))?;
    let state = Loop {
        opt,
        eval,
        stats: RunStats::new(),
        csv,
        choices: setup.choices.clone(),
    };
    Ok((setup, state))
}

/// A run continued from its checkpoint: the recorded choices, optimiser, simulator, encoder
/// state and totals; the CSV truncated to the checkpoint's length.
fn resume_state(
    cfg: &Config,
    folder: &RunFolder,
    hash: &str,
) -> Result<(RunSetup, Loop), EvolveError> {
    let ck = folder.read_checkpoint(hash)?;
    let ckpt_path = folder.path(files::CHECKPOINT);
    let bad = |why: String| EvolveError::Checkpoint {
        path: ckpt_path.display().to_string(),
        why,
    };
    let setup = RunSetup::resolve_with(cfg, ck.choices.clone())?;
    let mut sim = setup.simulator()?;
    sim.restore(&ck.sim)
        .map_err(|e| bad(format!("simulator state does not fit this model: {e}")))?;
    let mut policy = setup.policy()?;
    if let Some(s) = &ck.inputs {
        policy
            .set_encoder_state(s)
            .map_err(|e| bad(e.to_string()))?;
    }
    if ck.optimizer.genome_len() != policy.genome_len() {
        return Err(bad(format!(
            "the optimiser holds genomes of {} genes, this run's policy takes {}",
            ck.optimizer.genome_len(),
            policy.genome_len()
        )));
    }
    let csv = EvaluationsCsv::resume(&folder.path(files::EVALUATIONS), ck.csv_len, &ckpt_path)?;
    let state = Loop {
        opt: ck.optimizer,
        eval: Evaluator::from_parts(sim, policy),
        stats: ck.stats,
        csv,
        choices: setup.choices.clone(),
    };
    Ok((setup, state))
}

fn evolve_loop(
    setup: &RunSetup,
    folder: &RunFolder,
    st: &mut Loop,
    hash: &str,
    opts: &mut RunOptions<'_>,
) -> Result<Outcome, EvolveError> {
    let cfg = &setup.effective;
    let generations = setup.generations();
    let ga_err = |e: scope_evo::EvoError| EvolveError::Ga(e.to_string());
    // The best genome of the last batch told (for `final.json`).
    let mut last_best: Option<(f64, Vec<f64>, u64)> = None;
    // A run resumed from a checkpoint taken at the end (or by a signal) may already be done.
    while !st.opt.is_initialised() || st.opt.generation() < generations {
        let t0 = Instant::now();
        let batch = st.opt.ask().map_err(ga_err)?;
        // A gait map's trials are independent (reset mode, nothing random: validated), so its
        // batch runs on every thread; the others run in order, as their results depend on it.
        let qd = st.opt.descriptor_dims() > 0;
        let evals = if qd {
            par_evaluate(setup, opts.jobs.max(1), &batch.genomes)?
        } else {
            st.eval.evaluate_batch(&batch.genomes)?
        };
        st.stats.record(batch.generation, &batch.genomes, &evals);
        let told: Vec<Evaluation> = evals
            .iter()
            .map(|e| Evaluation {
                fitness: e.fitness,
                descriptor: qd.then(|| e.trial.duty_factor.clone()),
            })
            .collect();
        st.opt.tell_evaluations(&told).map_err(ga_err)?;
        if let Some(me) = st.opt.as_map_elites() {
            st.stats.qd.push(qd_row(batch.generation, me));
        }
        let generation = st.opt.generation();
        // The first of the batch's best (a tie keeps the earlier genome).
        let top = evals
            .iter()
            .enumerate()
            .fold(None::<usize>, |b, (i, e)| match b {
                Some(j) if evals[j].fitness >= e.fitness => Some(j),
                _ => Some(i),
            });
        last_best = top.map(|i| (evals[i].fitness, batch.genomes[i].clone(), batch.generation));
        let info = BatchInfo {
            generation,
            generations,
            batch_evaluations: evals.len() as u64,
            evaluations: st.stats.evaluations,
            batch_mean: st.stats.last_mean,
            best_so_far: st.stats.best_so_far,
        };
        // The observers: the CSV rows of the batch (its first evaluation is the run's
        // `evaluations − len + 1`-th), then the caller's (a progress bar, the queue's totals).
        let first = st.stats.evaluations - evals.len() as u64 + 1;
        st.csv.write_batch(batch.generation, &evals, first)?;
        // Wall time spent evaluating and recording, not in the caller's observer.
        st.stats.wall_s += t0.elapsed().as_secs_f64();
        if let Some(observe) = opts.observer.as_mut() {
            observe(&info);
        }
        let signal = opts.stop.load(Ordering::SeqCst);
        let done = generation >= generations;
        if signal != 0 && !done {
            let ck = write_checkpoint(cfg, folder, st, hash)?;
            let mut p = Progress::now("interrupted", generation, cfg, st.stats.evaluations);
            p.error = Some(format!("stopped by {}", signal_name(signal)));
            folder.write_json(files::PROGRESS, &p)?;
            return Err(Interrupted {
                signal: signal_name(signal),
                checkpoint: ck.display().to_string(),
            }
            .into());
        }
        if !done && generation > 0 && generation.is_multiple_of(cfg.run.checkpoint_every) {
            write_checkpoint(cfg, folder, st, hash)?;
        }
    }
    finish(setup, folder, st, hash, last_best)
}

/// The archive's metrics after batch `batch`.
fn qd_row(batch: u64, me: &scope_evo::MapElites) -> QdRow {
    let q = me.stats();
    QdRow {
        batch,
        evaluations: scope_evo::Optimizer::evaluations(me),
        elites: q.elites,
        coverage: q.coverage,
        qd_score: q.qd_score,
        qd_offset: q.qd_offset,
        max_fitness: q.max_fitness,
        mean_fitness: q.mean_fitness,
    }
}

/// Syncs the CSV and writes the checkpoint, then `progress.json` (and a gait map's `qd.csv`).
fn write_checkpoint(
    cfg: &Config,
    folder: &RunFolder,
    st: &mut Loop,
    hash: &str,
) -> Result<PathBuf, EvolveError> {
    let csv_len = st.csv.sync()?;
    if !st.stats.qd.is_empty() {
        folder.write_qd_csv(&st.stats.qd)?;
    }
    let path = folder.write_checkpoint(&Checkpoint {
        version: env!("CARGO_PKG_VERSION").into(),
        config_hash: hash.into(),
        csv_len,
        stats: st.stats.clone(),
        optimizer: st.opt.clone(),
        sim: st.eval.simulator().snapshot(),
        inputs: st.eval.policy().encoder_state(),
        choices: st.choices.clone(),
    })?;
    folder.write_json(
        files::PROGRESS,
        &Progress::now("running", st.opt.generation(), cfg, st.stats.evaluations),
    )?;
    Ok(path)
}

fn finish(
    setup: &RunSetup,
    folder: &RunFolder,
    st: &mut Loop,
    hash: &str,
    last_best: Option<(f64, Vec<f64>, u64)>,
) -> Result<Outcome, EvolveError> {
    let cfg = &setup.effective;
    st.csv.sync()?;
    let s = &st.stats;
    let size = st.eval.policy().size();
    let summary = RunSummary {
        method: cfg.run.method,
        algorithm: cfg.optimizer.algorithm,
        seed: cfg.run.seed,
        generations: cfg.run.generations,
        generations_done: st.opt.generation(),
        finished: st.opt.generation() >= cfg.run.generations,
        evaluations: s.evaluations,
        final_mean: s.last_mean,
        best_so_far: s.best_so_far,
        best_generation: s.best_generation,
        genome_len: st.opt.genome_len(),
        active_genes: Some(size.active_genes),
        inputs: Some(size.inputs),
        best_genome: s.best_genome.clone(),
        sim_faults: s.sim_faults,
        tip_resets: s.tip_resets,
        version: env!("CARGO_PKG_VERSION").into(),
        config_hash: hash.into(),
        timing: Timing {
            evals_per_s: if s.wall_s > 0.0 {
                s.evaluations as f64 / s.wall_s
            } else {
                0.0
            },
            wall_s: s.wall_s,
        },
    };
    let best = BestGenome {
        method: cfg.run.method,
        fitness: s.best_so_far,
        generation: s.best_generation,
        genome: s.best_genome.clone(),
        config: cfg.clone(),
        mask: None,
        inputs: st.eval.policy().encoder_state(),
    };
    // The final batch's best: what `scope evaluate --which final` tests.
    if let Some((fitness, genome, generation)) = last_best {
        let last = BestGenome {
            fitness,
            generation,
            genome,
            ..best.clone()
        };
        folder.write_json(files::FINAL, &last)?;
    }
    if let (Some(me), Some(stats)) = (st.opt.as_map_elites(), st.stats.qd.last()) {
        folder.write_qd_csv(&st.stats.qd)?;
        let archive = me.archive();
        folder.write_json(
            files::ARCHIVE,
            &ArchiveFile {
                bins: me.config().bins.clone(),
                ranges: me.config().ranges.clone(),
                centroids: archive.centroids().to_vec(),
                legs: setup.robot.legs.clone(),
                stats: stats.clone(),
                elites: archive.elites().to_vec(),
            },
        )?;
    }
    folder.write_finished(&best, &summary, cfg)?;
    Ok(Outcome::Finished(summary))
}

/// The conventional name of a signal number we handle.
pub fn signal_name(sig: usize) -> String {
    match sig as i32 {
        2 => "SIGINT".into(),
        10 => "SIGUSR1".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}
