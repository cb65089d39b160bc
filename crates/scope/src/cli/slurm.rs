//! `scope slurm`: write (and optionally submit) a Slurm job array of `scope evolve` runs, one
//! task per (method, run); `scope experiment slurm` shares the job options and the writing.

use std::path::{Path, PathBuf};

use anyhow::Context;
use scope::slurm::{self, ArrayJob, SlurmArm, TimeLimit};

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
    #[command(flatten)]
    pub job: JobArgs,
}

/// The job options of `scope slurm` and `scope experiment slurm`.
#[derive(clap::Args, Clone, Debug)]
pub struct JobArgs {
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
    /// At most K tasks running at once (--array=...%K), per array.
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
    /// The cluster's MaxArraySize (`scontrol show config | grep MaxArraySize`): more tasks are
    /// split over several arrays of at most this many minus one.
    #[arg(long, default_value_t = slurm::DEFAULT_MAX_ARRAY_SIZE)]
    pub max_array_size: usize,
    /// Rewrite the folder even if it holds another experiment (other methods, runs, seeds or
    /// config).
    #[arg(long)]
    pub force: bool,
    /// Submit the arrays with sbatch and print the job ids.
    #[arg(long)]
    pub submit: bool,
    /// The sbatch program to submit with.
    #[arg(long, default_value = "sbatch")]
    pub sbatch: PathBuf,
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    std::path::absolute(p).with_context(|| format!("cannot make {} absolute", p.display()))
}

/// Writes (and with `--submit` submits) the arrays of `arms` × `runs` into `out`.
pub fn write_and_submit(
    arms: Vec<SlurmArm>,
    runs: usize,
    seed_base: u64,
    out: &Path,
    a: &JobArgs,
    _compare: bool,
) -> anyhow::Result<()> {
    // Every arm as its tasks will run it: refused here, not on the cluster.
    for arm in &arms {
        scope::RunSetup::resolve(&arm.config)
            .with_context(|| format!("arm {}: invalid config", arm.name))?;
    }
    let time_limit = TimeLimit::parse(&a.time)?;
    let scope_bin = match &a.scope_bin {
        Some(p) => absolute(p)?,
        None => std::env::current_exe().context("cannot find this executable; pass --scope-bin")?,
    };
    let job = ArrayJob {
        arms,
        runs,
        seed_base,
        out_dir: absolute(out)?,
        scope_bin,
        partition: a.partition.clone(),
        time_limit,
        cpus_per_task: a.cpus_per_task,
        max_running: a.max_running,
        signal_secs: a.signal_secs,
        job_name: a.job_name.clone(),
        max_array_size: a.max_array_size,
    };
    let written = job.write(a.force)?;
    let tasks = job.task_count();
    eprintln!(
        "slurm: wrote {} script{} ({tasks} tasks: {} x {} runs, seeds {}..={}, --time={} per attempt)",
        written.sbatch.len(),
        if written.sbatch.len() == 1 { "" } else { "s" },
        job.arms
            .iter()
            .map(|m| m.name.as_str())
            .collect::<Vec<_>>()
            .join(","),
        job.runs,
        scope::compare::run_seed(job.seed_base, 0),
        scope::compare::run_seed(job.seed_base, job.runs - 1),
        job.time_limit,
    );
    if job.arrays() > 1 {
        eprintln!(
            "slurm: {tasks} tasks exceed one array (MaxArraySize {}): {} arrays of up to {} tasks, submitted one after the other",
            job.max_array_size,
            job.arrays(),
            job.chunk()
        );
    }
    if a.submit {
        for script in &written.sbatch {
            let id = slurm::submit(&a.sbatch, script)?;
            eprintln!("slurm: submitted {} as job array {id}", script.display());
            println!("{id}");
        }
        eprintln!("slurm: watch with: scope status {}", job.out_dir.display());
    } else {
        for script in &written.sbatch {
            println!("sbatch {}", script.display());
        }
        eprintln!(
            "slurm: submit with the line(s) above (or add --submit); watch with: scope status {}",
            job.out_dir.display()
        );
    }
    Ok(())
}

/// Runs `scope slurm`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // `--seed` / `--seed-base` is the seed of run 0: run i of every method uses seed + i.
    let config = args.config.resolve()?;
    let methods = super::parse_methods(&args.methods)?;
    let arms = methods
        .into_iter()
        .map(|m| {
            let mut c = config.clone();
            c.run.method = m;
            SlurmArm {
                name: m.name().to_string(),
                config: c,
                method_arg: true,
            }
        })
        .collect();
    write_and_submit(arms, args.runs, config.run.seed, &args.out, &args.job, true)
}
