//! Many independent runs per method, J at a time: the experiment of the paper.
//!
//! Run `i` of every method uses seed `seed_base + i` (paired across methods) and lives in
//! `DIR/<method>/run-<i>/`, written exactly as `scope evolve` writes it. Each run is one thread
//! with its own simulator, so the results do not depend on J. Re-running a compare resumes the
//! unfinished runs and skips the finished ones.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use crate::config::{Config, Method};
use crate::evolve::{self, BatchInfo, EvolveError, Outcome, RunOptions, RunSummary};
use crate::io::write_atomic;

/// The folder of run `index` of `method` under a compare folder.
pub fn run_dir(root: &Path, method: Method, index: usize) -> PathBuf {
    root.join(method.name()).join(format!("run-{index}"))
}

/// The seed of run `index`: `seed_base + index`, the same for every method (paired runs) and
/// the same in `scope compare` and `scope slurm`.
pub fn run_seed(seed_base: u64, index: usize) -> u64 {
    seed_base.wrapping_add(index as u64)
}

/// What a compare runs; written to `DIR/compare.toml` so the tree documents itself.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CompareSpec {
    /// The methods, in report order.
    pub methods: Vec<Method>,
    /// Runs per method.
    pub runs: usize,
    /// Seed of run 0; run i uses `seed_base + i`.
    pub seed_base: u64,
    /// The config every run starts from (its `run.method` and `run.seed` are set per run).
    pub config: Config,
}

/// One run of a compare.
#[derive(Clone, Debug, PartialEq)]
pub struct RunId {
    /// Method of the run.
    pub method: Method,
    /// Index within the method (0-based).
    pub index: usize,
    /// Its seed.
    pub seed: u64,
    /// Its folder.
    pub dir: PathBuf,
}

impl CompareSpec {
    /// Every run, interleaved across methods (run 0 of each method, then run 1, …) so that the
    /// methods progress together and a partial compare is still balanced.
    pub fn run_ids(&self, root: &Path) -> Vec<RunId> {
        (0..self.runs)
            .flat_map(|index| {
                self.methods.iter().map(move |&method| RunId {
                    method,
                    index,
                    seed: run_seed(self.seed_base, index),
                    dir: run_dir(root, method, index),
                })
            })
            .collect()
    }

    /// The config of one run.
    pub fn run_config(&self, id: &RunId) -> Config {
        let mut c = self.config.clone();
        c.run.method = id.method;
        c.run.seed = id.seed;
        c
    }

    /// Evaluations one run does: population + 2 per generation.
    pub fn evaluations_per_run(&self) -> u64 {
        self.config.ga.population as u64 + 2 * self.config.run.generations
    }
}

/// Told about the progress of a compare, from the worker threads.
pub trait CompareObserver: Sync {
    /// After every batch of every run.
    fn on_batch(&self, _run: &RunId, _info: &BatchInfo) {}
    /// When a run ends: newly finished, skipped because it had finished, or failed.
    fn on_run_end(&self, _run: &RunId, _result: &Result<Outcome, String>) {}
}

/// An observer that does nothing.
pub struct Silent;
impl CompareObserver for Silent {}

/// How a compare ended.
#[derive(Debug)]
pub struct CompareOutcome {
    /// Summaries of the finished runs, in [`CompareSpec::run_ids`] order.
    pub finished: Vec<(RunId, RunSummary)>,
    /// Runs that failed, with their error.
    pub failed: Vec<(RunId, String)>,
    /// Runs interrupted (checkpointed) or not started because a stop was requested.
    pub stopped: Vec<RunId>,
}

/// Runs every run of `spec` under `root`, `jobs` at a time. A run that fails does not stop the
/// others; a stop request (`stop` non-zero) makes every run checkpoint at its next batch
/// boundary and no new run start.
pub fn compare(
    spec: &CompareSpec,
    root: &Path,
    jobs: usize,
    stop: Arc<AtomicUsize>,
    observer: &dyn CompareObserver,
) -> Result<CompareOutcome, EvolveError> {
    std::fs::create_dir_all(root).map_err(|source| EvolveError::Io {
        path: root.display().to_string(),
        source,
    })?;
    let spec_path = root.join("compare.toml");
    let text = toml::to_string(spec).unwrap_or_default();
    write_atomic(&spec_path, text.as_bytes()).map_err(|source| EvolveError::Io {
        path: spec_path.display().to_string(),
        source,
    })?;
    for id in spec.run_ids(root).iter().take(spec.methods.len()) {
        // Validate once up front, so a bad config is one error rather than one per run.
        spec.run_config(id).validate()?;
    }
    let ids = spec.run_ids(root);
    // A shared queue in run_ids order: J workers each take the next run, so runs start in
    // order (run 0 of every method first) and a partial compare stays balanced.
    let next = AtomicUsize::new(0);
    let ends: Vec<std::sync::Mutex<Option<End>>> =
        ids.iter().map(|_| std::sync::Mutex::new(None)).collect();
    let worker = || {
        loop {
            let i = next.fetch_add(1, Ordering::SeqCst);
            let Some(id) = ids.get(i) else { break };
            let end = if stop.load(Ordering::SeqCst) != 0 {
                End::Stopped
            } else {
                run_one(spec, id, &stop, observer)
            };
            if let Ok(mut slot) = ends[i].lock() {
                *slot = Some(end);
            }
        }
    };
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1).min(ids.len().max(1)) {
            s.spawn(worker);
        }
    });
    let ends: Vec<End> = ends
        .into_iter()
        .map(|m| m.into_inner().ok().flatten().unwrap_or(End::Stopped))
        .collect();
    let mut out = CompareOutcome {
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
    Ok(out)
}

/// How one run of a compare ended.
enum End {
    Done(RunSummary),
    Failed(String),
    Stopped,
}

fn run_one(
    spec: &CompareSpec,
    id: &RunId,
    stop: &Arc<AtomicUsize>,
    observer: &dyn CompareObserver,
) -> End {
    let cfg = spec.run_config(id);
    let mut obs = |b: &BatchInfo| observer.on_batch(id, b);
    let result = evolve::run(
        &cfg,
        &id.dir,
        RunOptions {
            resume: true,
            force: false,
            stop: stop.clone(),
            observer: Some(&mut obs),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_are_interleaved_paired_and_seeded_from_the_base() {
        let spec = CompareSpec {
            methods: vec![Method::Scope, Method::Raw],
            runs: 3,
            seed_base: 100,
            config: Config::default(),
        };
        let ids = spec.run_ids(Path::new("/x"));
        let got: Vec<_> = ids
            .iter()
            .map(|r| (r.method.name(), r.index, r.seed))
            .collect();
        assert_eq!(
            got,
            vec![
                ("scope", 0, 100),
                ("raw", 0, 100),
                ("scope", 1, 101),
                ("raw", 1, 101),
                ("scope", 2, 102),
                ("raw", 2, 102)
            ]
        );
        assert_eq!(ids[3].dir, PathBuf::from("/x/raw/run-1"));
        assert_eq!(spec.run_config(&ids[3]).run.seed, 101);
        assert_eq!(spec.run_config(&ids[3]).run.method, Method::Raw);
    }
}
