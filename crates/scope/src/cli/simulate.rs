//! `scope simulate`: run one controller on the simulated hexapod and print a JSON summary.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use scope::evolve::BestGenome;
use scope_sim::{
    ConstantGait, Controller, RobotLayout, SimConfig, Simulator, Terrain, TraceRow, TrialMode,
    TrialResult,
};
use serde_json::{Value, json};

/// Where the controller comes from (exactly one).
#[derive(clap::Args, Debug)]
#[group(required = true, multiple = false)]
pub struct SourceArgs {
    /// An open-loop gait: `stand` (every joint held at the middle of its control range) or a
    /// reference gait of the robot's model (the Mantis: `tripod`, alternating tripods RP RA LM /
    /// RM LP LA).
    #[arg(long, value_name = "NAME")]
    gait: Option<String>,
    /// A JSON file with the gait parameters (phase, amplitude, offset for each motor in the
    /// robot's motor order, 54 for the Mantis: RPC RPF RPT … LAT), as an array or as an object
    /// with a "params" array.
    #[arg(long, value_name = "P.json")]
    params: Option<PathBuf>,
    /// A `best.json` written by `scope evolve`: the evolved policy, with the run's own config
    /// (its [sim] table unless --config/--preset is given). Replayed on a fresh robot, so in
    /// continuous mode its distance differs from the fitness it scored during the run.
    #[arg(long, value_name = "best.json")]
    genome: Option<PathBuf>,
}

/// Arguments of `scope simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    source: SourceArgs,
    /// Trials (15 s fitness evaluations) to run one after the other.
    #[arg(long, default_value_t = 1)]
    trials: u64,
    /// continuous = the paper's (the robot is never reset between trials); reset = every trial
    /// from the initial pose. Default: the config's (continuous).
    #[arg(long, value_enum)]
    mode: Option<ModeArg>,
    /// Write the body pose, joint angles, leg points and contacts of every control step as CSV.
    #[arg(long, value_name = "T.csv")]
    trace: Option<PathBuf>,
    /// Experiment configs (TOML) layered over the preset, in order; the [sim] table is used.
    #[arg(long, value_name = "F.toml")]
    config: Vec<PathBuf>,
    /// A built-in preset (paper, quick, physics-16ms, release); its [sim] table is used.
    #[arg(long, value_name = "NAME")]
    preset: Option<String>,
    /// Override sim.physics_dt_s (the physics substep, must divide the 32 ms control step).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    physics_dt: Option<f64>,
    /// Override sim.model: a built-in model (mantis, mantis-16ms, quadruped) or your own legged
    /// robot's MJCF (docs/robots.md has the naming convention).
    #[arg(long, value_name = "MODEL")]
    model: Option<PathBuf>,
    /// Override sim.terrain with a kind's documented defaults: flat, rough (±8 cm bumps, 1.5 m
    /// wavelength, seed 1), slope (5° uphill along +x), steps (10 cm rise, 1 m tread). For other
    /// parameters, a [sim.terrain] table in --config.
    #[arg(long, value_name = "KIND", value_parser = super::parse_terrain)]
    terrain: Option<Terrain>,
}

/// `--mode` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeArg {
    /// The robot is placed once and never reset between trials.
    Continuous,
    /// Every trial starts from the initial pose.
    Reset,
}

/// The controller to run, resolved from the arguments.
enum Source {
    Builtin(String),
    Params(PathBuf),
    Genome(PathBuf, Box<BestGenome>),
}

impl Source {
    fn from_args(a: &SourceArgs) -> anyhow::Result<Source> {
        match (&a.gait, &a.params, &a.genome) {
            (Some(g), None, None) => Ok(Source::Builtin(g.clone())),
            (None, Some(p), None) => Ok(Source::Params(p.clone())),
            (None, None, Some(g)) => Ok(Source::Genome(g.clone(), Box::new(BestGenome::read(g)?))),
            // clap's group makes exactly one of them present.
            _ => bail!("give exactly one of --gait, --params or --genome"),
        }
    }

    fn describe(&self) -> String {
        match self {
            Source::Builtin(g) => format!("gait {g}"),
            Source::Params(p) => format!("params {}", p.display()),
            Source::Genome(p, g) => format!(
                "genome {} ({}, generation {}, fitness {:.3} m during its run)",
                p.display(),
                g.method,
                g.generation,
                g.fitness
            ),
        }
    }

    fn controller(&self, robot: &RobotLayout) -> anyhow::Result<Box<dyn Controller>> {
        Ok(match self {
            Source::Builtin(g) => Box::new(robot.named_gait(g).map_err(anyhow::Error::msg)?),
            Source::Params(p) => Box::new(ConstantGait(read_params(p, robot)?)),
            Source::Genome(_, g) => Box::new(g.policy_for(robot)?),
        })
    }
}

/// Reads the robot's gait parameters (3 per motor) from a JSON array, or from an object's
/// "params" array.
pub fn read_params(path: &Path, robot: &RobotLayout) -> anyhow::Result<Vec<f64>> {
    let want = robot.gait_params();
    let name = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {name}"))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| {
        anyhow::anyhow!("{name}: not valid JSON ({e}); expected an array of {want} numbers")
    })?;
    let arr = match &v {
        Value::Array(a) => a,
        Value::Object(o) => match o.get("params") {
            Some(Value::Array(a)) => a,
            _ => bail!("{name}: the object has no \"params\" array of {want} numbers"),
        },
        _ => {
            bail!("{name}: expected an array of {want} numbers or an object with \"params\"")
        }
    };
    if arr.len() != want {
        bail!(
            "{name}: params has {} values, expected {want} (phase, amplitude, offset for each of the {} motors)",
            arr.len(),
            robot.motors()
        );
    }
    let mut out = vec![0.0; want];
    for (k, x) in arr.iter().enumerate() {
        out[k] = x
            .as_f64()
            .with_context(|| format!("{name}: params[{k}] = {x} is not a number"))?;
    }
    Ok(out)
}

fn sim_config(a: &Args, source: &Source) -> anyhow::Result<SimConfig> {
    let mut cfg = if a.preset.is_some() || !a.config.is_empty() {
        super::layered_config(a.preset.as_deref(), &a.config)?.sim
    } else if let Source::Genome(_, g) = source {
        g.config.sim.clone()
    } else {
        SimConfig::default()
    };
    if let Some(m) = a.mode {
        cfg.set_mode(match m {
            ModeArg::Continuous => TrialMode::Continuous,
            ModeArg::Reset => TrialMode::Reset,
        });
    }
    if let Some(dt) = a.physics_dt {
        cfg.physics_dt_s = dt;
    }
    if let Some(m) = &a.model {
        cfg.model = Some(m.clone());
    }
    if let Some(t) = &a.terrain {
        cfg.terrain = t.clone();
    }
    cfg.validate()?;
    Ok(cfg)
}

/// Runs `scope simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.trials == 0 || args.trials > 1_000_000 {
        bail!("--trials = {}: must be in 1..=1000000", args.trials);
    }
    let source = Source::from_args(&args.source)?;
    let cfg = sim_config(&args, &source)?;
    let mut sim = Simulator::new(&cfg)?;
    // A genome replays with its run's noise and conditions streams (as RunSetup seeds them).
    if let Source::Genome(_, g) = &source {
        let seed = g.config.run.seed;
        let sub = scope::inputs::sub_seed;
        sim.seed_sensor_noise(sub(seed, scope::inputs::seeds::SENSOR_NOISE));
        sim.seed_conditions(sub(seed, scope::inputs::seeds::CONDITIONS));
    }
    let robot = sim.robot().clone();
    let mut ctrl = source.controller(&robot)?;
    let mut trace: Vec<TraceRow> = Vec::new();
    let mut results: Vec<TrialResult> = Vec::new();
    let t0 = Instant::now();
    for _ in 0..args.trials {
        let r = if args.trace.is_some() {
            sim.run_trial_traced(&mut ctrl, &mut trace)
        } else {
            sim.run_trial(&mut ctrl)
        };
        results.push(r);
    }
    let wall_s = t0.elapsed().as_secs_f64();
    if let Some(path) = &args.trace {
        let mut buf = Vec::new();
        scope_sim::write_trace_csv(&mut buf, &robot, &trace)?;
        scope::io::write_atomic(path, &buf)
            .with_context(|| format!("cannot write the trace {}", path.display()))?;
    }
    let n = results.len() as f64;
    let dist: Vec<f64> = results.iter().map(|r| r.distance_m).collect();
    // Under `window = "handover"` every evaluation after the first spans whole cycles
    // (`window_steps`, 490 instead of 470 steps).
    let steps = if args.trials == 0 {
        0.0
    } else {
        cfg.trial_steps as f64 + (args.trials - 1) as f64 * cfg.window_steps() as f64
    };
    let sim_s = steps * cfg.control_dt_s;
    let summary = json!({
        "source": source.describe(),
        "mode": match cfg.mode { TrialMode::Continuous => "continuous", TrialMode::Reset => "reset" },
        "model": cfg.model.as_ref().map_or("mantis".to_string(), |p| p.display().to_string()),
        "terrain": serde_json::to_value(&cfg.terrain).unwrap_or(Value::Null),
        "physics_dt_s": cfg.effective_physics_dt_s(),
        "substeps": cfg.substeps(),
        "trial_s": cfg.trial_steps as f64 * cfg.control_dt_s,
        "window_s": cfg.window_steps() as f64 * cfg.control_dt_s,
        "trials": results.iter().enumerate().map(|(i, r)| {
            let mut v = serde_json::to_value(r).unwrap_or(Value::Null);
            if let Value::Object(o) = &mut v {
                o.insert("trial".into(), json!(i));
            }
            v
        }).collect::<Vec<_>>(),
        "total": {
            "trials": args.trials,
            "distance_m_sum": dist.iter().sum::<f64>(),
            "distance_m_mean": dist.iter().sum::<f64>() / n,
            "distance_m_max": dist.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            "faults": sim.faults(),
            "tip_resets": sim.tip_resets(),
            "tipped_over": results.iter().filter(|r| r.tipped_over).count(),
            "rate_clamps": results.iter().map(|r| r.rate_clamps).sum::<u64>(),
            "limit_clamps": results.iter().map(|r| r.limit_clamps).sum::<u64>(),
            "simulated_s": sim_s,
            "wall_s": wall_s,
            "real_time_factor": if wall_s > 0.0 { sim_s / wall_s } else { 0.0 },
        },
        "trace": args.trace.as_ref().map(|p| p.display().to_string()),
    });
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}
