//! `scope stats`: statistical tests on users' own data.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use scope::stats::{self, Alternative, Method};

/// Subcommands of `scope stats`.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Mann–Whitney U test of two samples (files with one number per line; blank lines and
    /// lines starting with '#' are ignored). Prints JSON: u (the first sample's U, scipy's
    /// convention), p, method, n1, n2, cliffs_delta, a12, and bootstrap CIs of the median
    /// difference and (both samples positive) of the ratio of medians.
    MannWhitney(MannWhitneyArgs),
    /// Holm–Bonferroni adjustment of p-values (as statsmodels' multipletests "holm"). Prints
    /// JSON: the adjusted p-values in the given order and which are below --alpha.
    Holm(HolmArgs),
}

/// Arguments of `scope stats holm`.
#[derive(clap::Args)]
pub struct HolmArgs {
    /// The p-values, each in [0, 1].
    #[arg(required = true, allow_negative_numbers = true)]
    p: Vec<f64>,
    /// Significance level.
    #[arg(long, default_value_t = 0.05)]
    alpha: f64,
}

/// Arguments of `scope stats mann-whitney`.
#[derive(clap::Args)]
pub struct MannWhitneyArgs {
    /// First sample (its U is reported).
    a: PathBuf,
    /// Second sample.
    b: PathBuf,
    /// Alternative hypothesis about the first sample: greater, less or two-sided.
    #[arg(long, default_value = "two-sided")]
    alternative: Alternative,
    /// p-value method: auto (exact if a sample has ≤ 8 values and there are no ties, as
    /// scipy), exact or asymptotic.
    #[arg(long, default_value = "auto")]
    method: Method,
    /// Bootstrap resamples for the 95% CIs of the difference in medians and (both samples
    /// positive) of their ratio (0: skip both).
    #[arg(long, default_value_t = scope::report::DEFAULT_BOOTSTRAP)]
    bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// Runs `scope stats`.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::MannWhitney(args) => mann_whitney(args),
        Command::Holm(args) => {
            let adj = stats::holm(&args.p)?;
            let out = serde_json::json!({
                "p": args.p,
                "p_holm": adj,
                "reject": adj.iter().map(|&q| q < args.alpha).collect::<Vec<_>>(),
                "alpha": args.alpha,
            });
            println!("{}", serde_json::to_string_pretty(&out)?);
            Ok(())
        }
    }
}

fn mann_whitney(args: MannWhitneyArgs) -> anyhow::Result<()> {
    let a = read_numbers(&args.a)?;
    let b = read_numbers(&args.b)?;
    let r = stats::mann_whitney_u(&a, &b, args.alternative, args.method)?;
    let mut out = serde_json::json!({
        "u": r.u,
        "u2": r.u2,
        "p": r.p,
        "method": r.method,
        "alternative": r.alternative,
        "n1": r.n1,
        "n2": r.n2,
        "ties": r.ties,
        "z": r.z,
        "cliffs_delta": stats::cliffs_delta(&a, &b)?,
        "a12": stats::vargha_delaney_a12(&a, &b)?,
        "median_a": stats::median(&a)?,
        "median_b": stats::median(&b)?,
    });
    if args.bootstrap > 0 {
        let ci = stats::bootstrap_median_diff_ci(&a, &b, args.bootstrap, 0.95, args.seed)?;
        out["median_diff_ci95"] = serde_json::to_value(ci)?;
        // The ratio only where it means something: both samples positive (distances).
        if a.iter().chain(&b).all(|x| *x > 0.0) {
            let r = stats::bootstrap_median_ratio_ci(&a, &b, args.bootstrap, 0.95, args.seed)?;
            out["median_ratio_ci95"] = serde_json::to_value(r)?;
        }
    }
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// Reads one finite number per line; blank lines and `#` comments are skipped. A bad line is
/// a one-line error naming the file and the 1-based line number.
pub fn read_numbers(path: &Path) -> anyhow::Result<Vec<f64>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut values = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => values.push(v),
            _ => bail!(
                "{}:{}: {t:?} is not a finite number (expected one number per line)",
                path.display(),
                i + 1
            ),
        }
    }
    if values.is_empty() {
        bail!("{}: no numbers found", path.display());
    }
    Ok(values)
}
