//! A suite of conditions (`suites/*.toml`): named `sim` overlays, each merged over the config
//! of the genome it tests, like an experiment's arms over its base.
//!
//! ```toml
//! [suite]
//! trials = 5                # per (genome, condition) with anything random; seeds 1..=5
//! control = "scope"         # optional: the arm the report tests the others against
//! reference = "flat"        # optional (default "flat"): what retained distance divides by
//! description = "…"         # optional
//!
//! [[condition]]
//! name = "flat"
//!
//! [[condition]]
//! name = "push-100n"
//! source = "humanoid push recovery: 100 N for 0.2 s"   # optional: where it comes from
//! sim = { push = { force_n = 100, duration_s = 0.2, first_s = 5.0, every_s = 5.0 } }
//! ```
//!
//! Every trial is a reset-mode trial (the suite sets `sim.mode = "reset"`). A condition with
//! nothing random in it (no random push direction, no `sim.randomize`, no sensor noise) gives
//! the same trial every time, so it runs once; the others run `trials` times, trial `t` with
//! its world's streams seeded from `t`, the same for every genome (paired conditions).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::{Config, ConfigError, merge_tables};
use crate::experiment::plan::check_arm_name;

/// Why a suite cannot be used: one line naming the condition and the field.
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    /// The file could not be read.
    #[error("cannot read suite {path}: {source}")]
    Io {
        /// The path given.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The suite itself is wrong (syntax, unknown field, empty, a duplicate name).
    #[error("suite {source_name}: {message}")]
    Invalid {
        /// The file the suite came from.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// A condition's overlay does not make a valid config for a genome.
    #[error("suite {source_name}: condition {condition:?}: {message}")]
    Condition {
        /// The file the suite came from.
        source_name: String,
        /// The condition's name.
        condition: String,
        /// What is wrong (the field, the value, what is allowed).
        message: String,
    },
}

/// `[suite]`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SuiteTable {
    /// Trials per (genome, condition) with anything random in it.
    #[serde(default = "five")]
    pub trials: usize,
    /// The arm the report tests the others against.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<String>,
    /// The condition that retained distance divides by (default `flat`).
    #[serde(default = "flat")]
    pub reference: String,
    /// What the suite is for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
}

fn five() -> usize {
    5
}

fn flat() -> String {
    "flat".into()
}

/// `[[condition]]`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// Unique, folder-safe name.
    pub name: String,
    /// The overlay over the genome's `[sim]` (any subset of its fields; empty = as evolved).
    #[serde(default)]
    pub sim: toml::Table,
    /// Where the condition comes from (a paper, a benchmark).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// A line saying what it is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
}

/// A suite as written.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Suite {
    /// `[suite]`.
    pub suite: SuiteTable,
    /// The conditions, in report order.
    #[serde(rename = "condition", default)]
    pub conditions: Vec<Condition>,
    /// The file it came from (for messages; not part of the file).
    #[serde(skip)]
    pub source_name: String,
}

/// Most trials per (genome, condition).
pub const MAX_TRIALS: usize = 1000;

impl Suite {
    /// Reads and checks a suite file.
    pub fn from_file(path: &Path) -> Result<Suite, SuiteError> {
        let text = std::fs::read_to_string(path).map_err(|source| SuiteError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Suite::from_toml(&text, &path.display().to_string())
    }

    /// Parses and checks a suite's text (`source_name` is for messages).
    pub fn from_toml(text: &str, source_name: &str) -> Result<Suite, SuiteError> {
        let invalid = |message: String| SuiteError::Invalid {
            source_name: source_name.into(),
            message,
        };
        check_condition_keys(text).map_err(invalid)?;
        let mut s: Suite = toml::from_str(text)
            .map_err(|e| invalid(e.message().split_whitespace().collect::<Vec<_>>().join(" ")))?;
        s.source_name = source_name.into();
        if s.conditions.is_empty() {
            return Err(invalid(
                "no [[condition]]: a suite needs at least one".into(),
            ));
        }
        if !(1..=MAX_TRIALS).contains(&s.suite.trials) {
            return Err(invalid(format!(
                "suite.trials = {}: must be in 1..={MAX_TRIALS}",
                s.suite.trials
            )));
        }
        for (k, c) in s.conditions.iter().enumerate() {
            check_arm_name(&c.name).map_err(|e| invalid(format!("condition {e}")))?;
            if s.conditions[..k].iter().any(|d| d.name == c.name) {
                return Err(invalid(format!(
                    "condition {:?} is given twice: names must be unique",
                    c.name
                )));
            }
        }
        if !s.conditions.iter().any(|c| c.name == s.suite.reference) {
            return Err(invalid(format!(
                "suite.reference = {:?}: no condition has that name (retained distance divides by it)",
                s.suite.reference
            )));
        }
        Ok(s)
    }

    /// Keeps only the conditions whose names match one of `patterns` (`*` matches any run of
    /// characters: `push-*`, `*-missing`), and the reference, which retained distance divides
    /// by. A pattern that matches no condition is an error listing the names.
    pub fn select(&mut self, patterns: &[String]) -> Result<(), SuiteError> {
        if let Some(p) = patterns
            .iter()
            .find(|p| !self.conditions.iter().any(|c| wildcard(p, &c.name)))
        {
            return Err(SuiteError::Invalid {
                source_name: self.source_name.clone(),
                message: format!(
                    "--conditions {p}: matches no condition (the suite has {})",
                    self.conditions
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
        }
        let reference = self.suite.reference.clone();
        self.conditions
            .retain(|c| c.name == reference || patterns.iter().any(|p| wildcard(p, &c.name)));
        Ok(())
    }

    /// The config a condition gives a genome evolved under `base`: `base` (its robot, physics,
    /// ground) with the condition's `sim` overlay merged in and reset-mode trials. A
    /// `sim.randomize` the genome was evolved under is not carried over: a condition is one
    /// fixed test world (it may set its own `randomize`). The error names the condition and
    /// the field.
    pub fn condition_config(&self, base: &Config, cond: &Condition) -> Result<Config, SuiteError> {
        let err = |e: ConfigError| SuiteError::Condition {
            source_name: self.source_name.clone(),
            condition: cond.name.clone(),
            message: e.to_string(),
        };
        let mut t = base.to_table().map_err(err)?;
        if let Some(toml::Value::Table(sim)) = t.get_mut("sim") {
            sim.remove("randomize");
        }
        let mut over = toml::Table::new();
        let mut sim = cond.sim.clone();
        sim.insert("mode".into(), toml::Value::String("reset".into()));
        // As `SimConfig::set_mode`: a reset trial is measured over its own window.
        sim.insert("window".into(), toml::Value::String("trial".into()));
        over.insert("sim".into(), toml::Value::Table(sim));
        merge_tables(&mut t, &over);
        let cfg = Config::from_table(t, &format!("condition {}", cond.name)).map_err(err)?;
        cfg.validate().map_err(err)?;
        cfg.sim.validate().map_err(|e| SuiteError::Condition {
            source_name: self.source_name.clone(),
            condition: cond.name.clone(),
            message: e.to_string(),
        })?;
        Ok(cfg)
    }
}

/// The keys a `[[condition]]` may have.
const CONDITION_KEYS: [&str; 4] = ["name", "sim", "source", "description"];

/// An unknown key in a `[[condition]]`, named with its condition (serde's own message names
/// only the key, which in a suite of 46 conditions does not say where it is).
fn check_condition_keys(text: &str) -> Result<(), String> {
    // A text that does not parse is left to serde, whose message has the syntax error.
    let Ok(t) = text.parse::<toml::Table>() else {
        return Ok(());
    };
    let Some(toml::Value::Array(conds)) = t.get("condition") else {
        return Ok(());
    };
    for (k, c) in conds.iter().enumerate() {
        let Some(c) = c.as_table() else { continue };
        if let Some(key) = c.keys().find(|key| !CONDITION_KEYS.contains(&key.as_str())) {
            let which = match c.get("name").and_then(|n| n.as_str()) {
                Some(n) => format!("condition {n:?}"),
                None => format!("condition {} (no name)", k + 1),
            };
            return Err(format!(
                "{which}: unknown field `{key}` (allowed: {})",
                CONDITION_KEYS.join(", ")
            ));
        }
    }
    Ok(())
}

/// Whether `name` matches `pattern`, in which `*` stands for any run of characters.
pub fn wildcard(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !name.starts_with(first) || name.len() < first.len() + last.len() || !name.ends_with(last) {
        return false;
    }
    let mut rest = &name[first.len()..name.len() - last.len()];
    for mid in &parts[1..parts.len() - 1] {
        match rest.find(mid) {
            Some(i) => rest = &rest[i + mid.len()..],
            None => return false,
        }
    }
    true
}

/// Whether trials of `sim` can differ from one another ([`scope_sim::SimConfig::is_random`]).
pub fn is_random(sim: &scope_sim::SimConfig) -> bool {
    sim.is_random()
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = r#"
[suite]
trials = 3
[[condition]]
name = "flat"
[[condition]]
name = "push-100n"
sim = { push = { force_n = 100, duration_s = 0.2, first_s = 5.0, every_s = 5.0 } }
[[condition]]
name = "rm-missing"
sim = { damage = [ { leg = "RM", kind = "missing" } ] }
"#;

    #[test]
    fn a_condition_is_its_overlay_over_the_genome_config_in_reset_mode() {
        let s = Suite::from_toml(OK, "t.toml").unwrap();
        assert_eq!(s.suite.trials, 3);
        assert_eq!(s.suite.reference, "flat");
        let base = Config::default();
        let flat = s.condition_config(&base, &s.conditions[0]).unwrap();
        assert_eq!(flat.sim.mode, scope_sim::TrialMode::Reset);
        let mut expect = base.clone();
        expect.sim.mode = scope_sim::TrialMode::Reset;
        assert_eq!(flat, expect);
        let push = s.condition_config(&base, &s.conditions[1]).unwrap();
        assert_eq!(push.sim.push.as_ref().unwrap().force_n, Some(100.0));
        assert!(is_random(&push.sim));
        assert!(!is_random(&flat.sim));
        let missing = s.condition_config(&base, &s.conditions[2]).unwrap();
        assert_eq!(missing.sim.damage[0].kind, scope_sim::DamageKind::Missing);
        assert!(!is_random(&missing.sim));
    }

    #[test]
    fn a_release_genome_is_evaluated_in_reset_mode_over_its_own_trial() {
        // A genome evolved under `release` (hand-over windows, continuous mode): its conditions
        // are reset-mode trials, so the window becomes the trial's own, and nothing else moves.
        let s = Suite::from_toml(OK, "t.toml").unwrap();
        let base = Config::preset("release").unwrap();
        let flat = s.condition_config(&base, &s.conditions[0]).unwrap();
        assert_eq!(flat.sim.window, scope_sim::Window::Trial);
        let mut expect = base.clone();
        expect.sim.set_mode(scope_sim::TrialMode::Reset);
        assert_eq!(flat, expect);
        assert_eq!(flat.sim.coxa_sign, scope_sim::CoxaSign::Release);
        assert_eq!(flat.sim.history_layout, scope_sim::HistoryLayout::Release);
    }

    #[test]
    fn a_condition_keeps_the_genomes_robot_and_physics_and_drops_its_randomize() {
        let s = Suite::from_toml(OK, "t.toml").unwrap();
        let mut base = Config::default();
        base.sim.model = Some("quadruped".into());
        base.sim.servo_p = 12.5;
        base.sim.mode = scope_sim::TrialMode::Reset;
        base.sim.randomize = Some(scope_sim::Randomize {
            friction_scale: Some([0.5, 1.25]),
            ..scope_sim::Randomize::default()
        });
        let flat = s.condition_config(&base, &s.conditions[0]).unwrap();
        let mut expect = base.clone();
        expect.sim.randomize = None;
        assert_eq!(flat, expect);
        let push = s.condition_config(&base, &s.conditions[1]).unwrap();
        assert_eq!(
            push.sim.model.as_deref(),
            Some(std::path::Path::new("quadruped"))
        );
        assert_eq!(
            (push.sim.servo_p, push.sim.randomize.is_none()),
            (12.5, true)
        );
    }

    #[test]
    fn wildcards_match_like_a_shell_and_a_selection_keeps_the_reference() {
        for (p, n, want) in [
            ("push-*", "push-50n", true),
            ("push-*", "kick-0.5", false),
            ("*-missing", "rm-lm-missing", true),
            ("r*-m*g", "rm-lm-missing", true),
            ("r*-m*g", "rm-shortened", false),
            ("flat", "flat", true),
            ("fla", "flat", false),
            ("*", "anything", true),
            ("a*a", "a", false),
        ] {
            assert_eq!(wildcard(p, n), want, "{p} vs {n}");
        }
        let mut s = Suite::from_toml(OK, "t.toml").unwrap();
        s.select(&["push-*".into()]).unwrap();
        let names: Vec<&str> = s.conditions.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["flat", "push-100n"]);
        let e = s.select(&["kick-*".into()]).unwrap_err().to_string();
        assert!(
            e.contains("--conditions kick-*") && e.contains("push-100n"),
            "{e}"
        );
    }

    #[test]
    fn bad_suites_are_one_line_errors_naming_condition_and_field() {
        let e = |t: &str| match Suite::from_toml(t, "s.toml") {
            Err(e) => e.to_string(),
            Ok(s) => {
                let base = Config::default();
                s.conditions
                    .iter()
                    .find_map(|c| s.condition_config(&base, c).err())
                    .map(|e| e.to_string())
                    .unwrap_or_default()
            }
        };
        let m = e("[suite]\n");
        assert!(m.contains("no [[condition]]"), "{m}");
        let m = e(&OK.replace("rm-missing", "flat"));
        assert!(m.contains("\"flat\" is given twice"), "{m}");
        let m = e(&OK.replace("force_n = 100", "force_n = -5"));
        assert!(
            m.contains("condition \"push-100n\"") && m.contains("sim.push.force_n = -5"),
            "{m}"
        );
        let m = e(&OK.replace("force_n = 100", "forse_n = 100"));
        assert!(
            m.contains("condition \"push-100n\"") && m.contains("forse_n"),
            "{m}"
        );
        let m = e(&OK.replace("sim = { damage", "simm = { damage"));
        assert!(
            m.contains("condition \"rm-missing\": unknown field `simm`")
                && m.contains("allowed: name, sim, source, description"),
            "{m}"
        );
        let m = e(&OK.replace("name = \"flat\"", "nme = \"flat\""));
        assert!(
            m.contains("condition 1 (no name): unknown field `nme`"),
            "{m}"
        );
        let m = e(&OK.replace("name = \"flat\"", "name = \"level\""));
        assert!(m.contains("suite.reference = \"flat\""), "{m}");
        let m = e(&OK.replace("trials = 3", "trials = 0"));
        assert!(m.contains("suite.trials = 0"), "{m}");
        let m = e(&OK.replace("trials = 3", "trails = 3"));
        assert!(m.contains("trails"), "{m}");
        assert!(!m.contains('\n'));
    }
}
