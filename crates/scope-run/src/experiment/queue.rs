//! The work queue: every run of an experiment, J at a time, each one a `scope evolve` run in its
//! own folder (so the results do not depend on J), resumable (finished runs are skipped,
//! unfinished ones resumed).

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::plan::{ExperimentPlan, RunId};
use crate::evolve::{self, BatchInfo, EvolveError, Outcome, RunOptions, RunSummary};

/// Told about the progress of an experiment, from the worker threads.
pub trait Observer: Sync {
    /// After every batch of every run.
    fn on_batch(&self, _run: &RunId, _info: &BatchInfo) {}
    /// When a run ends: newly finished, skipped because it had finished, or failed.
    fn on_run_end(&self, _run: &RunId, _result: &Result<Outcome, String>) {}
}

/// An observer that does nothing.
pub struct Silent;
impl Observer for Silent {}

/// How a queue ended.
#[derive(Debug)]
pub struct QueueOutcome {
    /// Summaries of the finished runs, in [`ExperimentPlan::run_ids`] order.
    pub finished: Vec<(RunId, RunSummary)>,
    /// Runs that failed, with their error.
    pub failed: Vec<(RunId, String)>,
    /// Runs interrupted (checkpointed) or not started because a stop was requested.
    pub stopped: Vec<RunId>,
}

/// How one run ended.
enum End {
    Done(RunSummary),
    Failed(String),
    Stopped,
}

/// Runs every run of `plan` under `root`, `jobs` at a time, in [`ExperimentPlan::run_ids`] order
/// (a shared queue: each worker takes the next run). A run that fails does not stop the others;
/// a stop request (`stop` non-zero) makes every run checkpoint at its next batch boundary and no
/// new run start.
pub fn run_all(
    plan: &ExperimentPlan,
    root: &Path,
    jobs: usize,
    stop: Arc<AtomicUsize>,
    observer: &dyn Observer,
) -> QueueOutcome {
    let ids = plan.run_ids(root);
    let ends = crate::pool::map(jobs, &ids, |_, id| {
        if stop.load(Ordering::SeqCst) != 0 {
            End::Stopped
        } else {
            run_one(plan, id, &stop, observer)
        }
    });
    let mut out = QueueOutcome {
        finished: Vec::new(),
        failed: Vec::new(),
        stopped: Vec::new(),
    };
    for (id, end) in ids.into_iter().zip(ends) {
        match end {
            End::Done(s) => out.finished.push((id, s)),
            End::Failed(e) => out.failed.push((id, e)),
            End::Stopped => out.stopped.push(id),
        }
    }
    out
}

fn run_one(
    plan: &ExperimentPlan,
    id: &RunId,
    stop: &Arc<AtomicUsize>,
    observer: &dyn Observer,
) -> End {
    let cfg = plan.run_config(id);
    let mut obs = |b: &BatchInfo| observer.on_batch(id, b);
    let result = evolve::run(
        &cfg,
        &id.dir,
        RunOptions {
            resume: true,
            force: false,
            stop: stop.clone(),
            observer: Some(&mut obs),
            // The queue runs `jobs` runs at a time, one thread each.
            jobs: 1,
        },
    );
    match result {
        Ok(outcome) => {
            let s = outcome.summary().clone();
            observer.on_run_end(id, &Ok(outcome));
            End::Done(s)
        }
        Err(EvolveError::Interrupted(_)) => End::Stopped,
        Err(e) => {
            let msg = e.to_string();
            observer.on_run_end(id, &Err(msg.clone()));
            End::Failed(msg)
        }
    }
}
