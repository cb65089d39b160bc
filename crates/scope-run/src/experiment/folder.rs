//! The experiment folder: `DIR/experiment.toml` (what was asked: arms, runs, seeds, control, each
//! arm's config hash) and `DIR/<arm>/arm.toml` (the arm's resolved config, loadable with
//! `--config`), written before any run starts. Re-running an experiment may add arms or runs
//! (only the new runs start); changing an existing arm's resolved config is refused, naming the
//! arm, so that runs of two configs never mix in one arm folder.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::plan::ExperimentPlan;
use crate::config::Config;
use crate::io::write_atomic;

/// The experiment's own file in its folder.
pub const EXPERIMENT_FILE: &str = "experiment.toml";
/// An arm's resolved config in its folder.
pub const ARM_FILE: &str = "arm.toml";

/// What `DIR/experiment.toml` records.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Recorded {
    /// Arm names, in report order.
    pub arms: Vec<String>,
    /// Each arm's `sha256:` config hash, in the same order.
    pub hashes: Vec<String>,
    /// Runs per arm.
    pub runs: usize,
    /// Seed of run 0.
    pub seed_base: u64,
    /// The control arm.
    #[serde(default)]
    pub control: Option<String>,
    /// The predicted direction of each arm vs the control (`greater`, `less`, or empty).
    #[serde(default)]
    pub alternatives: Vec<String>,
    /// What the experiment is for.
    #[serde(default)]
    pub description: Option<String>,
}

/// Why the folder cannot hold this experiment.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// An existing arm would get another config.
    #[error(
        "{dir}: arm `{arm}` already ran with another config ({old}, now {new}); give the changed arm a new name, or use a new --out"
    )]
    ArmChanged {
        /// The folder.
        dir: String,
        /// The arm.
        arm: String,
        /// The recorded hash.
        old: String,
        /// The new hash.
        new: String,
    },
    /// The seed base changed (every run's seed would).
    #[error("{dir}: the experiment ran with seed_base {old}, not {new}; use a new --out")]
    SeedChanged {
        /// The folder.
        dir: String,
        /// The recorded seed base.
        old: u64,
        /// The new one.
        new: u64,
    },
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// Reads `DIR/experiment.toml`, if there is one.
pub fn read_recorded(dir: &Path) -> Result<Option<Recorded>, FolderError> {
    let p = dir.join(EXPERIMENT_FILE);
    let text = match std::fs::read_to_string(&p) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(FolderError::Io {
                path: p.display().to_string(),
                message: e.to_string(),
            });
        }
    };
    toml::from_str(&text)
        .map(Some)
        .map_err(|e| FolderError::Io {
            path: p.display().to_string(),
            message: format!("not an experiment record: {}", e.message()),
        })
}

/// The recorded hash of an arm's folder: from `DIR/<arm>/arm.toml` (the arm's resolved config).
fn arm_hash(dir: &Path, arm: &str) -> Option<String> {
    let text = std::fs::read_to_string(dir.join(arm).join(ARM_FILE)).ok()?;
    Config::from_toml(&text, ARM_FILE).ok().map(|c| c.hash())
}

/// Checks that `plan` may run in `dir` (new arms and more runs are fine; a changed arm or seed
/// base is not), then writes `experiment.toml` (the union of the recorded arms and the plan's,
/// with the larger run count) and each arm's `arm.toml`.
pub fn prepare(plan: &ExperimentPlan, dir: &Path) -> Result<PathBuf, FolderError> {
    let ds = dir.display().to_string();
    let old = read_recorded(dir)?;
    if let Some(o) = &old
        && o.seed_base != plan.seed_base
    {
        return Err(FolderError::SeedChanged {
            dir: ds,
            old: o.seed_base,
            new: plan.seed_base,
        });
    }
    for a in &plan.arms {
        let new = a.config.hash();
        let recorded = old
            .as_ref()
            .and_then(|o| {
                o.arms
                    .iter()
                    .position(|n| n == &a.name)
                    .map(|k| o.hashes[k].clone())
            })
            .or_else(|| arm_hash(dir, &a.name));
        if let Some(old) = recorded
            && old != new
        {
            return Err(FolderError::ArmChanged {
                dir: ds,
                arm: a.name.clone(),
                old,
                new,
            });
        }
    }
    let io = |p: &Path, e: std::io::Error| FolderError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    };
    let mut rec = old.unwrap_or(Recorded {
        arms: Vec::new(),
        hashes: Vec::new(),
        runs: 0,
        seed_base: plan.seed_base,
        control: None,
        alternatives: Vec::new(),
        description: None,
    });
    rec.alternatives.resize(rec.arms.len(), String::new());
    for a in &plan.arms {
        let alt = a
            .alternative
            .map(|x| match x {
                crate::Alternative::Greater => "greater",
                crate::Alternative::Less => "less",
                crate::Alternative::TwoSided => "two-sided",
            })
            .unwrap_or("")
            .to_string();
        match rec.arms.iter().position(|n| n == &a.name) {
            Some(k) => rec.alternatives[k] = alt,
            None => {
                rec.arms.push(a.name.clone());
                rec.hashes.push(a.config.hash());
                rec.alternatives.push(alt);
            }
        }
        let adir = dir.join(&a.name);
        std::fs::create_dir_all(&adir).map_err(|e| io(&adir, e))?;
        let p = adir.join(ARM_FILE);
        let text = format!(
            "# arm `{}` of the experiment in {} ({}); the config of its runs (run i: seed = run.seed + i)\n{}",
            a.name,
            ds,
            a.config.hash(),
            a.config.to_toml()
        );
        write_atomic(&p, text.as_bytes()).map_err(|e| io(&p, e))?;
    }
    rec.runs = rec.runs.max(plan.runs);
    if plan.control.is_some() {
        rec.control.clone_from(&plan.control);
    }
    if plan.description.is_some() {
        rec.description.clone_from(&plan.description);
    }
    let p = dir.join(EXPERIMENT_FILE);
    let text = toml::to_string(&rec).map_err(|e| FolderError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    })?;
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    write_atomic(&p, text.as_bytes()).map_err(|e| io(&p, e))?;
    Ok(p)
}
