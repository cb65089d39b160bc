//! Many independent runs per method, J at a time: the experiment of the paper.
//!
//! Run `i` of every method uses seed `seed_base + i` (paired across methods) and lives in
//! `DIR/<method>/run-<i>/`, written exactly as `scope evolve` writes it. Each run is one thread
//! with its own simulator, so the results do not depend on J. Re-running a compare resumes the
//! unfinished runs and skips the finished ones.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

use serde::{Deserialize, Serialize};

use crate::config::{Config, Method};
use crate::evolve::EvolveError;
use crate::experiment::{Arm, ExperimentPlan};
use crate::io::write_atomic;

/// The folder of run `index` of `method` under a compare folder.
pub fn run_dir(root: &Path, method: Method, index: usize) -> PathBuf {
    root.join(method.name()).join(format!("run-{index}"))
}

pub use crate::experiment::run_seed;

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

pub use crate::experiment::{Observer as CompareObserver, RunId, Silent};

impl CompareSpec {
    /// The experiment this compare is: one arm per method, named by it, each the base config
    /// with that method.
    pub fn plan(&self) -> ExperimentPlan {
        ExperimentPlan {
            arms: self
                .methods
                .iter()
                .map(|&m| {
                    let mut config = self.config.clone();
                    config.run.method = m;
                    config.run.seed = self.seed_base;
                    Arm {
                        name: m.name().to_string(),
                        config,
                        alternative: None,
                        description: None,
                    }
                })
                .collect(),
            runs: self.runs,
            seed_base: self.seed_base,
            control: None,
            description: None,
        }
    }

    /// Every run, interleaved across methods (run 0 of each method, then run 1, …) so that the
    /// methods progress together and a partial compare is still balanced.
    pub fn run_ids(&self, root: &Path) -> Vec<RunId> {
        self.plan().run_ids(root)
    }

    /// The config of one run.
    pub fn run_config(&self, id: &RunId) -> Config {
        self.plan().run_config(id)
    }

    /// Evaluations one run does: population + 2 per generation.
    pub fn evaluations_per_run(&self) -> u64 {
        self.config.ga.population as u64 + 2 * self.config.run.generations
    }
}

/// How a compare ended.
pub type CompareOutcome = crate::experiment::QueueOutcome;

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
    let plan = spec.plan();
    // Validate once up front, so a bad config is one error rather than one per run.
    for a in &plan.arms {
        crate::setup::RunSetup::resolve(&a.config)?;
    }
    Ok(crate::experiment::run_all(
        &plan, root, jobs, stop, observer,
    ))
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
            .map(|r| (r.arm_name.as_str(), r.index, r.seed))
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
