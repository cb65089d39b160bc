//! `scope experiment run|slurm|show`: experiments with any number of arms (an experiment file:
//! a base config, arms as overlays; `scope::experiment`).

use std::path::PathBuf;

use anyhow::Context;

use scope::experiment::{self, ExperimentPlan, Overrides};

use super::compare::Bars;

/// Subcommands of `scope experiment`.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Run every arm × run of an experiment file, J at a time, resumable, then the report.
    Run(RunArgs),
    /// Write (and optionally submit) Slurm job arrays for the same runs.
    Slurm(SlurmArgs),
    /// Print the resolved arms of an experiment file: genes, evaluations, config hash.
    Show(ShowArgs),
}

/// What selects and overrides the plan, shared by the subcommands.
#[derive(clap::Args, Clone, Debug)]
pub struct PlanArgs {
    /// The experiment file (TOML; see docs/experiments.md).
    pub file: PathBuf,
    /// Runs per arm instead of the file's `runs`.
    #[arg(long)]
    pub runs: Option<usize>,
    /// Generations of every arm instead of the file's (and the base's); replaces an arm's
    /// evaluation budget too.
    #[arg(long)]
    pub generations: Option<u64>,
}

impl PlanArgs {
    fn plan(&self) -> anyhow::Result<ExperimentPlan> {
        Ok(ExperimentPlan::from_file(
            &self.file,
            &Overrides {
                runs: self.runs,
                generations: self.generations,
            },
        )?)
    }
}

/// Arguments of `scope experiment run`.
#[derive(clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    /// The experiment folder: DIR/<arm>/run-<i>/.
    #[arg(long)]
    pub out: PathBuf,
    /// Runs at a time (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Do not write the report at the end.
    #[arg(long)]
    pub no_report: bool,
    /// Run only these arms (comma-separated), into the same tree with the same seeds: a stage
    /// of a larger experiment. The tree records the whole experiment.
    #[arg(long, value_delimiter = ',')]
    pub arms: Vec<String>,
}

/// Arguments of `scope experiment show`.
#[derive(clap::Args)]
pub struct ShowArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
}

/// Arguments of `scope experiment slurm`.
#[derive(clap::Args)]
pub struct SlurmArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    /// The experiment folder: DIR/<arm>/run-<i>/ and the batch scripts.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub slurm: super::slurm::JobArgs,
}

/// Runs `scope experiment`.
pub fn run(cmd: Command) -> anyhow::Result<()> {
    match cmd {
        Command::Run(a) => run_local(a),
        Command::Slurm(a) => run_slurm(a),
        Command::Show(a) => show(a),
    }
}

fn show(a: ShowArgs) -> anyhow::Result<()> {
    let plan = a.plan.plan()?;
    println!(
        "{:<22} {:<18} {:>6} {:>7} {:>7} {:>12}  config",
        "arm", "method/optimizer", "inputs", "genes", "active", "evals/run"
    );
    for (k, arm) in plan.arms.iter().enumerate() {
        // An energy-chosen block is chosen by probing the robot's first control cycle.
        let size = Some(scope::RunSetup::resolve(&arm.config)?.size);
        let c = &arm.config;
        println!(
            "{:<22} {:<18} {:>6} {:>7} {:>7} {:>12}  {}",
            arm.name,
            format!("{}/{}", c.run.method, c.optimizer.algorithm),
            size.map_or("?".into(), |s| s.inputs.to_string()),
            size.map_or("?".into(), |s| s.genes.to_string()),
            size.map_or("?".into(), |s| s.active_genes.to_string()),
            plan.evaluations_per_run(k),
            c.hash()
        );
    }
    println!(
        "{} x {} runs (seeds {}..={}), {} evaluations in all; control: {}",
        super::count(plan.arms.len(), "arm"),
        plan.runs,
        experiment::run_seed(plan.seed_base, 0),
        experiment::run_seed(plan.seed_base, plan.runs - 1),
        plan.evaluations_total(),
        plan.control.as_deref().unwrap_or("(none)")
    );
    Ok(())
}

fn run_local(a: RunArgs) -> anyhow::Result<()> {
    let mut plan = a.plan.plan()?;
    let jobs = super::jobs(a.jobs)?;
    for name in &a.arms {
        if plan.arm(name).is_none() {
            anyhow::bail!(
                "--arms: no arm {name:?} in the experiment (its arms: {})",
                plan.arms
                    .iter()
                    .map(|x| x.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    experiment::prepare(&plan, &a.out)?;
    if !a.arms.is_empty() {
        // After `prepare`, which records the whole experiment: the other arms' runs keep their
        // folders and seeds for a later stage.
        plan.arms.retain(|x| a.arms.contains(&x.name));
    }
    let runs = plan.arms.len() * plan.runs;
    let bars = Bars::new(plan.evaluations_total(), runs);
    eprintln!(
        "experiment: {} x {} ({}, {} evaluations), {jobs} at a time -> {}",
        super::count(plan.arms.len(), "arm"),
        super::count(plan.runs, "run"),
        super::count(runs, "run"),
        plan.evaluations_total(),
        a.out.display()
    );
    let stop = super::stop_flag()?;
    let started = std::time::Instant::now();
    let outcome = experiment::run_all(&plan, &a.out, jobs, stop.clone(), &bars);
    bars.bar.finish_and_clear();
    super::queue_result("experiment", &outcome, runs, started, &stop, &a.out)?;
    // Gait maps' elites as tables (archive.parquet beside each archive.json).
    for p in scope::map_table::convert_tree(&a.out).context("archive.parquet")? {
        eprintln!("wrote {}", p.display());
    }
    if !a.no_report {
        let opts = scope::report::ReportOptions {
            control: plan.control.clone(),
            ..scope::report::ReportOptions::default()
        };
        super::write_report("experiment", &a.out, &opts)?;
    }
    Ok(())
}

fn run_slurm(a: SlurmArgs) -> anyhow::Result<()> {
    let plan = a.plan.plan()?;
    experiment::prepare(&plan, &std::path::absolute(&a.out)?)?;
    let arms = plan
        .arms
        .iter()
        .map(|arm| scope::slurm::SlurmArm {
            name: arm.name.clone(),
            config: arm.config.clone(),
            method_arg: false,
        })
        .collect();
    super::slurm::write_and_submit(arms, plan.runs, plan.seed_base, &a.out, &a.slurm, false)
}
