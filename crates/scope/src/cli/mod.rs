//! One module per subcommand. Each exposes `Args` (clap) and `run(args) -> anyhow::Result<()>`.

pub mod adapt;
pub mod compare;
pub mod config;
pub mod dct;
pub mod dct_view;
pub mod evaluate;
pub mod evolve;
pub mod experiment;
pub mod export;
pub mod import;
pub mod optimize;
pub mod physics_check;
pub mod replay;
pub mod report;
pub mod simulate;
pub mod slurm;
pub mod stats;
pub mod status;

/// Exit code for an error: a run (or an evaluation) stopped by a signal after checkpointing
/// (syncing its journal) exits with [`scope::EXIT_CHECKPOINTED`] so that schedulers can requeue
/// it; everything else exits 1.
pub fn exit_code(err: &anyhow::Error) -> i32 {
    let evaluation = matches!(
        err.downcast_ref::<scope::robustness::RobustnessError>(),
        Some(scope::robustness::RobustnessError::Interrupted { .. })
    );
    if err.downcast_ref::<scope::Interrupted>().is_some() || evaluation {
        scope::EXIT_CHECKPOINTED
    } else {
        1
    }
}

/// The error and its causes on one line, joined by ": ", each cause said once: a cause whose
/// text the line already ends with (a `thiserror` message that prints its own `source` last,
/// which anyhow's chain then prints again) is skipped.
pub fn one_line(err: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if text.is_empty() || line.ends_with(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}

#[cfg(test)]
mod tests {
    #[derive(Debug, thiserror::Error)]
    #[error("arm `a`: {source}")]
    struct Outer {
        source: std::io::Error,
    }

    #[test]
    fn a_cause_printed_by_its_parent_is_said_once() {
        let io = std::io::Error::other("unknown field `methd`");
        let err = anyhow::Error::new(Outer { source: io }).context("plan.toml");
        assert_eq!(
            super::one_line(&err),
            "plan.toml: arm `a`: unknown field `methd`"
        );
        // Causes the parent does not print still appear, in order.
        let err = anyhow::anyhow!("inner").context("middle").context("outer");
        assert_eq!(super::one_line(&err), "outer: middle: inner");
    }
}

use std::path::PathBuf;

use anyhow::Context;
use scope::config::{Config, TrialMode};

/// The config options shared by every command that runs experiments. Layers, each overriding
/// the one before: built-in defaults → `--preset` → each `--config` file in order → these
/// flags.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ConfigArgs {
    /// A compiled-in preset: `paper` (the paper's protocol), `quick` (minutes),
    /// `physics-16ms` (the first reproduction's physics) or `release` (`paper` with the
    /// authors' release's coxa sign, history layout and hand-over window).
    #[arg(long)]
    pub preset: Option<String>,
    /// A TOML config file (any subset of the fields of `scope config show`), layered over the
    /// preset; repeatable, later files win.
    #[arg(long)]
    pub config: Vec<PathBuf>,
    /// Seed of the run (for many runs: the base seed; run i uses seed + i).
    #[arg(long, visible_alias = "seed-base")]
    pub seed: Option<u64>,
    /// Generations after the initial population.
    #[arg(long)]
    pub generations: Option<u64>,
    /// Trial mode: `continuous` (the paper's: one robot, never reset) or `reset` (which also
    /// sets sim.window = "trial": a reset trial has no predecessor to hand over from).
    #[arg(long, value_parser = parse_mode)]
    pub mode: Option<TrialMode>,
    /// Checkpoint every this many generations.
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// The robot (sim.model): a built-in model (mantis, mantis-16ms, quadruped) or your own
    /// legged robot's MJCF file (docs/robots.md).
    #[arg(long, value_name = "MODEL")]
    pub model: Option<PathBuf>,
    /// The ground (sim.terrain) with a kind's documented defaults: flat, rough, slope, steps
    /// (docs/robots.md); other parameters go in a [sim.terrain] table of a --config file.
    #[arg(long, value_name = "KIND", value_parser = parse_terrain)]
    pub terrain: Option<scope_sim::Terrain>,
}

/// `n` and the noun, plural unless n = 1 ("1 arm", "3 arms").
pub fn count(n: usize, noun: &str) -> String {
    format!("{n} {noun}{}", if n == 1 { "" } else { "s" })
}

/// Parses `--terrain KIND` into the kind's documented defaults.
pub fn parse_terrain(s: &str) -> Result<scope_sim::Terrain, String> {
    scope_sim::Terrain::named(s)
        .map_err(|_| format!("`{s}`: allowed are flat, rough, slope, steps"))
}

/// The config of a preset (if any) and config files layered in order over the defaults
/// ([`Config::from_layers`]). Not validated.
pub fn layered_config(preset: Option<&str>, files: &[PathBuf]) -> anyhow::Result<Config> {
    let mut layers = Vec::new();
    if let Some(p) = preset {
        layers.push(scope::config::preset_layer(p)?);
    }
    for f in files {
        layers.push((f.display().to_string(), scope::config::read_text(f)?));
    }
    Ok(Config::from_layers(&layers)?)
}

fn parse_mode(s: &str) -> Result<TrialMode, String> {
    match s {
        "continuous" => Ok(TrialMode::Continuous),
        "reset" => Ok(TrialMode::Reset),
        _ => Err(format!("`{s}`: allowed are continuous, reset")),
    }
}

impl ConfigArgs {
    /// The layered config, checked field by field and for its robot ([`scope::RunSetup`]:
    /// a block larger than the history, a genome the GA cannot cut), so that a command refuses
    /// it before it writes anything.
    pub fn resolve(&self) -> anyhow::Result<Config> {
        let mut cfg = layered_config(self.preset.as_deref(), &self.config)?;
        if let Some(s) = self.seed {
            cfg.run.seed = s;
        }
        if let Some(g) = self.generations {
            cfg.run.generations = g;
        }
        if let Some(m) = self.mode {
            cfg.sim.set_mode(m);
        }
        if let Some(c) = self.checkpoint_every {
            cfg.run.checkpoint_every = c;
        }
        if let Some(m) = &self.model {
            cfg.sim.model = Some(m.clone());
        }
        if let Some(t) = &self.terrain {
            cfg.sim.terrain = t.clone();
        }
        scope::RunSetup::resolve(&cfg).context("invalid config")?;
        Ok(cfg)
    }
}

/// Reports how a queue of runs ended (`what`: `compare`, `experiment`) and turns it into the
/// command's result: an [`scope::Interrupted`] error when runs were stopped by a signal (exit
/// code 75), an error naming the first failure, or `Ok` when every run finished.
pub fn queue_result(
    what: &str,
    outcome: &scope::experiment::QueueOutcome,
    runs: usize,
    started: std::time::Instant,
    stop: &std::sync::atomic::AtomicUsize,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    eprintln!(
        "{what}: {} finished, {} failed, {} stopped in {:.1} s",
        outcome.finished.len(),
        outcome.failed.len(),
        outcome.stopped.len(),
        started.elapsed().as_secs_f64()
    );
    if !outcome.stopped.is_empty() {
        let sig = stop.load(std::sync::atomic::Ordering::SeqCst);
        return Err(anyhow::Error::new(scope::Interrupted {
            signal: scope::evolve::signal_name(sig),
            checkpoint: out.display().to_string(),
        }));
    }
    if let Some((id, err)) = outcome.failed.first() {
        anyhow::bail!(
            "{} of {runs} runs failed (first: {}: {err})",
            outcome.failed.len(),
            id.dir.display(),
        );
    }
    Ok(())
}

/// Writes the report of the tree `out`, prints its warnings and summary, and says where it is.
pub fn write_report(
    what: &str,
    out: &std::path::Path,
    opts: &scope::report::ReportOptions,
) -> anyhow::Result<()> {
    let (rep, files) = scope::report::write_report(out, opts).context("report")?;
    for w in &rep.warnings {
        eprintln!("warning: {w}");
    }
    report::print_summary(&rep);
    eprintln!("{what}: report -> {}", files.markdown.display());
    Ok(())
}

/// Parses `--methods scope,raw` (already split at commas by clap), refusing duplicates.
pub fn parse_methods(names: &[String]) -> anyhow::Result<Vec<scope::config::Method>> {
    let mut out = Vec::new();
    for n in names {
        let m = scope::config::Method::parse(n).context("--methods")?;
        if out.contains(&m) {
            anyhow::bail!("--methods: `{n}` is given twice");
        }
        out.push(m);
    }
    if out.is_empty() {
        anyhow::bail!("--methods: give at least one of scope, raw");
    }
    Ok(out)
}

/// The threads `--jobs` asks for: all the machine's cores when absent, an error for 0.
pub fn jobs(arg: Option<usize>) -> anyhow::Result<usize> {
    match arg {
        Some(0) => anyhow::bail!("--jobs = 0: must be at least 1"),
        Some(j) => Ok(j),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

/// Registers SIGINT, SIGTERM and SIGUSR1: the first sets the returned flag to the signal's
/// number (runs checkpoint and stop at their next batch boundary); a second SIGINT or SIGTERM
/// exits at once.
pub fn stop_flag() -> anyhow::Result<std::sync::Arc<std::sync::atomic::AtomicUsize>> {
    use signal_hook::consts::{SIGINT, SIGTERM, SIGUSR1};
    use std::sync::atomic::{AtomicBool, AtomicUsize};
    let flag = std::sync::Arc::new(AtomicUsize::new(0));
    let armed = std::sync::Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        // Order matters: the conditional shutdown sees `armed` as it was before this delivery.
        signal_hook::flag::register_conditional_shutdown(sig, 130, armed.clone())?;
        signal_hook::flag::register(sig, armed.clone())?;
    }
    for sig in [SIGINT, SIGTERM, SIGUSR1] {
        signal_hook::flag::register_usize(sig, flag.clone(), sig as usize)?;
    }
    Ok(flag)
}
