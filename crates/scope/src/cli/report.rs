//! `scope report`: statistics, curve plots and a markdown report for a run tree.

use std::path::PathBuf;

use anyhow::Context;
use scope::report::{self, ReportOptions};

/// Arguments of `scope report`.
#[derive(clap::Args)]
pub struct Args {
    /// The run tree: DIR/<method>/run-<i>/ as written by `scope compare` (or assembled from
    /// cluster jobs). report.md, stats.json, curves.svg and curves.png are written into it.
    dir: PathBuf,
    /// Draw the paper's mean curves (SCOPE-reference.md §6) dashed on the plot.
    #[arg(long)]
    paper_overlay: bool,
    /// Bootstrap resamples for the 95% CI of the difference in medians.
    #[arg(long, default_value_t = report::DEFAULT_BOOTSTRAP as u64,
          value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    bootstrap: u64,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The arm every other arm is tested against (default: the experiment's control, else raw).
    #[arg(long)]
    control: Option<String>,
    /// Only these arms (comma-separated, in this order) and the control.
    #[arg(long, value_delimiter = ',')]
    arms: Option<Vec<String>>,
    /// An arm from another run tree beside these: NAME=OTHERDIR/ARM (repeatable), e.g. the
    /// authors' runs imported with `scope import authors`.
    #[arg(long, value_name = "NAME=DIR")]
    add: Vec<String>,
    /// Centred moving-average window (generations or points) for the curve plots.
    #[arg(long, default_value_t = 1)]
    smooth: usize,
    /// Write report.md, stats.json and the plots here instead of into DIR.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `scope report`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut add = Vec::new();
    for a in &args.add {
        let (name, dir) = a
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("--add {a}: expected NAME=OTHERDIR/ARM"))?;
        scope::experiment::check_arm_name(name).map_err(|e| anyhow::anyhow!("--add {a}: {e}"))?;
        add.push((name.to_string(), PathBuf::from(dir)));
    }
    if args.smooth == 0 {
        anyhow::bail!("--smooth = 0: must be at least 1 (1 = no smoothing)");
    }
    let opts = ReportOptions {
        paper_overlay: args.paper_overlay,
        bootstrap: args.bootstrap as usize,
        seed: args.seed,
        control: args.control.clone(),
        arms: args.arms.clone(),
        add,
        smooth: args.smooth,
        out: args.out.clone(),
        ..ReportOptions::default()
    };
    let (rep, files) = report::write_report(&args.dir, &opts)
        .with_context(|| format!("scope report {}", args.dir.display()))?;
    print_summary(&rep);
    for w in &rep.warnings {
        eprintln!("warning: {w}");
    }
    let mut written = vec![files.markdown, files.stats];
    written.extend(files.svg);
    written.extend(files.png);
    for w in written {
        println!("wrote {}", w.display());
    }
    Ok(())
}

/// Prints the headline numbers of a report: per method the runs and final mean, per comparison
/// the one-sided Mann-Whitney test on the final best-so-far, and the skipped runs.
pub fn print_summary(rep: &report::Report) {
    for m in &rep.methods {
        let fin = m
            .final_generation
            .as_ref()
            .map(|s| format!("final {:.2} m", s.mean))
            .unwrap_or_else(|| "no usable run".into());
        println!("{}: {} runs ({} skipped), {fin}", m.name, m.runs, m.skipped);
    }
    if rep.vs_control.len() > 1 || rep.comparisons.is_empty() {
        if let Some(c) = &rep.control {
            for r in &rep.vs_control {
                println!(
                    "{} vs {c} (final generation): median diff {:+.2} m, p = {} ({} {} {c}), Holm p = {}{}",
                    r.arm,
                    r.median_diff.estimate,
                    report::fmt_p(r.p),
                    r.arm,
                    match r.tested {
                        scope::stats::Alternative::Less => "<",
                        scope::stats::Alternative::TwoSided => "≠",
                        scope::stats::Alternative::Greater => ">",
                    },
                    report::fmt_p(r.p_holm),
                    if r.significant { " *" } else { "" }
                );
            }
        }
    } else {
        for c in &rep.comparisons {
            let mw = &c.best_so_far.mann_whitney;
            println!(
                "{} > {} (best so far): U = {}, p = {} ({})",
                c.a,
                c.b,
                mw.u,
                report::fmt_p(mw.p),
                mw.method
            );
        }
    }
    for s in &rep.skipped {
        println!("skipped {}: {}", s.path, s.reason);
    }
}
