//! An experiment as data: a base config, arms as overlays, runs shared across arms.
//!
//! The experiment file (TOML, every table `deny_unknown_fields`):
//!
//! ```toml
//! [experiment]
//! preset = "quick"        # or config = "path.toml" (relative to this file): the base of every arm
//! runs = 10               # runs per arm; run i of every arm uses seed seed_base + i
//! seed_base = 1           # optional, default 1
//! generations = 1000      # optional override of the base's run.generations
//! control = "scope"       # the arm the others are tested against (optional)
//!
//! [[arm]]
//! name = "scope"
//!
//! [[arm]]
//! name = "raw"
//! config = { run = { method = "raw" } }
//! alternative = "less"    # optional: the direction the plan predicts (arm vs control)
//! ```
//!
//! An arm's config is any subset of the config schema, layered over the base
//! ([`crate::config::merge_tables`]): the preset or base file, then `generations`, then the
//! arm's table, then command-line overrides. Every arm's resolved config is validated before any
//! run starts; an error names the arm, the field, the value and what is allowed.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::Alternative;
use crate::config::{self, Config, ConfigError};

/// `[experiment]` of an experiment file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExperimentTable {
    /// A compiled-in preset as the base of every arm.
    #[serde(default)]
    pub preset: Option<String>,
    /// A config file as the base (relative to the experiment file); after the preset if both.
    #[serde(default)]
    pub config: Option<PathBuf>,
    /// Runs per arm.
    pub runs: usize,
    /// Seed of run 0 of every arm; run i uses `seed_base + i`.
    #[serde(default = "one")]
    pub seed_base: u64,
    /// Override of the base's `run.generations`.
    #[serde(default)]
    pub generations: Option<u64>,
    /// The arm the others are compared with.
    #[serde(default)]
    pub control: Option<String>,
    /// A line saying what the experiment is for (shown in the report).
    #[serde(default)]
    pub description: Option<String>,
}

fn one() -> u64 {
    1
}

/// `[[arm]]` of an experiment file.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmTable {
    /// Folder-safe, unique name.
    pub name: String,
    /// Overlay over the base config (any subset of the schema).
    #[serde(default)]
    pub config: Option<toml::Table>,
    /// The predicted direction vs the control (`greater`, `less`); the report tests both
    /// one-sided alternatives when it is not given and says which the data shows.
    #[serde(default)]
    pub alternative: Option<Alternative>,
    /// A line saying what the arm is.
    #[serde(default)]
    pub description: Option<String>,
}

/// An experiment file as written.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    /// The `[experiment]` table.
    pub experiment: ExperimentTable,
    /// The arms, in report order.
    #[serde(default, rename = "arm")]
    pub arms: Vec<ArmTable>,
}

/// One arm, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    /// The arm's name (its folder under the experiment folder).
    pub name: String,
    /// The resolved config of its runs (`run.seed` is the seed base; run i adds i).
    pub config: Config,
    /// The predicted direction vs the control, if stated.
    pub alternative: Option<Alternative>,
    /// What the arm is, if said.
    pub description: Option<String>,
}

/// A resolved experiment: arms × runs.
#[derive(Clone, Debug, PartialEq)]
pub struct ExperimentPlan {
    /// The arms, in report order.
    pub arms: Vec<Arm>,
    /// Runs per arm.
    pub runs: usize,
    /// Seed of run 0; run i of every arm uses `seed_base + i`.
    pub seed_base: u64,
    /// The control arm, if named.
    pub control: Option<String>,
    /// What the experiment is for.
    pub description: Option<String>,
}

/// One run of an experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct RunId {
    /// Index of its arm in [`ExperimentPlan::arms`].
    pub arm: usize,
    /// The arm's name.
    pub arm_name: String,
    /// Index within the arm (0-based).
    pub index: usize,
    /// Its seed.
    pub seed: u64,
    /// Its folder, `DIR/<arm>/run-<index>`.
    pub dir: PathBuf,
}

/// The seed of run `index`: `seed_base + index`, the same for every arm (paired runs) and in
/// `scope experiment run`, `scope compare` and their Slurm arrays.
pub fn run_seed(seed_base: u64, index: usize) -> u64 {
    seed_base.wrapping_add(index as u64)
}

/// Why an experiment file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The file could not be read.
    #[error("cannot read the experiment file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// A field of the file is wrong (syntax, unknown field, bad value).
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// What is wrong, on one line.
        message: String,
    },
    /// An arm's resolved config is invalid.
    #[error("{file}: arm `{arm}`: {source}")]
    Arm {
        /// The file.
        file: String,
        /// The arm.
        arm: String,
        /// The config error (names the field, value and what is allowed).
        source: ConfigError,
    },
}

/// Names that may be a folder of an experiment: ASCII letters, digits, `-`, `_`, `.`, not
/// starting with `.` or `-`, at most 64 characters, and not a file the experiment writes.
pub fn check_arm_name(name: &str) -> Result<(), String> {
    let ok_chars = name
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b));
    if name.is_empty() || name.len() > 64 || !ok_chars {
        return Err(format!(
            "name {name:?}: must be 1 to 64 of the characters A-Z a-z 0-9 - _ . (it is a folder name)"
        ));
    }
    if name.starts_with('.') || name.starts_with('-') {
        return Err(format!("name {name:?}: must not start with . or -"));
    }
    if ["logs", "report", "plots"].contains(&name) {
        return Err(format!(
            "name {name:?}: reserved for the experiment's own files"
        ));
    }
    Ok(())
}

/// Overrides from the command line, applied to every arm last.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Runs per arm instead of the file's.
    pub runs: Option<usize>,
    /// `run.generations` of every arm (replacing an arm's `run.evaluations` budget).
    pub generations: Option<u64>,
}

impl ExperimentPlan {
    /// Reads and resolves an experiment file (see the module docs); every arm is validated.
    pub fn from_file(path: &Path, over: &Overrides) -> Result<ExperimentPlan, PlanError> {
        let text = std::fs::read_to_string(path).map_err(|source| PlanError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let file = path.display().to_string();
        let parsed: ExperimentFile = toml::from_str(&text).map_err(|e| PlanError::File {
            file: file.clone(),
            message: one_line(&text, &e),
        })?;
        let base_dir = path.parent().unwrap_or(Path::new("."));
        ExperimentPlan::resolve(&parsed, base_dir, &file, over)
    }

    /// Resolves a parsed experiment; `base_dir` anchors a relative base `config` path and
    /// `file` names the source in errors.
    pub fn resolve(
        parsed: &ExperimentFile,
        base_dir: &Path,
        file: &str,
        over: &Overrides,
    ) -> Result<ExperimentPlan, PlanError> {
        let bad = |message: String| PlanError::File {
            file: file.to_string(),
            message,
        };
        let e = &parsed.experiment;
        let runs = over.runs.unwrap_or(e.runs);
        if runs == 0 {
            return Err(bad("experiment.runs = 0: must be at least 1".into()));
        }
        if parsed.arms.is_empty() {
            return Err(bad(
                "no [[arm]]: an experiment needs at least one arm (name = \"...\")".into(),
            ));
        }
        let mut layers = Vec::new();
        if let Some(p) = &e.preset {
            layers.push(
                config::preset_layer(p).map_err(|err| bad(format!("experiment.preset: {err}")))?,
            );
        }
        if let Some(c) = &e.config {
            let p = base_dir.join(c);
            let text =
                config::read_text(&p).map_err(|err| bad(format!("experiment.config: {err}")))?;
            layers.push((p.display().to_string(), text));
        }
        let mut base = Config::from_layers(&layers)
            .and_then(|c| c.to_table())
            .map_err(|err| bad(format!("the base config: {err}")))?;
        if let Some(g) = e.generations {
            let mut t = toml::Table::new();
            let mut run = toml::Table::new();
            run.insert("generations".into(), toml::Value::Integer(g as i64));
            t.insert("run".into(), toml::Value::Table(run));
            config::merge_tables(&mut base, &t);
        }
        let mut arms: Vec<Arm> = Vec::new();
        for a in &parsed.arms {
            check_arm_name(&a.name).map_err(|m| bad(format!("arm {m}")))?;
            if arms.iter().any(|x| x.name == a.name) {
                return Err(bad(format!(
                    "arm name {:?} is given twice (names must be unique: they are folders)",
                    a.name
                )));
            }
            let arm_err = |source: ConfigError| PlanError::Arm {
                file: file.to_string(),
                arm: a.name.clone(),
                source,
            };
            let mut t = base.clone();
            if let Some(over) = &a.config {
                // Parse the overlay on its own first, so unknown fields are named.
                Config::from_table(
                    {
                        let mut probe = toml::Table::new();
                        config::merge_tables(&mut probe, over);
                        probe
                    },
                    "its config",
                )
                .map_err(arm_err)?;
                config::merge_tables(&mut t, over);
            }
            let mut cfg = Config::from_table(t, "its config").map_err(arm_err)?;
            if let Some(g) = over.generations {
                // The override is a length in generations for every arm, so it replaces an
                // arm's evaluation budget too (a smoke test shortens every arm).
                cfg.run.generations = g;
                cfg.run.evaluations = None;
            }
            cfg.run.seed = e.seed_base;
            // Every check, the robot's included: a bad arm is refused before any run starts.
            crate::setup::RunSetup::resolve(&cfg).map_err(arm_err)?;
            arms.push(Arm {
                name: a.name.clone(),
                config: cfg,
                alternative: a.alternative,
                description: a.description.clone(),
            });
        }
        if let Some(c) = &e.control
            && !arms.iter().any(|a| &a.name == c)
        {
            return Err(bad(format!(
                "experiment.control = {c:?}: must name one of the arms ({})",
                arms.iter()
                    .map(|a| a.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        Ok(ExperimentPlan {
            arms,
            runs,
            seed_base: e.seed_base,
            control: e.control.clone(),
            description: e.description.clone(),
        })
    }

    /// Every run, interleaved across arms (run 0 of each arm, then run 1, …) so that the arms
    /// progress together and a partial experiment is still balanced.
    pub fn run_ids(&self, root: &Path) -> Vec<RunId> {
        (0..self.runs)
            .flat_map(|index| {
                self.arms.iter().enumerate().map(move |(k, a)| RunId {
                    arm: k,
                    arm_name: a.name.clone(),
                    index,
                    seed: run_seed(self.seed_base, index),
                    dir: root.join(&a.name).join(format!("run-{index}")),
                })
            })
            .collect()
    }

    /// The config of one run: its arm's with `run.seed = seed_base + index`.
    pub fn run_config(&self, id: &RunId) -> Config {
        let mut c = self.arms[id.arm].config.clone();
        c.run.seed = id.seed;
        c
    }

    /// Evaluations one run of arm `k` does: its budget if it has one, population + 2 per
    /// generation for the SSGA, λ per generation for an ES (λ from the genome, so the arm is
    /// resolved for its robot), `qd.batch` per batch for MAP-Elites.
    pub fn evaluations_per_run(&self, k: usize) -> u64 {
        let c = &self.arms[k].config;
        if let Some(e) = c.run.evaluations {
            return e;
        }
        let genes = match c.optimizer.algorithm {
            // The GA's and MAP-Elites' batches do not depend on the genome.
            scope_evo::Algorithm::Ssga | scope_evo::Algorithm::MapElites => 2,
            _ => crate::setup::RunSetup::resolve(c).map_or(2, |s| s.size.genes),
        };
        let (first, per) = crate::setup::batch_sizes(c, genes);
        first + per * c.run.generations
    }

    /// Evaluations of the whole experiment.
    pub fn evaluations_total(&self) -> u64 {
        (0..self.arms.len())
            .map(|k| self.evaluations_per_run(k) * self.runs as u64)
            .sum()
    }

    /// The arm called `name`.
    pub fn arm(&self, name: &str) -> Option<&Arm> {
        self.arms.iter().find(|a| a.name == name)
    }
}

/// A TOML error on one line with its line number.
fn one_line(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    match e.span() {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            let src = text.lines().nth(line - 1).unwrap_or("").trim();
            format!("line {line} (`{src}`): {msg}")
        }
        None => msg,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Result<ExperimentPlan, PlanError> {
        let parsed: ExperimentFile = toml::from_str(text).map_err(|e| PlanError::File {
            file: "x.toml".into(),
            message: one_line(text, &e),
        })?;
        ExperimentPlan::resolve(&parsed, Path::new("."), "x.toml", &Overrides::default())
    }

    #[test]
    fn arms_are_overlays_on_the_base_with_shared_seeds() {
        let p = plan(
            r#"
[experiment]
preset = "quick"
runs = 3
seed_base = 10
generations = 7
control = "scope"

[[arm]]
name = "scope"

[[arm]]
name = "raw"
config = { run = { method = "raw" } }

[[arm]]
name = "k6x3"
config = { compression = { k2 = 3 }, ga = { mutation_rate = 0.01 } }
"#,
        )
        .unwrap();
        assert_eq!(p.arms.len(), 3);
        assert_eq!(p.arms[1].config.run.method, crate::config::Method::Raw);
        assert_eq!(p.arms[2].config.compression.k2, 3);
        assert_eq!(p.arms[2].config.ga.mutation_rate, 0.01);
        // The base (quick preset + generations) reaches every arm; the rest stays default.
        for a in &p.arms {
            assert_eq!(a.config.run.generations, 7);
            assert_eq!(a.config.run.checkpoint_every, 50);
            assert_eq!(a.config.ga.population, 100);
        }
        let ids = p.run_ids(Path::new("/d"));
        assert_eq!(ids.len(), 9);
        assert_eq!(
            ids.iter()
                .map(|r| (r.arm_name.as_str(), r.index, r.seed))
                .take(4)
                .collect::<Vec<_>>(),
            [
                ("scope", 0, 10),
                ("raw", 0, 10),
                ("k6x3", 0, 10),
                ("scope", 1, 11)
            ]
        );
        assert_eq!(ids[4].dir, PathBuf::from("/d/raw/run-1"));
        assert_eq!(p.run_config(&ids[4]).run.seed, 11);
        assert_eq!(p.evaluations_per_run(0), 100 + 14);
    }

    #[test]
    fn errors_name_the_arm_the_field_and_the_value() {
        let base = "[experiment]\npreset = \"quick\"\nruns = 2\n";
        for (arms, want) in [
            (
                "[[arm]]\nname = \"a\"\nconfig = { compression = { k2 = 999 } }\n",
                "arm `a`: compression.k2 = 999: must be between 1 and 450",
            ),
            (
                "[[arm]]\nname = \"a\"\nconfig = { run = { methd = \"raw\" } }\n",
                "arm `a`",
            ),
            (
                "[[arm]]\nname = \"a b\"\n",
                "arm name \"a b\": must be 1 to 64 of the characters",
            ),
            (
                "[[arm]]\nname = \"a\"\n[[arm]]\nname = \"a\"\n",
                "given twice",
            ),
            ("", "no [[arm]]"),
            (
                "[[arm]]\nname = \"a\"\nconfig = { run = { method = \"dct9\" } }\n",
                "arm `a`",
            ),
        ] {
            let msg = plan(&format!("{base}{arms}")).unwrap_err().to_string();
            assert!(msg.contains(want), "{arms}: {msg}");
            assert!(!msg.contains('\n'), "{msg}");
        }
        let msg = plan("[experiment]\nruns = 1\ncontrol = \"x\"\n[[arm]]\nname = \"a\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("experiment.control = \"x\": must name one of the arms (a)"),
            "{msg}"
        );
        let msg = plan("[experiment]\nruns = 1\nfoo = 2\n[[arm]]\nname = \"a\"\n")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("x.toml: line 3"), "{msg}");
    }
}
