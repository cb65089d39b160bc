//! Many arms against one control: the statistics many comparisons need, a forest plot, the
//! curves by evaluations, and the markdown section.
//!
//! For each arm A ≠ control C (final-generation fitness of each run; best so far as a
//! secondary measure):
//! - one-sided Mann–Whitney U both ways, p(A > C) and p(A < C) (scipy's conventions); the
//!   **tested** alternative is the one the experiment states for the arm (`greater`, `less`, or
//!   `two-sided`: twice the smaller one-sided p), else the direction the data shows (the sign of
//!   the difference in medians; the report says which, and that choosing it after the fact
//!   makes the test exploratory);
//! - the tested p-values Holm–Bonferroni-adjusted across the arms
//!   (p₍ᵢ₎ ↦ max_{j≤i} min(1, (m − j + 1)·p₍ⱼ₎)), significant at `alpha` (0.05);
//! - Cliff's δ and Vargha–Delaney A12 of A vs C, the difference in means, and the difference in
//!   medians with its percentile-bootstrap 95% CI;
//! - the areas under the mean curves over evaluations (trapezoid, over the evaluations both
//!   curves reach), their ratio, and the evaluation from which A's mean curve stays above C's.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{MethodReport, Report, ReportError, ReportOptions, RunTree, load_run};
use crate::plots::{self, CurveSeries, ForestRow};
use crate::stats::{self, Alternative, BootstrapCi, Method};

/// One arm against the control.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmVsControl {
    /// The arm.
    pub arm: String,
    /// Runs of the arm and of the control used.
    pub n: [usize; 2],
    /// The direction the experiment states for the arm, if any.
    pub stated: Option<Alternative>,
    /// The direction the data shows (the sign of the difference in medians; `two-sided` when
    /// they are equal).
    pub observed: Alternative,
    /// The direction tested: `stated`, else `observed` (`greater` when equal).
    pub tested: Alternative,
    /// One-sided p of arm > control, final generation.
    pub p_greater: f64,
    /// One-sided p of arm < control, final generation.
    pub p_less: f64,
    /// The tested p, final generation.
    pub p: f64,
    /// `p` Holm-adjusted across the arms.
    pub p_holm: f64,
    /// Whether `p_holm` < alpha.
    pub significant: bool,
    /// The tested p on the best-so-far fitness, and Holm-adjusted across the arms.
    pub best_p: [f64; 2],
    /// Cliff's delta of arm vs control (final generation).
    pub cliffs_delta: f64,
    /// Vargha–Delaney A12 of arm vs control (final generation).
    pub a12: f64,
    /// mean(arm) − mean(control), final generation.
    pub mean_diff: f64,
    /// median(arm) − median(control) with its bootstrap CI, final generation.
    pub median_diff: BootstrapCi,
    /// Evaluations over which the curves are compared (the shorter of the two).
    pub evaluations: u64,
    /// Areas under the mean curves over evaluations (m·evaluations): arm, control.
    pub auc: [f64; 2],
    /// `auc[0] / auc[1]`.
    pub auc_ratio: f64,
    /// The evaluation from which the arm's mean curve stays above the control's to the end of
    /// the common range (`None`: it does not end above).
    pub overtakes_at_evaluation: Option<u64>,
}

/// The control of a report: `--control`, else the experiment's, else `raw` when there are other
/// arms.
pub fn control_of(
    tree: &RunTree,
    opts: &ReportOptions,
    methods: &[MethodReport],
) -> Option<String> {
    let with_runs: Vec<&str> = methods
        .iter()
        .filter(|m| m.runs > 0)
        .map(|m| m.name.as_str())
        .collect();
    let c = opts.control.clone().or_else(|| {
        crate::experiment::read_recorded(&tree.dir)
            .ok()
            .flatten()
            .and_then(|r| r.control)
    });
    match c {
        Some(c) => Some(c),
        None if with_runs.contains(&"raw") && with_runs.len() >= 2 => Some("raw".into()),
        None => None,
    }
}

/// Adds the `--add` arms (runs of another tree's arm folder) and keeps only the `--arms` ones
/// (and the control).
pub fn add_and_select(tree: &mut RunTree, opts: &ReportOptions) -> Result<(), ReportError> {
    for (name, dir) in &opts.add {
        let mut runs = Vec::new();
        let entries = std::fs::read_dir(dir).map_err(|source| ReportError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        let mut idx: Vec<(u64, PathBuf)> = entries
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.strip_prefix("run-")
                    .and_then(|i| i.parse().ok())
                    .map(|i| (i, e.path()))
            })
            .collect();
        idx.sort();
        for (i, p) in idx {
            match load_run(&p, i) {
                Ok((r, w)) => {
                    tree.warnings.extend(w);
                    runs.push(r);
                }
                Err(reason) => tree.skipped.push(super::Skipped {
                    method: name.clone(),
                    path: p.display().to_string(),
                    reason,
                }),
            }
        }
        tree.methods.retain(|m| &m.name != name);
        tree.methods.push(super::MethodRuns {
            name: name.clone(),
            runs,
        });
    }
    if let Some(keep) = &opts.arms {
        let mut order: Vec<String> = keep.clone();
        if let Some(c) = &opts.control
            && !order.contains(c)
        {
            order.push(c.clone());
        }
        // An arm named with --add is asked for by name: --arms selects among this tree's arms
        // and does not drop it.
        for (name, _) in &opts.add {
            if !order.contains(name) {
                order.push(name.clone());
            }
        }
        for k in &order {
            if !tree.methods.iter().any(|m| &m.name == k) {
                return Err(ReportError::Io {
                    path: tree.dir.join(k).display().to_string(),
                    source: std::io::Error::other(format!(
                        "--arms: no arm {k:?} in the tree (it has {})",
                        tree.methods
                            .iter()
                            .map(|m| m.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
                });
            }
        }
        let mut picked = Vec::new();
        for k in &order {
            if let Some(pos) = tree.methods.iter().position(|m| &m.name == k) {
                picked.push(tree.methods.remove(pos));
            }
        }
        tree.methods = picked;
        tree.skipped.retain(|s| order.contains(&s.method));
    }
    Ok(())
}

/// The direction stated in the tree's `experiment.toml` for `arm` (against the control).
pub(super) fn stated(tree: &RunTree, arm: &str) -> Option<Alternative> {
    let r = crate::experiment::read_recorded(&tree.dir).ok().flatten()?;
    let k = r.arms.iter().position(|a| a == arm)?;
    match r.alternatives.get(k).map(String::as_str) {
        Some("greater") => Some(Alternative::Greater),
        Some("less") => Some(Alternative::Less),
        Some("two-sided") => Some(Alternative::TwoSided),
        _ => None,
    }
}

/// `y` (at `x`) linearly interpolated at `at`; `None` outside the range.
fn interp(x: &[f64], y: &[f64], at: f64) -> Option<f64> {
    if x.is_empty() || at < x[0] || at > *x.last()? {
        return None;
    }
    let k = x.partition_point(|&v| v < at);
    if k < x.len() && x[k] == at {
        return Some(y[k]);
    }
    let (x0, x1, y0, y1) = (x[k - 1], x[k], y[k - 1], y[k]);
    Some(y0 + (y1 - y0) * (at - x0) / (x1 - x0))
}

/// The curves of `a` and `c` on the control's evaluation grid, over the evaluations both reach.
fn common_curves(a: &MethodReport, c: &MethodReport) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let (ca, cc) = (a.curve.as_ref()?, c.curve.as_ref()?);
    let xa: Vec<f64> = a.curve_evals.as_ref()?.iter().map(|&e| e as f64).collect();
    let xc: Vec<f64> = c.curve_evals.as_ref()?.iter().map(|&e| e as f64).collect();
    let end = xa.last()?.min(*xc.last()?);
    let start = xa.first()?.max(*xc.first()?);
    let mut grid: Vec<f64> = xa
        .iter()
        .chain(&xc)
        .copied()
        .filter(|&x| x >= start && x <= end)
        .collect();
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let ya: Vec<f64> = grid
        .iter()
        .filter_map(|&g| interp(&xa, &ca.mean, g))
        .collect();
    let yc: Vec<f64> = grid
        .iter()
        .filter_map(|&g| interp(&xc, &cc.mean, g))
        .collect();
    (ya.len() == grid.len() && yc.len() == grid.len() && grid.len() >= 2).then_some((grid, ya, yc))
}

fn trapezoid(x: &[f64], y: &[f64]) -> f64 {
    x.windows(2)
        .zip(y.windows(2))
        .map(|(xw, yw)| 0.5 * (yw[0] + yw[1]) * (xw[1] - xw[0]))
        .sum()
}

/// Every arm with runs against `control` (see the module docs).
pub fn against_control(
    tree: &RunTree,
    methods: &[MethodReport],
    control: &str,
    opts: &ReportOptions,
) -> Result<Vec<ArmVsControl>, ReportError> {
    let Some(c) = methods.iter().find(|m| m.name == control && m.runs > 0) else {
        return Ok(Vec::new());
    };
    let mut rows = Vec::new();
    let mut best_ps = Vec::new();
    for a in methods.iter().filter(|m| m.name != control && m.runs > 0) {
        let (fa, fc) = (&a.final_values, &c.final_values);
        let mw = |alt| stats::mann_whitney_u(fa, fc, alt, Method::Auto);
        let (pg, pl) = (mw(Alternative::Greater)?.p, mw(Alternative::Less)?.p);
        let median_diff = super::median_diff_ci((&a.name, fa), (&c.name, fc), "final", opts)?;
        let observed = if median_diff.estimate > 0.0 {
            Alternative::Greater
        } else if median_diff.estimate < 0.0 {
            Alternative::Less
        } else {
            Alternative::TwoSided
        };
        let st = stated(tree, &a.name);
        let tested = st.unwrap_or(match observed {
            Alternative::Less => Alternative::Less,
            _ => Alternative::Greater,
        });
        // Two-sided: twice the smaller one-sided p (scipy's two-sided U test for continuous data).
        let p = match tested {
            Alternative::Less => pl,
            Alternative::Greater => pg,
            Alternative::TwoSided => (2.0 * pg.min(pl)).min(1.0),
        };
        let bp = stats::mann_whitney_u(&a.best_values, &c.best_values, tested, Method::Auto)?.p;
        best_ps.push(bp);
        let (evaluations, auc, auc_ratio, overtakes) = match common_curves(a, c) {
            Some((grid, ya, yc)) => {
                let (sa, sc) = (trapezoid(&grid, &ya), trapezoid(&grid, &yc));
                let over = stats::overtake_generation(&ya, &yc).map(|i| grid[i] as u64);
                (*grid.last().unwrap_or(&0.0) as u64, [sa, sc], sa / sc, over)
            }
            None => (0, [f64::NAN, f64::NAN], f64::NAN, None),
        };
        rows.push(ArmVsControl {
            arm: a.name.clone(),
            n: [fa.len(), fc.len()],
            stated: st,
            observed,
            tested,
            p_greater: pg,
            p_less: pl,
            p,
            p_holm: p,
            significant: false,
            best_p: [bp, bp],
            cliffs_delta: stats::cliffs_delta(fa, fc)?,
            a12: stats::vargha_delaney_a12(fa, fc)?,
            mean_diff: stats::mean(fa)? - stats::mean(fc)?,
            median_diff,
            evaluations,
            auc,
            auc_ratio,
            overtakes_at_evaluation: overtakes,
        });
    }
    let ps: Vec<f64> = rows.iter().map(|r| r.p).collect();
    let holm = stats::holm(&ps)?;
    let best_holm = stats::holm(&best_ps)?;
    for (r, (h, bh)) in rows.iter_mut().zip(holm.into_iter().zip(best_holm)) {
        r.p_holm = h;
        r.significant = h < opts.alpha;
        r.best_p[1] = bh;
    }
    Ok(rows)
}

/// Writes `forest.png/svg` (when there is a control) and `curves-evals.png/svg` (the mean curves
/// over evaluations); returns the images to embed. A plot that cannot be drawn is a warning.
pub fn write_plots(
    dir: &Path,
    report: &mut Report,
) -> Result<(Option<String>, Option<String>), ReportError> {
    let io = |p: &Path| {
        let path = p.display().to_string();
        move |source| ReportError::Io { path, source }
    };
    let mut forest = None;
    if let Some(c) = &report.control
        && !report.vs_control.is_empty()
    {
        let rows: Vec<ForestRow> = report
            .vs_control
            .iter()
            .map(|r| ForestRow {
                label: r.arm.clone(),
                estimate: r.median_diff.estimate,
                lo: r.median_diff.lo,
                hi: r.median_diff.hi,
                significant: r.significant,
            })
            .collect();
        let title = format!("Final-generation fitness vs {c}: difference in medians, 95% CI");
        let xl = "difference in medians (m per trial); filled: Holm-adjusted p < alpha";
        match plots::forest_svg(&title, xl, &rows) {
            Ok(svg) => {
                let p = dir.join("forest.svg");
                crate::io::write_atomic(&p, svg.as_bytes()).map_err(io(&p))?;
                let png = dir.join("forest.png");
                match plots::write_forest_png(&png, &title, xl, &rows) {
                    Ok(()) => forest = Some("forest.png".to_string()),
                    Err(e) => {
                        report.warnings.push(format!("forest.png not written: {e}"));
                        forest = Some("forest.svg".to_string());
                    }
                }
            }
            Err(e) => report
                .warnings
                .push(format!("forest plot not written: {e}")),
        }
    }
    let w = report.options.smooth.max(1);
    let series: Vec<CurveSeries> = report
        .methods
        .iter()
        .filter_map(|m| {
            let c = m.curve.as_ref()?;
            let x: Vec<f64> = m.curve_evals.as_ref()?.iter().map(|&e| e as f64).collect();
            let sm = |v: &Vec<f64>| {
                if w > 1 {
                    stats::moving_average(v, w)
                } else {
                    v.clone()
                }
            };
            Some(CurveSeries {
                label: m.name.clone(),
                x: Some(x),
                mean: sm(&c.mean),
                lo: sm(&c.lo),
                hi: sm(&c.hi),
            })
        })
        .collect();
    let mut evals = None;
    if !series.is_empty() {
        let title = "Fitness over evaluations (mean over runs)";
        match plots::curves_svg_with(title, "evaluations", &series, &[]) {
            Ok(svg) => {
                let p = dir.join("curves-evals.svg");
                crate::io::write_atomic(&p, svg.as_bytes()).map_err(io(&p))?;
                let png = dir.join("curves-evals.png");
                match plots::write_curves_png_with(&png, title, "evaluations", &series, &[]) {
                    Ok(()) => evals = Some("curves-evals.png".to_string()),
                    Err(e) => {
                        report
                            .warnings
                            .push(format!("curves-evals.png not written: {e}"));
                        evals = Some("curves-evals.svg".to_string());
                    }
                }
            }
            Err(e) => report
                .warnings
                .push(format!("curves-evals.svg not written: {e}")),
        }
    }
    Ok((forest, evals))
}

fn dir_name(a: Alternative) -> &'static str {
    match a {
        Alternative::Greater => ">",
        Alternative::Less => "<",
        Alternative::TwoSided => "≠",
    }
}

fn m2(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2}")
    } else {
        "–".into()
    }
}

/// The markdown section of the arms against the control (empty without a control).
pub fn render_markdown(report: &Report, forest: Option<&str>, evals: Option<&str>) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    if let Some(e) = evals {
        let _ = writeln!(out, "## Fitness over evaluations\n");
        let _ = writeln!(
            out,
            "![Fitness over evaluations]({e})\n\nThe same mean curves with evaluations on the x \
             axis, so that optimisers with different batch sizes (the GA: 2 per generation, an \
             ES: λ) compare at equal cost{}.\n",
            if report.options.smooth > 1 {
                format!(
                    "; smoothed with a centred {}-point moving average",
                    report.options.smooth
                )
            } else {
                String::new()
            }
        );
    }
    let Some(control) = &report.control else {
        return out;
    };
    if report.vs_control.is_empty() {
        return out;
    }
    let _ = writeln!(out, "## Each arm against the control `{control}`\n");
    let genes = |name: &str| -> String {
        report
            .methods
            .iter()
            .find(|m| m.name == name)
            .map(|m| {
                let g = m
                    .genome_len
                    .iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(",");
                let a = m
                    .active_genes
                    .iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(",");
                if a.is_empty() || a == g {
                    g
                } else {
                    format!("{g} ({a} active)")
                }
            })
            .unwrap_or_default()
    };
    let fin = |name: &str| -> String {
        report
            .methods
            .iter()
            .find(|m| m.name == name)
            .and_then(|m| m.final_generation.as_ref())
            .map(|s| match s.ci95 {
                Some([lo, hi]) => format!("{} [{}, {}]", m2(s.mean), m2(lo), m2(hi)),
                None => m2(s.mean),
            })
            .unwrap_or_default()
    };
    let _ = writeln!(
        out,
        "| arm | genes | runs | final mean [95% CI] | median diff vs {control} [95% CI] | test | p | Holm p | A12 | Cliff's δ | best so far: Holm p | AUC ratio (evaluations) | stays above from evaluation |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let _ = writeln!(
        out,
        "| **{control}** (control) | {} | {} | {} | – | – | – | – | – | – | – | – | – |",
        genes(control),
        report.vs_control[0].n[1],
        fin(control)
    );
    for r in &report.vs_control {
        let test = format!(
            "{} {} {control}{}",
            r.arm,
            dir_name(r.tested),
            if r.stated.is_some() {
                " (stated)"
            } else {
                " (as observed)"
            }
        );
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} [{}, {}] | {} | {} | {}{} | {:.3} | {:.3} | {} | {} | {} |",
            r.arm,
            genes(&r.arm),
            r.n[0],
            fin(&r.arm),
            m2(r.median_diff.estimate),
            m2(r.median_diff.lo),
            m2(r.median_diff.hi),
            test,
            super::fmt_p(r.p),
            super::fmt_p(r.p_holm),
            if r.significant { " *" } else { "" },
            r.a12,
            r.cliffs_delta,
            super::fmt_p(r.best_p[1]),
            if r.auc_ratio.is_finite() {
                format!("{:.3}", r.auc_ratio)
            } else {
                "–".into()
            },
            r.overtakes_at_evaluation
                .map_or("–".to_string(), |e| e.to_string()),
        );
    }
    let _ = writeln!(
        out,
        "\nMann–Whitney U on the final-generation fitness of each arm against the control, \
         in the direction the experiment states for the arm (one-sided; `≠` = two-sided, twice \
         the smaller one-sided p), or, where it states none, one-sided in the direction the data \
         shows (the sign of the difference in medians; a direction chosen after seeing the data \
         makes that test exploratory). p-values Holm–Bonferroni-\
         adjusted across the {}; * = adjusted p < {}. Both one-sided p-values of every \
         arm are in stats.json (`vs_control`). A12 = P(arm run > control run) + ½P(tie); \
         median-difference CIs: percentile bootstrap, {} resamples. AUC over the evaluations \
         both arms reach.\n",
        match report.vs_control.len() {
            1 => "1 arm (no adjustment)".to_string(),
            n => format!("{n} arms"),
        },
        report.options.alpha,
        report.options.bootstrap
    );
    if let Some(f) = forest {
        let _ = writeln!(out, "![Forest plot]({f})\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_and_area() {
        let x = [0.0, 2.0, 4.0];
        let y = [0.0, 2.0, 2.0];
        assert_eq!(interp(&x, &y, 1.0), Some(1.0));
        assert_eq!(interp(&x, &y, 4.0), Some(2.0));
        assert_eq!(interp(&x, &y, 5.0), None);
        assert!((trapezoid(&x, &y) - 6.0).abs() < 1e-12);
    }
}
