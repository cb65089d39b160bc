//! One module per subcommand. Each exposes `Args` (clap) and `run(args) -> anyhow::Result<()>`.

pub mod compare;
pub mod config;
pub mod dct;
pub mod dct_view;
pub mod evolve;
pub mod replay;
pub mod report;
pub mod simulate;
pub mod slurm;
pub mod stats;
pub mod status;

/// Exit code for an error: a run stopped by a signal after checkpointing exits with
/// [`scope::EXIT_CHECKPOINTED`] so that schedulers can requeue it; everything else exits 1.
pub fn exit_code(err: &anyhow::Error) -> i32 {
    if err.downcast_ref::<scope::Interrupted>().is_some() {
        scope::EXIT_CHECKPOINTED
    } else {
        1
    }
}

use std::path::PathBuf;

use anyhow::Context;
use scope::config::{Config, TrialMode};

/// The config options shared by every command that runs experiments. Layers, each overriding
/// the one before: built-in defaults → `--preset` or `--config` → these flags.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ConfigArgs {
    /// A compiled-in preset: `paper` (the paper's protocol) or `quick` (minutes).
    #[arg(long, conflicts_with = "config")]
    pub preset: Option<String>,
    /// A TOML config file (any subset of the fields of `scope config show`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Seed of the run (for many runs: the base seed; run i uses seed + i).
    #[arg(long, visible_alias = "seed-base")]
    pub seed: Option<u64>,
    /// Generations after the initial population.
    #[arg(long)]
    pub generations: Option<u64>,
    /// Trial mode: `continuous` (the paper's: one robot, never reset) or `reset`.
    #[arg(long, value_parser = parse_mode)]
    pub mode: Option<TrialMode>,
    /// Checkpoint every this many generations.
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
}

fn parse_mode(s: &str) -> Result<TrialMode, String> {
    match s {
        "continuous" => Ok(TrialMode::Continuous),
        "reset" => Ok(TrialMode::Reset),
        _ => Err(format!("`{s}`: allowed are continuous, reset")),
    }
}

impl ConfigArgs {
    /// The resolved, validated config.
    pub fn resolve(&self) -> anyhow::Result<Config> {
        let mut cfg = match (&self.preset, &self.config) {
            (Some(p), _) => Config::preset(p)?,
            (None, Some(f)) => Config::from_file(f)?,
            (None, None) => Config::default(),
        };
        if let Some(s) = self.seed {
            cfg.run.seed = s;
        }
        if let Some(g) = self.generations {
            cfg.run.generations = g;
        }
        if let Some(m) = self.mode {
            cfg.sim.mode = m;
        }
        if let Some(c) = self.checkpoint_every {
            cfg.run.checkpoint_every = c;
        }
        cfg.validate().context("invalid config")?;
        Ok(cfg)
    }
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
