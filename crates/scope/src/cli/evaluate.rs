//! `scope evaluate`: test evolved gaits on a suite of conditions (pushes, damage, terrain, …).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use scope::evolve::BestGenome;
use scope::io::{json_bytes, write_atomic};
use scope::robustness::{self, Plan, RunOptions, Subject, Suite};
use scope::robustness_report as rr;

/// The suites built into the binary (`--suite NAME`), the files of `suites/`.
pub const BUILTIN_SUITES: [(&str, &str); 4] = [
    (
        "robustness",
        include_str!("../../../../suites/robustness.toml"),
    ),
    (
        "terrain-grid",
        include_str!("../../../../suites/terrain-grid.toml"),
    ),
    (
        "terrain-grid-oneway",
        include_str!("../../../../suites/terrain-grid-oneway.toml"),
    ),
    (
        "push-sweep",
        include_str!("../../../../suites/push-sweep.toml"),
    ),
];

/// Where the genomes come from (exactly one).
#[derive(clap::Args, Debug)]
#[group(required = true, multiple = false)]
pub struct SourceArgs {
    /// One genome file (`best.json` or `final.json` of a run).
    #[arg(long, value_name = "best.json")]
    genome: Option<PathBuf>,
    /// A run tree (`DIR/<arm>/run-<i>/`, as `scope compare` and `scope experiment run` write):
    /// one genome of every finished run.
    #[arg(long, value_name = "DIR")]
    tree: Option<PathBuf>,
}

/// `--which` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    /// The best genome the run found (`best.json`).
    Best,
    /// The best genome of the run's final batch (`final.json`).
    Final,
}

/// `--format` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `evaluations.parquet`.
    Parquet,
    /// `evaluations.csv`.
    Csv,
}

/// Arguments of `scope evaluate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    source: SourceArgs,
    /// With --tree: only these arms (comma-separated), in this order.
    #[arg(long, value_delimiter = ',', value_name = "A,B")]
    arms: Option<Vec<String>>,
    /// With --tree: which genome of each run.
    #[arg(long, value_enum, default_value_t = Which::Best)]
    which: Which,
    /// The suite: a file, or a built-in suite by name (robustness, push-sweep, terrain-grid,
    /// terrain-grid-oneway).
    #[arg(long, value_name = "S.toml")]
    suite: String,
    /// Only these conditions of the suite (comma-separated names; `*` matches any run of
    /// characters, e.g. `push-*,kick-*`); the reference is always kept.
    #[arg(long, value_delimiter = ',', value_name = "A,B*")]
    conditions: Option<Vec<String>>,
    /// Trials per (genome, condition) with anything random in it (default: the suite's).
    #[arg(long)]
    trials: Option<usize>,
    /// Threads (default: every core).
    #[arg(long)]
    jobs: Option<usize>,
    /// The output folder; running the same command again continues an interrupted evaluation.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// The table's format.
    #[arg(long, value_enum, default_value_t = Format::Parquet)]
    format: Format,
    /// The arm the others are tested against (default: the suite's `control`).
    #[arg(long)]
    control: Option<String>,
    /// Start over if the folder holds another evaluation.
    #[arg(long)]
    force: bool,
}

fn read_suite(s: &str) -> anyhow::Result<Suite> {
    let path = Path::new(s);
    if path.exists() {
        return Ok(Suite::from_file(path)?);
    }
    match BUILTIN_SUITES.iter().find(|(n, _)| *n == s) {
        Some((name, text)) => Ok(Suite::from_toml(text, &format!("{name} (built in)"))?),
        None => bail!(
            "--suite {s}: no such file, and not a built-in suite (allowed: {})",
            BUILTIN_SUITES.map(|(n, _)| n).join(", ")
        ),
    }
}

fn subjects(args: &Args) -> anyhow::Result<Vec<Subject>> {
    if let Some(g) = &args.source.genome {
        if args.arms.is_some() {
            bail!("--arms goes with --tree, not --genome");
        }
        let genome = BestGenome::read(g)?;
        return Ok(vec![Subject {
            arm: "genome".into(),
            run: 0,
            genome,
        }]);
    }
    let Some(dir) = &args.source.tree else {
        bail!("give --genome FILE or --tree DIR");
    };
    let which = match args.which {
        Which::Best => scope::run_folder::files::BEST,
        Which::Final => scope::run_folder::files::FINAL,
    };
    let (found, skipped) = robustness::tree_genomes(dir, which, args.arms.as_deref())?;
    for s in &skipped {
        eprintln!("skipped {s}");
    }
    if found.is_empty() {
        bail!(
            "{}: no finished run with a {which} (runs are DIR/<arm>/run-<i>/)",
            dir.display()
        );
    }
    found
        .into_iter()
        .map(|(arm, run, path)| {
            let genome = BestGenome::read(&path).with_context(|| format!("{arm} run {run}"))?;
            Ok(Subject { arm, run, genome })
        })
        .collect()
}

/// Runs `scope evaluate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut suite = read_suite(&args.suite)?;
    if let Some(c) = &args.conditions {
        suite.select(c)?;
    }
    let description = suite.suite.description.clone();
    let control = args.control.clone().or(suite.suite.control.clone());
    let subjects = subjects(&args)?;
    if let Some(c) = &args.control
        && !subjects.iter().any(|s| &s.arm == c)
    {
        bail!("--control {c}: no such arm among the genomes evaluated");
    }
    let plan = Plan::new(suite, subjects, args.trials)?;
    let jobs = scope::pool::threads(args.jobs);
    let stop = super::stop_flag()?;
    let total = plan.total_trials() as u64;
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("evaluate [{bar:30}] {pos}/{len} trials {msg} ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let started = Instant::now();
    let mut first: Option<usize> = None;
    let mut last_log = Instant::now();
    let mut progress = |done: usize, total: usize| {
        let base = *first.get_or_insert(done);
        let rate = (done - base) as f64 / started.elapsed().as_secs_f64().max(1e-9);
        bar.set_position(done as u64);
        bar.set_message(format!("{rate:.1} trials/s"));
        if bar.is_hidden() && (last_log.elapsed().as_secs() >= 30 || done == total) {
            eprintln!("evaluate: {done}/{total} trials, {rate:.1} trials/s");
            last_log = Instant::now();
        }
    };
    let result = robustness::run(
        &plan,
        &args.out,
        RunOptions {
            jobs,
            force: args.force,
            stop: Some(&stop),
            progress: Some(&mut progress),
        },
    );
    bar.finish_and_clear();
    let trials = result?;
    let wall = started.elapsed().as_secs_f64();
    let ran = trials.len() - first.unwrap_or(0);
    let mut summary = rr::analyse(&plan, &trials, control.as_deref(), (wall, jobs));
    summary.trials_per_s = if wall > 0.0 { ran as f64 / wall } else { 0.0 };
    let (table, name) = match args.format {
        Format::Parquet => (rr::table_bytes(&trials, false), "evaluations.parquet"),
        Format::Csv => (rr::table_bytes(&trials, true), "evaluations.csv"),
    };
    let table = table.map_err(|e| anyhow::anyhow!("writing {name}: {e}"))?;
    let out = |f: &str| args.out.join(f);
    write_atomic(&out(name), &table).with_context(|| format!("writing {}", out(name).display()))?;
    write_atomic(&out("summary.json"), &json_bytes(&summary))
        .with_context(|| format!("writing {}", out("summary.json").display()))?;
    let heat = match rr::write_heatmap(&out("heatmap.png"), &summary) {
        Ok(()) => Some("heatmap.png"),
        Err(e) => {
            eprintln!("warning: no heatmap: {e}");
            None
        }
    };
    let md = rr::render_markdown(&summary, heat, description.as_deref());
    write_atomic(&out("report.md"), md.as_bytes())
        .with_context(|| format!("writing {}", out("report.md").display()))?;
    println!(
        "{}: {} trials ({ran} run now in {wall:.1} s on {jobs} thread(s), {:.1} trials/s); report {}",
        args.out.display(),
        trials.len(),
        summary.trials_per_s,
        out("report.md").display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use scope::config::Config;
    use scope_sim::Terrain;

    /// Each built-in grid condition `KIND-L` and the terrain its overlay gives a default genome.
    fn grid(name: &str) -> Vec<(String, u32, Terrain)> {
        let s = read_suite(name).unwrap();
        let base = Config::default();
        s.conditions
            .iter()
            .filter(|c| c.name != "flat")
            .map(|c| {
                let (kind, level) = c.name.rsplit_once('-').unwrap();
                let cfg = s.condition_config(&base, c).unwrap();
                (kind.to_string(), level.parse().unwrap(), cfg.sim.terrain)
            })
            .collect()
    }

    #[test]
    fn every_built_in_suite_resolves_over_the_default_config() {
        // A typo in a suite file is caught here, not by the first user who names it.
        let base = Config::default();
        for (name, _) in BUILTIN_SUITES {
            let s = read_suite(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(s.conditions.len() > 1, "{name}");
            for c in &s.conditions {
                let cfg = s
                    .condition_config(&base, c)
                    .unwrap_or_else(|e| panic!("{name}/{}: {e}", c.name));
                assert_eq!(
                    cfg.sim.mode,
                    scope_sim::TrialMode::Reset,
                    "{name}/{}",
                    c.name
                );
            }
        }
    }

    #[test]
    fn the_push_sweep_pushes_at_least_as_hard_as_the_robustness_suites_largest() {
        // Its point: every force push gives a larger impulse (F·t) and every kick is at least as
        // large as any of the robustness suite's; each condition is one push kind.
        let pushes = |name: &str| -> (Vec<f64>, Vec<f64>) {
            let s = read_suite(name).unwrap();
            let base = Config::default();
            let all: Vec<_> = s
                .conditions
                .iter()
                .filter_map(|c| s.condition_config(&base, c).unwrap().sim.push)
                .collect();
            let impulses = all
                .iter()
                .filter_map(|p| p.force_n.map(|f| f * p.duration_s))
                .collect();
            let kicks = all.iter().filter_map(|p| p.velocity_m_s).collect();
            (impulses, kicks)
        };
        let max = |v: &[f64]| v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let (old_i, old_k) = pushes("robustness");
        let (new_i, new_k) = pushes("push-sweep");
        assert_eq!((new_i.len(), new_k.len()), (8, 8));
        assert!(
            new_i.iter().all(|&i| i > max(&old_i)),
            "{new_i:?} vs {old_i:?}"
        );
        assert!(
            new_k.iter().all(|&k| k >= max(&old_k)),
            "{new_k:?} vs {old_k:?}"
        );
    }

    #[test]
    fn the_terrain_grid_is_the_level_table_of_sim_randomize() {
        let g = grid("terrain-grid");
        assert_eq!(g.len(), 45);
        for (kind, level, terrain) in g {
            // The same kind names and sizes as `sim.randomize.terrain_kinds`: slopes and steps
            // are pyramids, uphill or downhill whichever way a gait walks.
            assert_eq!(
                terrain,
                Terrain::at_level(&kind, level).unwrap(),
                "{kind}-{level}"
            );
            assert_eq!(terrain.is_pyramid(), kind != "rough", "{kind}-{level}");
        }
    }

    #[test]
    fn the_oneway_grid_keeps_the_studys_one_way_slopes_and_steps() {
        let g = grid("terrain-grid-oneway");
        assert_eq!(g.len(), 45);
        for (kind, level, terrain) in g {
            let l = level as f64;
            let sign = if kind.ends_with("-down") { -1.0 } else { 1.0 };
            let want = match kind.as_str() {
                "rough" => Terrain::at_level("rough", level).unwrap(),
                "slope-up" | "slope-down" => Terrain::Slope {
                    degrees: sign * 2.0 * l,
                },
                _ => Terrain::Steps {
                    height_m: sign * 0.04 * l,
                    depth_m: 1.0,
                },
            };
            assert_eq!(terrain, want, "{kind}-{level}");
        }
    }
}
