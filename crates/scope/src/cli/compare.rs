//! `scope compare`: N runs per method, J at a time, resumable, then the report.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use indicatif::{ProgressBar, ProgressStyle};
use scope::compare::{self, CompareObserver, CompareSpec, RunId};
use scope::evolve::{BatchInfo, Outcome};

use super::ConfigArgs;

/// Arguments of `scope compare`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Methods to compare, comma-separated.
    #[arg(long, default_value = "scope,raw", value_delimiter = ',')]
    pub methods: Vec<String>,
    /// Independent runs per method.
    #[arg(long, default_value_t = 4)]
    pub runs: usize,
    /// Runs at a time (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// The compare folder: DIR/<method>/run-<i>/.
    #[arg(long)]
    pub out: PathBuf,
    /// Do not write the report at the end.
    #[arg(long)]
    pub no_report: bool,
}

/// The experiment-wide progress bar and the line per finished run, shared with `scope experiment`.
pub struct Bars {
    pub bar: ProgressBar,
    done_evals: AtomicU64,
    started: std::time::Instant,
    new_evals: AtomicU64,
    runs_ended: std::sync::atomic::AtomicUsize,
    runs_total: usize,
}

impl Bars {
    /// A bar over `total` evaluations of `runs` runs.
    pub fn new(total: u64, runs: usize) -> Bars {
        let bar = ProgressBar::new(total);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:30}] {percent}% evals {pos}/{len} {msg} ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        Bars {
            bar,
            done_evals: AtomicU64::new(0),
            started: std::time::Instant::now(),
            new_evals: AtomicU64::new(0),
            runs_ended: Default::default(),
            runs_total: runs,
        }
    }
}

impl CompareObserver for Bars {
    fn on_batch(&self, _run: &RunId, info: &BatchInfo) {
        let d = self
            .done_evals
            .fetch_add(info.batch_evaluations, Ordering::Relaxed)
            + info.batch_evaluations;
        let n = self
            .new_evals
            .fetch_add(info.batch_evaluations, Ordering::Relaxed)
            + info.batch_evaluations;
        self.bar.set_position(d);
        let rate = n as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
        self.bar.set_message(format!("{rate:.0} evals/s"));
    }

    fn on_run_end(&self, run: &RunId, result: &Result<Outcome, String>) {
        let line = match result {
            Ok(Outcome::Finished(s)) => format!(
                "{} run {} (seed {}): final mean {:.3} m, best {:.3} m, {:.0} evals/s",
                run.arm_name,
                run.index,
                run.seed,
                s.final_mean,
                s.best_so_far,
                s.timing.evals_per_s
            ),
            Ok(Outcome::AlreadyFinished(s)) => {
                self.bar.inc(s.evaluations);
                self.done_evals.fetch_add(s.evaluations, Ordering::Relaxed);
                format!(
                    "{} run {} (seed {}): already finished, skipped",
                    run.arm_name, run.index, run.seed
                )
            }
            Err(e) => format!(
                "{} run {} (seed {}): FAILED: {e}",
                run.arm_name, run.index, run.seed
            ),
        };
        let ended = self.runs_ended.fetch_add(1, Ordering::Relaxed) + 1;
        self.bar
            .set_prefix(format!("runs {ended}/{}", self.runs_total));
        // A hidden bar (stderr is not a terminal) drops println: log the line plainly.
        if self.bar.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.println(line);
        }
    }
}

/// Runs `scope compare`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = args.config.resolve()?;
    let methods = super::parse_methods(&args.methods)?;
    if args.runs == 0 {
        anyhow::bail!("--runs = 0: must be at least 1");
    }
    let jobs = super::jobs(args.jobs)?;
    let spec = CompareSpec {
        methods,
        runs: args.runs,
        seed_base: config.run.seed,
        config,
    };
    let total = spec.plan().evaluations_total();
    let bars = Bars::new(total, spec.runs * spec.methods.len());
    eprintln!(
        "compare: {} x {} runs of {} generations, {jobs} at a time -> {}",
        spec.methods
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(","),
        spec.runs,
        spec.config.run.generations,
        args.out.display()
    );
    let stop = super::stop_flag()?;
    let started = std::time::Instant::now();
    let outcome = compare::compare(&spec, &args.out, jobs, stop.clone(), &bars)?;
    bars.bar.finish_and_clear();
    super::queue_result(
        "compare",
        &outcome,
        spec.runs * spec.methods.len(),
        started,
        &stop,
        &args.out,
    )?;
    if !args.no_report {
        super::write_report(
            "compare",
            &args.out,
            &scope::report::ReportOptions::default(),
        )?;
    }
    Ok(())
}
