//! `scope physics-check`: compare a physics setting with a fine reference step on a fixed suite.

use std::path::PathBuf;

use anyhow::{Context, bail};
use scope::evolve::BestGenome;
use scope::physics_check::{self, CheckOptions};

/// Arguments of `scope physics-check`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A built-in preset as the base (paper, quick, physics-16ms, release); its [sim] table is checked.
    #[arg(long, value_name = "NAME")]
    preset: Option<String>,
    /// TOML config files layered over the preset, in order; their [sim] tables are checked.
    #[arg(long, value_name = "F.toml")]
    config: Vec<PathBuf>,
    /// The robot: a built-in model (mantis, mantis-16ms, quadruped) or your own MJCF file.
    #[arg(long, value_name = "M")]
    model: Option<PathBuf>,
    /// The physics step of the setting under test (s); must divide the 32 ms control step.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    physics_dt: Option<f64>,
    /// The fine reference step (s).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0.002,
        allow_negative_numbers = true
    )]
    reference_dt: f64,
    /// Random genomes per method (scope and raw). Their quartiles need many: at 100 per method
    /// even a 4 ms step fails against the 2 ms reference from sampling alone (docs/physics.md).
    #[arg(long, default_value_t = 1000)]
    genomes: usize,
    /// Seed of the random genomes.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Evolved genomes (best.json) to replay, instead of the reproduction's two built-in ones
    /// (docs/results/best-scope.json, best-raw.json). Repeatable.
    #[arg(long = "genome", value_name = "best.json")]
    genome_files: Vec<PathBuf>,
    /// Replay no evolved genome (for robots other than the Mantis).
    #[arg(long, conflicts_with = "genome_files")]
    no_genomes: bool,
    /// Allowed relative difference of the gait, height and random-genome quartiles.
    #[arg(long, default_value_t = 0.05)]
    tolerance: f64,
    /// Allowed relative difference of the evolved genomes (they saturate their clamps).
    #[arg(long, default_value_t = 0.10)]
    genome_tolerance: f64,
    /// Also compare the initial-population quantiles with the authors' released initial
    /// populations, within +-15%: on a held-out sample (--calibration-seeds) for the verdict,
    /// beside the selection sample kv was chosen on (seeds S+1..S+4; 800 evaluations).
    #[arg(long)]
    calibration: bool,
    /// The held-out calibration seeds, an inclusive range A-B (100 genomes x scope, raw each;
    /// the default 201-215 is 3000 evaluations). Must not overlap S..S+4.
    #[arg(long, value_name = "A-B", default_value = "201-215")]
    calibration_seeds: String,
    /// Threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Print the report as JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs `scope physics-check`; exits non-zero when a metric is outside its tolerance.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut cfg = super::layered_config(args.preset.as_deref(), &args.config)?;
    if let Some(m) = &args.model {
        cfg.sim.model = Some(m.clone());
    }
    if let Some(dt) = args.physics_dt {
        cfg.sim.physics_dt_s = dt;
    }
    cfg.sim.validate()?;
    let mut reference = cfg.sim.clone();
    reference.physics_dt_s = args.reference_dt;
    reference
        .validate()
        .with_context(|| format!("--reference-dt {}", args.reference_dt))?;
    // A model that does not load is one line, before any work starts.
    let robot = scope_sim::Simulator::new(&cfg.sim)?.robot().clone();
    let mantis = scope_sim::RobotLayout::load(&scope_sim::SimConfig::default())?;
    let mantis_shaped = (&robot.legs, &robot.roles) == (&mantis.legs, &mantis.roles);
    if args.calibration && !mantis_shaped {
        bail!(
            "--calibration: the authors' initial populations are the Mantis's; the robot {} has legs {}",
            robot.model,
            robot.legs.join(" ")
        );
    }
    for (name, v) in [
        ("--tolerance", args.tolerance),
        ("--genome-tolerance", args.genome_tolerance),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{name} = {v}: must be a finite number >= 0");
        }
    }
    if args.genomes == 0 || args.genomes > 100_000 {
        bail!("--genomes = {}: must be in 1..=100000", args.genomes);
    }
    let genomes = if args.no_genomes {
        Vec::new()
    } else if args.genome_files.is_empty() && !mantis_shaped {
        eprintln!(
            "physics-check: no evolved genomes replayed (the built-in ones are the Mantis's; give --genome for {})",
            robot.model
        );
        Vec::new()
    } else if args.genome_files.is_empty() {
        CheckOptions::builtin_genomes()?
    } else {
        args.genome_files
            .iter()
            .map(|p| {
                let name = p.display().to_string();
                BestGenome::read(p).map(|g| (name, g))
            })
            .collect::<Result<_, _>>()?
    };
    let opts = CheckOptions {
        reference_dt_s: args.reference_dt,
        genomes_per_method: args.genomes,
        seed: args.seed,
        genomes,
        tolerance: args.tolerance,
        genome_tolerance: args.genome_tolerance,
        calibration: args.calibration,
        held_out_seeds: seed_range(&args.calibration_seeds)?,
        jobs: super::jobs(args.jobs)?,
        ..CheckOptions::default()
    };
    eprintln!(
        "physics-check: {} trials at {} s and at the {} s reference, {} at a time",
        2 * args.genomes
            + 3
            + 3 * opts.genomes.len()
            + if args.calibration {
                200 * (opts.calibration_seeds + opts.held_out_seeds.len())
            } else {
                0
            },
        cfg.sim.effective_physics_dt_s(),
        args.reference_dt,
        opts.jobs
    );
    let report = physics_check::check(&cfg, &opts).context("physics-check")?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", physics_check::render_table(&report));
    }
    if !report.pass {
        let failed: Vec<&str> = report
            .metrics
            .iter()
            .filter(|m| !m.pass)
            .map(|m| m.name.as_str())
            .collect();
        bail!(
            "physics check failed: {} outside tolerance ({})",
            failed.len(),
            failed.join(", ")
        );
    }
    Ok(())
}

/// An inclusive seed range `A-B` (or a single seed `A`), at most 1000 seeds.
fn seed_range(text: &str) -> anyhow::Result<Vec<u64>> {
    let bad = || {
        anyhow::anyhow!(
            "--calibration-seeds = {text:?}: must be a range A-B of seeds with A <= B and at most 1000 seeds, e.g. 201-215"
        )
    };
    let (a, b) = text.split_once('-').unwrap_or((text, text));
    let (a, b): (u64, u64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if a > b || b - a >= 1000 {
        return Err(bad());
    }
    Ok((a..=b).collect())
}
