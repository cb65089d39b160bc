//! `scope slurm`: write (and optionally submit) a Slurm job array of `scope evolve` runs.

use std::path::{Path, PathBuf};

use anyhow::Context;
use scope::slurm::{self, ArrayJob, TimeLimit};

use super::ConfigArgs;

/// Arguments of `scope slurm`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Methods, comma-separated; tasks 0..N-1 are the first method's runs, N..2N-1 the next's.
    #[arg(long, default_value = "scope,raw", value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Independent runs per method (N); the array has methods x N tasks.
    #[arg(long)]
    pub runs: usize,
    /// Output folder: DIR/scope.sbatch, DIR/config.toml, DIR/<method>/run-<i>/.
    #[arg(long)]
    pub out: PathBuf,
    /// Slurm partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each task, HH:MM:SS or D-HH:MM:SS (a run that needs longer is requeued
    /// and resumes from its checkpoint).
    #[arg(long, default_value = "24:00:00")]
    pub time: String,
    /// CPUs per task. A run evaluates one trial at a time, so 1 is enough; it also sets the
    /// task's RAYON_NUM_THREADS.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: u32,
    /// At most K tasks running at once (--array=...%K).
    #[arg(long)]
    pub max_running: Option<usize>,
    /// Seconds before the time limit at which Slurm sends SIGUSR1 (checkpoint and requeue).
    #[arg(long, default_value_t = 300)]
    pub signal_secs: u64,
    /// Slurm job name.
    #[arg(long, default_value = "scope")]
    pub job_name: String,
    /// The scope executable the tasks run (default: this one). Must be visible on the nodes.
    #[arg(long)]
    pub scope_bin: Option<PathBuf>,
    /// Rewrite the folder even if it holds another experiment (other methods, runs, seeds or
    /// config).
    #[arg(long)]
    pub force: bool,
    /// Submit the array with sbatch and print the job id.
    #[arg(long)]
    pub submit: bool,
    /// The sbatch program to submit with.
    #[arg(long, default_value = "sbatch")]
    pub sbatch: PathBuf,
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    std::path::absolute(p).with_context(|| format!("cannot make {} absolute", p.display()))
}

/// Runs `scope slurm`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // `--seed` / `--seed-base` is the seed of run 0: run i of every method uses seed + i.
    let config = args.config.resolve()?;
    let methods = super::parse_methods(&args.methods)?;
    let time_limit = TimeLimit::parse(&args.time)?;
    let scope_bin = match &args.scope_bin {
        Some(p) => absolute(p)?,
        None => std::env::current_exe().context("cannot find this executable; pass --scope-bin")?,
    };
    let job = ArrayJob {
        methods,
        runs: args.runs,
        seed_base: config.run.seed,
        config,
        out_dir: absolute(&args.out)?,
        scope_bin,
        partition: args.partition.clone(),
        time_limit,
        cpus_per_task: args.cpus_per_task,
        max_running: args.max_running,
        signal_secs: args.signal_secs,
        job_name: args.job_name.clone(),
    };
    let written = job.write(args.force)?;
    let tasks = job.task_count();
    eprintln!(
        "slurm: wrote {} ({tasks} array tasks: {} x {} runs of {} generations, seeds {}..={}, --time={} per attempt)",
        written.sbatch.display(),
        job.methods
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(","),
        job.runs,
        job.config.run.generations,
        scope::compare::run_seed(job.seed_base, 0),
        scope::compare::run_seed(job.seed_base, job.runs - 1),
        job.time_limit,
    );
    if tasks > slurm::DEFAULT_MAX_ARRAY_SIZE {
        eprintln!(
            "slurm: note: {tasks} tasks exceed Slurm's default MaxArraySize ({}); check `scontrol show config | grep MaxArraySize`",
            slurm::DEFAULT_MAX_ARRAY_SIZE
        );
    }
    if args.submit {
        let id = slurm::submit(&args.sbatch, &written.sbatch)?;
        eprintln!(
            "slurm: submitted job array {id}; watch with: scope status {}",
            job.out_dir.display()
        );
        println!("{id}");
    } else {
        println!("sbatch {}", written.sbatch.display());
        eprintln!(
            "slurm: submit with the line above (or add --submit); watch with: scope status {}",
            job.out_dir.display()
        );
    }
    Ok(())
}
