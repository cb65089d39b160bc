//! `scope report`: statistics, curve plots and a markdown report for a run tree
//! `DIR/<method>/run-<i>/` (the run-folder contract in docs/design.md).
//!
//! [`load_tree`] reads the finished runs (and says which were skipped and why), [`analyse`]
//! computes everything into a serialisable [`Report`] (written as `stats.json`),
//! [`render_markdown`] turns it into `report.md`, and [`write_report`] does all of it and also
//! draws `curves.svg` / `curves.png`. Every file is written atomically.
//!
//! Definitions used throughout:
//! - the curve of a run: generation 0 = mean fitness of the initial population, generation
//!   g ≥ 1 = mean of that generation's children (two in the SSGA);
//! - final-generation fitness of a run = the last point of its curve; best-so-far = its best
//!   evaluation;
//! - a method's mean curve = the mean over its runs at each generation (over the generations
//!   every run has), with the 95% Student-t CI of that mean as the band;
//! - comparisons: every method against the control (`--control`, the experiment's, else `raw`
//!   if there is a `raw` folder), else the first two methods in report order; one-sided, H₁:
//!   the first method is better. A pair is written (control, arm) when the experiment states
//!   that the arm is `less` than the control, so H₁ is the stated direction.
//!
//! Replay hook: if `DIR/<method>/`[`REPLAY_FILE`] exists (a self-contained page written by
//! `scope replay` for that method's best genome), the report links it; otherwise it prints the
//! command that writes it.

mod load;
mod markdown;
pub mod multi;
pub mod qd;

use std::path::Path;

use serde::Serialize;

use crate::plots::{self, CurveSeries, ReferenceCurve};
use crate::stats::{self, Alternative, BootstrapCi, MannWhitney, Method, StatsError, Summary};

pub use load::{
    MethodRuns, RunData, RunTree, Skipped, SummaryFile, load_run, load_tree, method_order,
    read_curve,
};
pub use markdown::{fmt_p, render_markdown};

/// The name of the replay page of a method's best genome, looked for in `DIR/<method>/`.
pub const REPLAY_FILE: &str = "best-replay.html";

/// Default number of bootstrap resamples.
pub const DEFAULT_BOOTSTRAP: usize = 10_000;

/// What can go wrong in `scope report`.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file or folder could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// No `DIR/<method>/run-<i>/` folder at all.
    #[error("no run folders under {0} (expected {0}/<method>/run-<i>/)")]
    NoRuns(String),
    /// A statistic failed (e.g. bad option).
    #[error(transparent)]
    Stats(#[from] StatsError),
    /// Plotting failed.
    #[error(transparent)]
    Plot(#[from] plots::PlotError),
    /// Serialising `stats.json` failed.
    #[error("serialising stats.json: {0}")]
    Json(#[from] serde_json::Error),
}

/// Options of `scope report`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReportOptions {
    /// Draw the paper's curves (SCOPE-reference.md §6) dashed on the plot.
    pub paper_overlay: bool,
    /// Bootstrap resamples for the CI of the median difference (≥ 1).
    pub bootstrap: usize,
    /// Seed of the bootstrap streams.
    pub seed: u64,
    /// The arm every other arm is tested against (default: the experiment's `control`, else
    /// `raw` if there is one).
    pub control: Option<String>,
    /// Only these arms (and the control), in this order; `None`: every arm of the tree.
    pub arms: Option<Vec<String>>,
    /// Arms from other run trees, `(name, OTHERDIR/ARM)`, reported beside this tree's.
    pub add: Vec<(String, std::path::PathBuf)>,
    /// Centred moving-average window for the curve plots (1 = none).
    pub smooth: usize,
    /// Significance level of the adjusted tests.
    pub alpha: f64,
    /// Where report.md, stats.json and the plots go (default: the tree).
    pub out: Option<std::path::PathBuf>,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            paper_overlay: false,
            bootstrap: DEFAULT_BOOTSTRAP,
            seed: 0,
            control: None,
            arms: None,
            add: Vec::new(),
            smooth: 1,
            alpha: 0.05,
            out: None,
        }
    }
}

/// A method's mean curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurveStats {
    /// Last generation of the mean curve (the curves have `generations + 1` points).
    pub generations: usize,
    /// Mean over runs at each generation.
    pub mean: Vec<f64>,
    /// Lower edge of the 95% CI of the mean (= mean with one run).
    pub lo: Vec<f64>,
    /// Upper edge of the 95% CI of the mean.
    pub hi: Vec<f64>,
    /// Area under the mean curve, trapezoid rule over generations (m·generations).
    pub auc: f64,
}

/// The run with the best evaluation of a method, and how to watch it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BestRun {
    /// Run index `i` of `run-<i>`.
    pub index: u64,
    /// Its best fitness (m).
    pub best_so_far: f64,
    /// Path of its `best.json`, relative to the report's folder when inside it.
    pub genome: String,
    /// Path of the method's replay page (beside its runs), relative to the report's folder
    /// when inside it, if the page exists.
    pub replay: Option<String>,
    /// The command that renders the replay page when it does not exist.
    pub replay_command: String,
}

/// Everything reported about one method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodReport {
    /// Method folder name.
    pub name: String,
    /// Usable (finished) runs.
    pub runs: usize,
    /// Runs skipped (see the report's `skipped` list).
    pub skipped: usize,
    /// Run indices used, in order (matching `final_values` and `best_values`).
    pub run_indices: Vec<u64>,
    /// Seeds of the runs used, where recorded.
    pub seeds: Vec<Option<u64>>,
    /// Distinct genome lengths (parameters per chromosome) of the runs used that record one.
    pub genome_len: Vec<usize>,
    /// Distinct numbers of genes that can affect the gait (fewer than `genome_len` for raw
    /// `first54`), where recorded.
    pub active_genes: Vec<usize>,
    /// Distinct final generations of the runs used.
    pub generations: Vec<usize>,
    /// Final-generation fitness per run (m).
    pub final_values: Vec<f64>,
    /// Best-so-far fitness per run (m).
    pub best_values: Vec<f64>,
    /// Summary of `final_values`.
    pub final_generation: Option<Summary>,
    /// Summary of `best_values`.
    pub best_so_far: Option<Summary>,
    /// The mean curve.
    pub curve: Option<CurveStats>,
    /// Evaluations done by the end of each generation of the mean curve (its x axis in
    /// evaluations; the first run's, which all runs of an arm share).
    pub curve_evals: Option<Vec<u64>>,
    /// The best run.
    pub best_run: Option<BestRun>,
    /// Mean wall-clock seconds per run, where recorded.
    pub wall_s_mean: Option<f64>,
}

/// One measure (final-generation or best-so-far fitness) compared between two methods.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairTest {
    /// One-sided Mann–Whitney U, H₁: `a` > `b` (scipy's auto method choice).
    pub mann_whitney: MannWhitney,
    /// Cliff's delta of `a` vs `b`.
    pub cliffs_delta: f64,
    /// Vargha–Delaney A12 of `a` vs `b`.
    pub a12: f64,
    /// mean(a) − mean(b).
    pub mean_diff: f64,
    /// median(a) − median(b) with its percentile-bootstrap 95% CI.
    pub median_diff: BootstrapCi,
}

/// Two mean curves compared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurveComparison {
    /// Last generation of the common range compared (0 ..= generations).
    pub generations: usize,
    /// AUC of `a`'s mean curve over the common range.
    pub auc_a: f64,
    /// AUC of `b`'s mean curve over the common range.
    pub auc_b: f64,
    /// auc_a / auc_b.
    pub auc_ratio: f64,
    /// First generation at which `a`'s mean curve is above `b`'s.
    pub first_above: Option<usize>,
    /// Generation from which `a`'s mean curve stays above `b`'s to the end of the common range
    /// ([`stats::overtake_generation`]).
    pub overtakes_at: Option<usize>,
    /// Window (generations) of the centred moving average used for the `_smoothed` fields:
    /// [`smoothing_window`] of the common range.
    pub smoothing_window: usize,
    /// [`Self::first_above`] on the smoothed mean curves.
    pub first_above_smoothed: Option<usize>,
    /// [`Self::overtakes_at`] on the smoothed mean curves.
    pub overtakes_at_smoothed: Option<usize>,
}

/// The moving-average window used to read crossings of mean curves over `generations`
/// generations: the odd number nearest to 5% of them, `2·round(G/40) + 1` (1 up to 19
/// generations, 51 for 1000, 251 for 5000).
pub fn smoothing_window(generations: usize) -> usize {
    2 * ((generations + 20) / 40) + 1
}

/// `a` compared with `b`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The method hypothesised to be better.
    pub a: String,
    /// The reference method.
    pub b: String,
    /// Final-generation fitness.
    pub final_generation: PairTest,
    /// Best-so-far fitness.
    pub best_so_far: PairTest,
    /// Mean curves.
    pub curves: Option<CurveComparison>,
}

/// The paper's numbers (SCOPE-reference.md §6), reported beside ours.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperNumbers {
    /// Runs per method in the paper.
    pub runs: usize,
    /// Generations per run in the paper.
    pub generations: usize,
    /// Generations of the curve table.
    pub curve_generations: [u32; 8],
    /// SCOPE mean curve.
    pub scope_curve: [f64; 8],
    /// Baseline mean curve.
    pub baseline_curve: [f64; 8],
    /// SCOPE final-generation mean and sd.
    pub scope_final: [f64; 2],
    /// Baseline final-generation mean and sd.
    pub baseline_final: [f64; 2],
    /// SCOPE mean final best-so-far.
    pub scope_best: f64,
    /// Baseline mean final best-so-far.
    pub baseline_best: f64,
}

/// The paper's numbers, from SCOPE-reference.md §6: 500 runs × 5000 generations per method;
/// final SCOPE 14.24 (sd 3.2) vs baseline 11.88 (sd 3.6); best-so-far 15.94 vs 13.63.
pub const PAPER: PaperNumbers = PaperNumbers {
    runs: 500,
    generations: 5000,
    curve_generations: plots::PAPER_GENERATIONS,
    scope_curve: plots::PAPER_SCOPE_CURVE,
    baseline_curve: plots::PAPER_BASELINE_CURVE,
    scope_final: [14.24, 3.2],
    baseline_final: [11.88, 3.6],
    scope_best: 15.94,
    baseline_best: 13.63,
};

/// Everything `scope report` computes; serialised as `stats.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Version of the `scope` crate that wrote it.
    pub version: &'static str,
    /// The run tree.
    pub dir: String,
    /// Options used.
    pub options: ReportOptions,
    /// Methods in report order.
    pub methods: Vec<MethodReport>,
    /// Pairwise comparisons.
    pub comparisons: Vec<Comparison>,
    /// Runs left out, with reasons.
    pub skipped: Vec<Skipped>,
    /// Inconsistencies noticed.
    pub warnings: Vec<String>,
    /// The paper's numbers.
    pub paper: PaperNumbers,
    /// The control arm every other arm is tested against, if there is one.
    pub control: Option<String>,
    /// Each arm against the control, p-values Holm-adjusted across the arms.
    pub vs_control: Vec<multi::ArmVsControl>,
    /// Gait maps (MAP-Elites arms), if the tree has any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qd: Option<qd::QdReport>,
}

/// The pairs compared: `(m, "raw")` for every other method `m` if `raw` exists, else the first
/// two methods (in the given order). Methods without usable runs are left out.
pub fn comparison_pairs(methods: &[&str]) -> Vec<(String, String)> {
    if methods.contains(&"raw") {
        methods
            .iter()
            .filter(|m| **m != "raw")
            .map(|m| (m.to_string(), "raw".to_string()))
            .collect()
    } else if methods.len() >= 2 {
        vec![(methods[0].to_string(), methods[1].to_string())]
    } else {
        Vec::new()
    }
}

/// Mean curve and its 95% band over the generations all runs have.
fn mean_curve(runs: &[RunData]) -> Option<CurveStats> {
    let len = runs.iter().map(|r| r.curve.len()).min()?;
    if len == 0 {
        return None;
    }
    let (mut mean, mut lo, mut hi) = (Vec::new(), Vec::new(), Vec::new());
    let mut col = Vec::with_capacity(runs.len());
    for g in 0..len {
        col.clear();
        col.extend(runs.iter().map(|r| r.curve[g]));
        let m = stats::mean(&col).ok()?;
        let (l, h) = stats::mean_ci(&col, 0.95).unwrap_or((m, m));
        mean.push(m);
        lo.push(l);
        hi.push(h);
    }
    let auc = stats::trapezoid_auc(&mean);
    Some(CurveStats {
        generations: len - 1,
        mean,
        lo,
        hi,
        auc,
    })
}

fn distinct<T: Ord + Copy>(xs: impl Iterator<Item = T>) -> Vec<T> {
    let mut v: Vec<T> = xs.collect();
    v.sort();
    v.dedup();
    v
}

fn pair_test(
    a: (&str, &[f64]),
    b: (&str, &[f64]),
    measure: &str,
    opts: &ReportOptions,
) -> Result<PairTest, StatsError> {
    Ok(PairTest {
        mann_whitney: stats::mann_whitney_u(a.1, b.1, Alternative::Greater, Method::Auto)?,
        cliffs_delta: stats::cliffs_delta(a.1, b.1)?,
        a12: stats::vargha_delaney_a12(a.1, b.1)?,
        mean_diff: stats::mean(a.1)? - stats::mean(b.1)?,
        median_diff: median_diff_ci(a, b, measure, opts)?,
    })
}

/// `median(a) − median(b)` of arms `a` and `b` (name, values) on `measure` with its bootstrap
/// CI, the same interval wherever the report prints this quantity: the stream is seeded by the
/// (measure, arm pair) itself, and drawn in the pair's name order, so (b, a) gives the exact
/// negation of (a, b).
pub(crate) fn median_diff_ci(
    a: (&str, &[f64]),
    b: (&str, &[f64]),
    measure: &str,
    opts: &ReportOptions,
) -> Result<BootstrapCi, StatsError> {
    use sha2::{Digest, Sha256};
    let (first, second, flip) = if a.0 <= b.0 {
        (a, b, false)
    } else {
        (b, a, true)
    };
    let key = Sha256::digest(format!("{measure}\0{}\0{}", first.0, second.0).as_bytes());
    // Shifted: `sub_seed` adds 1 to its stream index.
    let key = u64::from_le_bytes(std::array::from_fn(|i| key[i])) >> 1;
    let seed = crate::inputs::sub_seed(opts.seed, key);
    let ci = stats::bootstrap_median_diff_ci(first.1, second.1, opts.bootstrap, 0.95, seed)?;
    Ok(if flip {
        BootstrapCi {
            estimate: -ci.estimate,
            lo: -ci.hi,
            hi: -ci.lo,
            ..ci
        }
    } else {
        ci
    })
}

/// Trials replayed on a best genome's page.
pub const REPLAY_TRIALS: usize = 3;

/// Writes `DIR/<method>/`[`REPLAY_FILE`] for the best run of every method (by best-so-far), so
/// the report can link a replay of what evolution found. Rewritten every time, since the best
/// run changes as runs finish; a genome that cannot be replayed costs its page (a warning),
/// not the report.
fn write_best_replays(tree: &RunTree) -> Vec<String> {
    let mut warnings = Vec::new();
    for m in &tree.methods {
        let Some(best) = m
            .runs
            .iter()
            .max_by(|a, b| a.best_so_far.total_cmp(&b.best_so_far))
        else {
            continue;
        };
        let genome = best.path.join(crate::evolve::files::BEST);
        // Beside the arm's own runs: an arm added from another tree keeps its page there, and
        // this tree gains no folder that is not an arm.
        let page = arm_folder(best).join(REPLAY_FILE);
        let result = crate::evolve::BestGenome::read(&genome)
            .map_err(|e| e.to_string())
            .and_then(|g| crate::replay::render_best(&g, REPLAY_TRIALS).map_err(|e| e.to_string()))
            .and_then(|html| {
                crate::io::write_atomic(&page, html.as_bytes()).map_err(|e| e.to_string())
            });
        if let Err(e) = result {
            warnings.push(format!("{}: replay not written: {e}", page.display()));
        }
    }
    warnings
}

/// Computes the whole report from a loaded tree.
/// The folder of a run's arm (`DIR/<arm>` for `DIR/<arm>/run-<i>`).
fn arm_folder(run: &RunData) -> &Path {
    run.path.parent().unwrap_or(Path::new("."))
}

/// A link from the report's folder to `path`: relative when `path` is inside it (a report in
/// its own tree), else the path as given (a report written elsewhere with `--out`).
fn link(path: &Path, out_dir: &Path) -> String {
    path.strip_prefix(out_dir)
        .unwrap_or(path)
        .display()
        .to_string()
}

pub fn analyse(tree: &RunTree, opts: &ReportOptions) -> Result<Report, ReportError> {
    let out_dir = opts.out.as_deref().unwrap_or(&tree.dir);
    if opts.bootstrap == 0 {
        return Err(StatsError::OutOfRange {
            what: "--bootstrap",
            value: "0".into(),
            allowed: "at least 1",
        }
        .into());
    }
    let mut warnings = tree.warnings.clone();
    let methods = tree
        .methods
        .iter()
        .map(|m| method_report(tree, m, out_dir, &mut warnings))
        .collect::<Vec<_>>();
    let comparisons = comparisons(tree, &methods, opts)?;
    let control = multi::control_of(tree, opts, &methods);
    let vs_control = match &control {
        Some(c) => multi::against_control(tree, &methods, c, opts)?,
        None => Vec::new(),
    };
    let qd = qd::analyse(tree, opts, control.as_deref())?;
    Ok(Report {
        version: env!("CARGO_PKG_VERSION"),
        dir: tree.dir.display().to_string(),
        options: opts.clone(),
        methods,
        comparisons,
        skipped: tree.skipped.clone(),
        warnings,
        paper: PAPER,
        control,
        vs_control,
        qd,
    })
}

/// One method's numbers: per-run values, their summaries, the mean curve and the best run.
fn method_report(
    tree: &RunTree,
    m: &MethodRuns,
    out_dir: &Path,
    warnings: &mut Vec<String>,
) -> MethodReport {
    let final_values: Vec<f64> = m.runs.iter().map(|r| r.final_mean).collect();
    let best_values: Vec<f64> = m.runs.iter().map(|r| r.best_so_far).collect();
    let generations = distinct(m.runs.iter().map(|r| r.curve.len() - 1));
    if generations.len() > 1 {
        warnings.push(format!(
            "{}: runs have different lengths ({generations:?} generations); the mean curve \
             stops at the shortest, final values are each run's own last generation",
            m.name
        ));
    }
    let best_run = m
        .runs
        .iter()
        .max_by(|a, b| a.best_so_far.total_cmp(&b.best_so_far))
        .map(|r| {
            let replay = arm_folder(r).join(REPLAY_FILE);
            BestRun {
                index: r.index,
                best_so_far: r.best_so_far,
                genome: link(&r.path.join(crate::evolve::files::BEST), out_dir),
                replay: replay.is_file().then(|| link(&replay, out_dir)),
                replay_command: format!(
                    "scope replay --genome {} --out {}",
                    r.path.join(crate::evolve::files::BEST).display(),
                    replay.display()
                ),
            }
        });
    let walls: Vec<f64> = m.runs.iter().filter_map(|r| r.wall_s).collect();
    MethodReport {
        name: m.name.clone(),
        runs: m.runs.len(),
        skipped: tree.skipped.iter().filter(|s| s.method == m.name).count(),
        run_indices: m.runs.iter().map(|r| r.index).collect(),
        seeds: m.runs.iter().map(|r| r.seed).collect(),
        genome_len: distinct(m.runs.iter().filter_map(|r| r.genome_len)),
        active_genes: distinct(m.runs.iter().filter_map(|r| r.active_genes)),
        curve_evals: mean_curve(&m.runs).and_then(|c| {
            m.runs
                .first()
                .map(|r| r.evals_at.iter().take(c.mean.len()).copied().collect())
        }),
        generations,
        final_generation: stats::describe(&final_values).ok(),
        best_so_far: stats::describe(&best_values).ok(),
        final_values,
        best_values,
        curve: mean_curve(&m.runs),
        best_run,
        wall_s_mean: stats::mean(&walls).ok(),
    }
}

/// The pairwise comparisons: each arm against the control (ordered so that the one-sided
/// "first > second" is the experiment's stated direction), or every pair without a control.
fn comparisons(
    tree: &RunTree,
    methods: &[MethodReport],
    opts: &ReportOptions,
) -> Result<Vec<Comparison>, ReportError> {
    let with_runs: Vec<&str> = methods
        .iter()
        .filter(|m| m.runs > 0)
        .map(|m| m.name.as_str())
        .collect();
    let mut comparisons = Vec::new();
    let pairs = match multi::control_of(tree, opts, methods) {
        // Each pair is ordered so that its one-sided "first > second" is the experiment's
        // stated direction: an arm predicted below the control is tested as control > arm.
        Some(c) if with_runs.contains(&c.as_str()) => with_runs
            .iter()
            .filter(|m| **m != c)
            .map(|m| match multi::stated(tree, m) {
                Some(Alternative::Less) => (c.clone(), m.to_string()),
                _ => (m.to_string(), c.clone()),
            })
            .collect(),
        _ => comparison_pairs(&with_runs),
    };
    for (a, b) in pairs {
        let find = |n: &str| methods.iter().find(|m| m.name == n);
        let (Some(ma), Some(mb)) = (find(&a), find(&b)) else {
            continue;
        };
        let curves = match (&ma.curve, &mb.curve) {
            (Some(ca), Some(cb)) => {
                let len = ca.mean.len().min(cb.mean.len());
                let (ya, yb) = (&ca.mean[..len], &cb.mean[..len]);
                let (auc_a, auc_b) = (stats::trapezoid_auc(ya), stats::trapezoid_auc(yb));
                let w = smoothing_window(len - 1);
                let (sa, sb) = (stats::moving_average(ya, w), stats::moving_average(yb, w));
                Some(CurveComparison {
                    generations: len - 1,
                    smoothing_window: w,
                    first_above_smoothed: stats::first_above(&sa, &sb),
                    overtakes_at_smoothed: stats::overtake_generation(&sa, &sb),
                    auc_a,
                    auc_b,
                    auc_ratio: auc_a / auc_b,
                    first_above: stats::first_above(ya, yb),
                    overtakes_at: stats::overtake_generation(ya, yb),
                })
            }
            _ => None,
        };
        comparisons.push(Comparison {
            final_generation: pair_test(
                (&ma.name, &ma.final_values),
                (&mb.name, &mb.final_values),
                "final",
                opts,
            )?,
            best_so_far: pair_test(
                (&ma.name, &ma.best_values),
                (&mb.name, &mb.best_values),
                "best",
                opts,
            )?,
            curves,
            a,
            b,
        });
    }
    Ok(comparisons)
}

/// The plot's series (methods with a curve, in report order) and reference curves.
pub fn plot_inputs(report: &Report) -> (Vec<CurveSeries>, Vec<ReferenceCurve>) {
    let mut series = Vec::new();
    let mut reference = Vec::new();
    for m in report.methods.iter() {
        let Some(c) = &m.curve else { continue };
        let w = report.options.smooth.max(1);
        let sm = |v: &Vec<f64>| {
            if w > 1 {
                stats::moving_average(v, w)
            } else {
                v.clone()
            }
        };
        series.push(CurveSeries {
            label: m.name.clone(),
            x: None,
            mean: sm(&c.mean),
            lo: sm(&c.lo),
            hi: sm(&c.hi),
        });
        if report.options.paper_overlay
            && let Some((label, ys)) = plots::paper_curve(&m.name)
        {
            reference.push(ReferenceCurve {
                label: label.to_string(),
                colour_of: Some(series.len() - 1),
                points: plots::PAPER_GENERATIONS
                    .iter()
                    .zip(ys)
                    .map(|(&g, y)| (g as f64, y))
                    .collect(),
            });
        }
    }
    (series, reference)
}

/// The files written by [`write_report`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReportFiles {
    /// `DIR/report.md`.
    pub markdown: std::path::PathBuf,
    /// `DIR/stats.json`.
    pub stats: std::path::PathBuf,
    /// `DIR/curves.svg` (`None` if no method has a curve).
    pub svg: Option<std::path::PathBuf>,
    /// `DIR/curves.png` (`None` if no method has a curve).
    pub png: Option<std::path::PathBuf>,
}

/// Loads `dir`, analyses it and writes `report.md`, `stats.json`, `curves.svg` and
/// `curves.png` into it (each atomically). Returns the report and the paths.
pub fn write_report(
    dir: &Path,
    opts: &ReportOptions,
) -> Result<(Report, ReportFiles), ReportError> {
    let mut tree = load_tree(dir)?;
    multi::add_and_select(&mut tree, opts)?;
    // The report's own files go to `opts.out` (default: the tree), e.g. one report per question
    // of a study whose arms share one tree.
    let out = opts.out.clone().unwrap_or_else(|| dir.to_path_buf());
    std::fs::create_dir_all(&out).map_err(|source| ReportError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let replay_warnings = write_best_replays(&tree);
    let mut report = analyse(&tree, opts)?;
    report.warnings.extend(replay_warnings);
    let io_err = |path: &Path| {
        let path = path.display().to_string();
        move |source| ReportError::Io { path, source }
    };
    let (series, reference) = plot_inputs(&report);
    let (mut svg, mut png) = (None, None);
    if !series.is_empty() {
        let title = "Fitness over generations (mean over runs)";
        // Text layout needs a system font (fontconfig's sans-serif, on Debian
        // fonts-dejavu-core), for the SVG too; without one the report is still written, with a
        // warning instead of the plot.
        let svg_path = out.join("curves.svg");
        match plots::curves_svg(title, &series, &reference) {
            Ok(text) => {
                crate::io::write_atomic(&svg_path, text.as_bytes()).map_err(io_err(&svg_path))?;
                svg = Some(svg_path);
            }
            Err(e) => report.warnings.push(format!("curves.svg not written: {e}")),
        }
        let png_path = out.join("curves.png");
        match plots::write_curves_png(&png_path, title, &series, &reference) {
            Ok(()) => png = Some(png_path),
            Err(e) => report.warnings.push(format!("curves.png not written: {e}")),
        }
    }
    let (forest, evals_plot) = multi::write_plots(&out, &mut report)?;
    if let Some(mut q) = report.qd.take() {
        qd::write_plots(&tree, &mut q, &out, &mut report.warnings);
        report.qd = Some(q);
    }
    let stats_path = out.join("stats.json");
    let mut json = serde_json::to_string_pretty(&report)?;
    json.push('\n');
    crate::io::write_atomic(&stats_path, json.as_bytes()).map_err(io_err(&stats_path))?;
    let md_path = out.join("report.md");
    let image = match (&png, &svg) {
        (Some(_), _) => Some("curves.png"),
        (None, Some(_)) => Some("curves.svg"),
        (None, None) => None,
    };
    let md = render_markdown(&report, image)
        + &multi::render_markdown(&report, forest.as_deref(), evals_plot.as_deref())
        + &report
            .qd
            .as_ref()
            .map(qd::render_markdown)
            .unwrap_or_default();
    crate::io::write_atomic(&md_path, md.as_bytes()).map_err(io_err(&md_path))?;
    Ok((
        report,
        ReportFiles {
            markdown: md_path,
            stats: stats_path,
            svg,
            png,
        },
    ))
}
