//! `scope replay`: a self-contained HTML page that replays a gait in 3D.

use std::path::PathBuf;

use anyhow::Context;
use scope::evolve::BestGenome;
use scope::io::write_atomic;
use scope::replay::{self, ReplayMeta};

use scope_sim::ConstantGait;

use super::ConfigArgs;

/// Arguments of `scope replay`.
#[derive(clap::Args)]
#[command(group = clap::ArgGroup::new("source").required(true).args(["genome", "archive", "gait", "params", "trace"]))]
pub struct Args {
    /// Replay the genome of a `best.json` (written by `scope evolve`) with its run's config.
    #[arg(long)]
    pub genome: Option<PathBuf>,
    /// Replay an elite of a gait map: the folder of a MAP-Elites run, with --cell.
    #[arg(long, value_name = "RUN_DIR", requires = "cell")]
    pub archive: Option<PathBuf>,
    /// The gait map's cell: its index, or one bin per leg (`0,1,4,2,3,0`, legs in the map's
    /// order).
    #[arg(long, requires = "archive")]
    pub cell: Option<String>,
    /// Replay an open-loop gait: `stand` or one of the robot's reference gaits (as `scope
    /// simulate --gait`; the Mantis: `tripod`).
    #[arg(long, value_name = "NAME")]
    pub gait: Option<String>,
    /// Replay constant gait parameters from JSON (as `scope simulate --params`).
    #[arg(long, value_name = "P.json")]
    pub params: Option<PathBuf>,
    /// Replay a recorded trace CSV (docs/design.md "Trace").
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Trials to run (--genome, --gait, --params; default 1) or to keep from the start of the trace
    /// (--trace; default all).
    #[arg(long)]
    pub trials: Option<usize>,
    /// The simulator settings for --gait and --params (--genome uses the run's config).
    #[command(flatten)]
    pub sim: SimArgs,
    /// Also write the recorded trace as CSV here (--genome, --gait, --params).
    #[arg(long)]
    pub save_trace: Option<PathBuf>,
    /// The HTML file to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// Where the simulator settings come from: built-in defaults → `--preset` or `--config` →
/// `--mode`, as for `scope simulate`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SimArgs {
    /// A compiled-in preset (paper, quick); its [sim] table is used.
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// An experiment config (TOML); its [sim] table is used.
    #[arg(long, value_name = "F.toml")]
    pub config: Vec<PathBuf>,
    /// Trial mode: `continuous` (the paper's: one robot, never reset) or `reset`.
    #[arg(long, value_enum)]
    pub mode: Option<super::simulate::ModeArg>,
    /// The robot: a built-in model (mantis, mantis-16ms, quadruped) or an MJCF file.
    #[arg(long, value_name = "MODEL")]
    pub model: Option<PathBuf>,
    /// The ground with a kind's documented defaults: flat, rough, slope, steps.
    #[arg(long, value_name = "KIND", value_parser = super::parse_terrain)]
    pub terrain: Option<scope_sim::Terrain>,
}

impl SimArgs {
    /// The resolved, validated config.
    pub fn resolve(&self) -> anyhow::Result<scope::config::Config> {
        ConfigArgs {
            preset: self.preset.clone(),
            config: self.config.clone(),
            mode: self.mode.map(|m| match m {
                super::simulate::ModeArg::Continuous => scope_sim::TrialMode::Continuous,
                super::simulate::ModeArg::Reset => scope_sim::TrialMode::Reset,
            }),
            model: self.model.clone(),
            terrain: self.terrain.clone(),
            ..ConfigArgs::default()
        }
        .resolve()
    }
}

/// Runs `scope replay`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let trials_arg = args.trials;
    if trials_arg == Some(0) || trials_arg.is_some_and(|n| n > replay::MAX_TRIALS) {
        anyhow::bail!(
            "--trials = {}: allowed 1..={}",
            trials_arg.unwrap_or(0),
            replay::MAX_TRIALS
        );
    }
    let (trace, robot_of, meta) = if let Some(path) = &args.trace {
        if args.save_trace.is_some() {
            anyhow::bail!(
                "--save-trace: only with --genome or --gait (the trace is already a file)"
            );
        }
        let file =
            std::fs::File::open(path).with_context(|| format!("--trace {}", path.display()))?;
        let trace = scope_sim::read_trace_csv(std::io::BufReader::new(file))
            .with_context(|| format!("--trace {}", path.display()))?;
        // The robot drawn is the config's (its torso and feet); it must be the trace's.
        let cfg = args.sim.resolve()?;
        let robot = scope_sim::RobotLayout::load(&cfg.sim)?;
        if (&trace.legs, &trace.motors) != (&robot.legs, &robot.actuators) {
            anyhow::bail!(
                "--trace {}: it is a trace of a robot with legs {} and motors {}, but the config's robot ({}) has legs {} (pass the trace's robot with --config)",
                path.display(),
                trace.legs.join(" "),
                trace.motors.join(" "),
                robot.model,
                robot.legs.join(" ")
            );
        }
        let mut rows = trace.rows;
        if let Some(n) = trials_arg {
            keep_first_trials(&mut rows, n);
        }
        let meta = ReplayMeta {
            title: "scope replay".to_owned(),
            source: format!("trace {}", path.display()),
            results: Vec::new(),
            terrain: cfg.sim.terrain.clone(),
            damage: cfg.sim.damage.clone(),
        };
        (rows, robot, meta)
    } else {
        let trials = trials_arg.unwrap_or(1);
        let (rec, title, source, world) = if let Some((best, what)) = genome_source(&args)? {
            let mut policy = best.policy().with_context(|| what.clone())?;
            let rec = replay::record(&best.config.sim, &mut policy, trials)?;
            let source = format!(
                "{what}: method {}, seed {}, generation {}, fitness during the run {:.3} m; replayed on a fresh robot",
                best.method, best.config.run.seed, best.generation, best.fitness
            );
            (
                rec,
                format!("scope replay: best {} genome", best.method),
                source,
                best.config.sim.clone(),
            )
        } else {
            let cfg = args.sim.resolve()?;
            let robot = scope_sim::RobotLayout::load(&cfg.sim)?;
            let (mut ctrl, what): (Box<dyn scope_sim::Controller>, String) =
                match (&args.gait, &args.params) {
                    (Some(g), _) => (
                        Box::new(robot.named_gait(g).map_err(anyhow::Error::msg)?),
                        format!("{g} gait"),
                    ),
                    (None, Some(p)) => {
                        let params = super::simulate::read_params(p, &robot)?;
                        (
                            Box::new(ConstantGait(params)),
                            format!("gait parameters {}", p.display()),
                        )
                    }
                    // clap's group makes exactly one source present.
                    (None, None) => {
                        anyhow::bail!("give one of --genome, --gait, --params, --trace")
                    }
                };
            let rec = replay::record(&cfg.sim, ctrl.as_mut(), trials)?;
            let source = format!(
                "{what}, {} mode, {} ground",
                mode_name(&cfg.sim),
                cfg.sim.terrain.name()
            );
            (
                rec,
                format!("scope replay: {what}"),
                source,
                cfg.sim.clone(),
            )
        };
        if let Some(path) = &args.save_trace {
            let mut buf = Vec::new();
            scope_sim::write_trace_csv(&mut buf, &rec.robot, &rec.trace)?;
            write_atomic(path, &buf).with_context(|| format!("--save-trace {}", path.display()))?;
        }
        (
            rec.trace,
            rec.robot,
            ReplayMeta {
                title,
                source,
                results: rec.results,
                terrain: world.terrain,
                damage: world.damage,
            },
        )
    };
    let (trace, robot, meta) = (trace, robot_of, meta);
    let html = replay::render_html(&trace, &robot, &meta).context("cannot make the replay page")?;
    write_atomic(&args.out, html.as_bytes())
        .with_context(|| format!("--out {}", args.out.display()))?;
    let data = replay::replay_data(&trace, &robot, &meta)?;
    let distances: Vec<String> = data
        .trials
        .iter()
        .map(|t| match &t.fault {
            Some(f) => format!("trial {}: fault ({f})", t.trial),
            None => format!("trial {}: {:.3} m", t.trial, t.distance_m),
        })
        .collect();
    eprintln!(
        "wrote {} ({} trials, {} frames, {:.0} kB): {}",
        args.out.display(),
        data.trials.len(),
        data.t_s.len(),
        html.len() as f64 / 1000.0,
        distances.join(", ")
    );
    Ok(())
}

/// The genome of `--genome FILE` or of `--archive RUN_DIR --cell C`, and how to name it.
fn genome_source(args: &Args) -> anyhow::Result<Option<(BestGenome, String)>> {
    if let Some(path) = &args.genome {
        let best =
            BestGenome::read(path).with_context(|| format!("--genome {}", path.display()))?;
        return Ok(Some((best, path.display().to_string())));
    }
    let (Some(dir), Some(spec)) = (&args.archive, &args.cell) else {
        return Ok(None);
    };
    let map =
        scope::adapt::GaitMap::read(dir).with_context(|| format!("--archive {}", dir.display()))?;
    let cell = map.cell_index(spec).map_err(anyhow::Error::msg)?;
    let elite = map.elite(cell).ok_or_else(|| {
        anyhow::anyhow!(
            "--cell {spec}: cell {cell} of {} is empty ({} of {} cells are filled)",
            dir.display(),
            map.archive.elites.len(),
            map.cells()
        )
    })?;
    let what = format!(
        "{} cell {cell} (duty factors {})",
        dir.display(),
        elite
            .descriptor
            .iter()
            .map(|d| format!("{d:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(Some((map.genome_of(elite), what)))
}

/// Drops every row after the first `n` trials of the trace (trials counted as runs of equal
/// `trial` values, in order).
fn keep_first_trials(rows: &mut Vec<scope_sim::TraceRow>, n: usize) {
    let mut seen = 0;
    let mut last = None;
    let cut = rows.iter().position(|r| {
        if last != Some(r.trial) {
            last = Some(r.trial);
            seen += 1;
        }
        seen > n
    });
    if let Some(cut) = cut {
        rows.truncate(cut);
    }
}

fn mode_name(sim: &scope_sim::SimConfig) -> &'static str {
    match sim.mode {
        scope_sim::TrialMode::Continuous => "continuous",
        scope_sim::TrialMode::Reset => "reset",
    }
}
