//! The report's section for gait maps (MAP-Elites arms, runs with a `qd.csv`): QD score and
//! coverage over evaluations with 95% bands across runs, the final QD score, coverage and max
//! fitness per arm, each arm against the control (two-sided Mann–Whitney unless the experiment
//! states a direction, Holm across the arms per measure, Cliff's δ, A12 and the bootstrap CI of
//! the difference in medians), and a picture of each arm's best map (nested layout,
//! [`crate::map_table::nested_xy`]).

use std::path::Path;

use serde::Serialize;

use super::{ReportError, ReportOptions, RunTree};
use crate::map_table::{nested_size, nested_xy};
use crate::plots::{self, CurveSeries, MapImage};
use crate::run_folder::{ArchiveFile, QdRow, files};
use crate::stats::{self, Alternative, BootstrapCi, Method, Summary};

/// The three measures compared, in order.
pub const MEASURES: [&str; 3] = ["qd_score", "coverage", "max_fitness"];

/// One map arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QdArm {
    /// The arm.
    pub name: String,
    /// Runs with a `qd.csv`.
    pub runs: usize,
    /// Their run indices.
    pub run_indices: Vec<u64>,
    /// Evaluations after each batch (the shortest run's batches).
    pub evaluations: Vec<u64>,
    /// Mean QD score after each batch, with its 95% CI across runs.
    pub qd_score: [Vec<f64>; 3],
    /// Mean coverage after each batch, with its 95% CI across runs.
    pub coverage: [Vec<f64>; 3],
    /// Each run's final QD score, coverage and max fitness (in [`MEASURES`] order).
    pub final_values: [Vec<f64>; 3],
    /// Their summaries.
    pub final_summary: Vec<Option<Summary>>,
    /// The QD score's offset (0 for distances).
    pub qd_offset: f64,
    /// The run with the highest final QD score, whose map is drawn.
    pub best_run: Option<u64>,
    /// Cells of the grid and filled cells of the best run's map.
    pub cells: Option<(usize, usize)>,
}

/// One arm against the control on one measure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QdTest {
    /// The arm.
    pub arm: String,
    /// One of [`MEASURES`].
    pub measure: &'static str,
    /// Runs of the arm and of the control.
    pub n: [usize; 2],
    /// The direction tested (the experiment's, else two-sided).
    pub tested: Alternative,
    /// Mann–Whitney p.
    pub p: f64,
    /// `p` Holm-adjusted across the arms (per measure).
    pub p_holm: f64,
    /// Cliff's δ (arm vs control).
    pub cliffs_delta: f64,
    /// Vargha–Delaney A12.
    pub a12: f64,
    /// median(arm) − median(control) with its bootstrap 95% CI.
    pub median_diff: BootstrapCi,
}

/// The gait-map section of `stats.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QdReport {
    /// The map arms, in report order.
    pub arms: Vec<QdArm>,
    /// The control, when it is a map arm.
    pub control: Option<String>,
    /// Every other map arm against it.
    pub tests: Vec<QdTest>,
    /// Images written (relative to the report's folder).
    #[serde(skip)]
    pub images: Vec<(String, String)>,
}

fn read_qd(dir: &Path) -> Option<Vec<QdRow>> {
    let f = std::fs::File::open(dir.join(files::QD)).ok()?;
    let rows: Result<Vec<QdRow>, _> = csv::Reader::from_reader(f).deserialize().collect();
    rows.ok().filter(|r| !r.is_empty())
}

fn band(cols: &[Vec<f64>]) -> [Vec<f64>; 3] {
    let len = cols.iter().map(Vec::len).min().unwrap_or(0);
    let mut out = [Vec::new(), Vec::new(), Vec::new()];
    for g in 0..len {
        let col: Vec<f64> = cols.iter().map(|c| c[g]).collect();
        let m = stats::mean(&col).unwrap_or(f64::NAN);
        let (l, h) = stats::mean_ci(&col, 0.95).unwrap_or((m, m));
        out[0].push(m);
        out[1].push(l);
        out[2].push(h);
    }
    out
}

/// The map arms of `tree` and their tests (`None` when no run has a `qd.csv`).
pub fn analyse(
    tree: &RunTree,
    opts: &ReportOptions,
    control: Option<&str>,
) -> Result<Option<QdReport>, ReportError> {
    let mut arms = Vec::new();
    for m in &tree.methods {
        let runs: Vec<(u64, Vec<QdRow>)> = m
            .runs
            .iter()
            .filter_map(|r| read_qd(&r.path).map(|q| (r.index, q)))
            .collect();
        if runs.is_empty() {
            continue;
        }
        let last = |f: fn(&QdRow) -> f64| -> Vec<f64> {
            runs.iter()
                .map(|(_, q)| f(q.last().expect("non-empty")))
                .collect()
        };
        let final_values = [
            last(|r| r.qd_score),
            last(|r| r.coverage),
            last(|r| r.max_fitness),
        ];
        let len = runs.iter().map(|(_, q)| q.len()).min().unwrap_or(0);
        let best = runs
            .iter()
            .zip(&final_values[0])
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|((i, _), _)| *i);
        arms.push(QdArm {
            name: m.name.clone(),
            runs: runs.len(),
            run_indices: runs.iter().map(|(i, _)| *i).collect(),
            evaluations: runs[0].1.iter().take(len).map(|r| r.evaluations).collect(),
            qd_score: band(
                &runs
                    .iter()
                    .map(|(_, q)| q.iter().map(|r| r.qd_score).collect())
                    .collect::<Vec<_>>(),
            ),
            coverage: band(
                &runs
                    .iter()
                    .map(|(_, q)| q.iter().map(|r| r.coverage).collect())
                    .collect::<Vec<_>>(),
            ),
            final_summary: final_values
                .iter()
                .map(|v| stats::describe(v).ok())
                .collect(),
            final_values,
            qd_offset: runs[0].1[0].qd_offset,
            best_run: best,
            cells: None,
        });
    }
    if arms.is_empty() {
        return Ok(None);
    }
    let control = control
        .filter(|c| arms.iter().any(|a| a.name == *c))
        .map(str::to_string);
    let mut tests = Vec::new();
    if let Some(c) = &control {
        let ctl = arms.iter().find(|a| &a.name == c).expect("checked");
        for (k, measure) in MEASURES.iter().enumerate() {
            let mut family = Vec::new();
            for a in arms.iter().filter(|a| &a.name != c) {
                let (x, y) = (&a.final_values[k], &ctl.final_values[k]);
                if x.len() < 2 || y.len() < 2 {
                    continue;
                }
                let tested = super::multi::stated(tree, &a.name).unwrap_or(Alternative::TwoSided);
                let p = stats::mann_whitney_u(x, y, tested, Method::Auto)?.p;
                family.push(QdTest {
                    arm: a.name.clone(),
                    measure,
                    n: [x.len(), y.len()],
                    tested,
                    p,
                    p_holm: p,
                    cliffs_delta: stats::cliffs_delta(x, y)?,
                    a12: stats::vargha_delaney_a12(x, y)?,
                    median_diff: super::median_diff_ci(
                        (&a.name, x),
                        (c, y),
                        &format!("qd-{measure}"),
                        opts,
                    )?,
                });
            }
            let holm = stats::holm(&family.iter().map(|t| t.p).collect::<Vec<_>>())?;
            for (t, h) in family.iter_mut().zip(holm) {
                t.p_holm = h;
            }
            tests.extend(family);
        }
    }
    Ok(Some(QdReport {
        arms,
        control,
        tests,
        images: Vec::new(),
    }))
}

/// Draws `qd-score.png`, `coverage.png` and `map-<arm>.png` (each arm's best map) into `out`;
/// a plot that cannot be drawn is a warning.
pub fn write_plots(tree: &RunTree, qd: &mut QdReport, out: &Path, warnings: &mut Vec<String>) {
    for (file, title, y, pick) in [
        (
            "qd-score.png",
            "QD score over evaluations (mean over runs)",
            "QD score (sum of elites' distances, m)",
            0usize,
        ),
        (
            "coverage.png",
            "Coverage over evaluations (mean over runs)",
            "coverage (filled / cells)",
            1,
        ),
    ] {
        let series: Vec<CurveSeries> = qd
            .arms
            .iter()
            .map(|a| {
                let b = if pick == 0 { &a.qd_score } else { &a.coverage };
                CurveSeries {
                    label: a.name.clone(),
                    x: Some(a.evaluations.iter().map(|&e| e as f64).collect()),
                    mean: b[0].clone(),
                    lo: b[1].clone(),
                    hi: b[2].clone(),
                }
            })
            .collect();
        match plots::write_curves_png_axes(&out.join(file), title, ("evaluations", y), &series, &[])
        {
            Ok(()) => qd.images.push((title.to_string(), file.to_string())),
            Err(e) => warnings.push(format!("{file} not written: {e}")),
        }
    }
    for a in &mut qd.arms {
        let Some(best) = a.best_run else { continue };
        let Some(run) = tree
            .methods
            .iter()
            .find(|m| m.name == a.name)
            .and_then(|m| m.runs.iter().find(|r| r.index == best))
        else {
            continue;
        };
        let file = format!("map-{}.png", a.name);
        let archive = std::fs::read_to_string(run.path.join(files::ARCHIVE))
            .map_err(|e| format!("no readable archive.json ({e}; an unfinished run?)"))
            .and_then(|t| ArchiveFile::parse(&t).map_err(|e| format!("archive.json: {e}")));
        let archive = match archive {
            Ok(a) => a,
            Err(why) => {
                warnings.push(format!("{file} not written: {}: {why}", run.path.display()));
                continue;
            }
        };
        // A CVT is drawn on a grid too: each cell at the grid cell of its centroid, the best
        // elite where two centroids share one (about 4 grid cells per CVT cell).
        let (bins, cells_of): (Vec<usize>, Vec<usize>) = if archive.is_cvt() {
            let d = archive.ranges.len().max(1);
            let b = ((4.0 * archive.cells() as f64).powf(1.0 / d as f64).round() as usize)
                .clamp(2, 200);
            let bins = vec![b; d];
            match scope_evo::Archive::grid(bins.clone(), archive.ranges.clone()) {
                Ok(g) => {
                    let at = archive
                        .elites
                        .iter()
                        // parse() put every elite in a cell, so its centroid exists.
                        .map(|e| g.cell_of(&archive.centroids[e.cell]))
                        .collect();
                    (bins, at)
                }
                Err(e) => {
                    warnings.push(format!("{file} not written: {e}"));
                    continue;
                }
            }
        } else {
            let at = archive.elites.iter().map(|e| e.cell).collect();
            (archive.bins.clone(), at)
        };
        let ((w, h), block) = nested_size(&bins);
        let mut values: Vec<Option<f64>> = vec![None; w * h];
        for (e, &cell) in archive.elites.iter().zip(&cells_of) {
            let (x, y) = nested_xy(&bins, cell);
            let v = &mut values[y * w + x];
            *v = Some(v.map_or(e.fitness, |f: f64| f.max(e.fitness)));
        }
        let cells = archive.cells();
        a.cells = Some((cells, archive.elites.len()));
        let nest = |odd: usize| {
            archive
                .legs
                .iter()
                .skip(odd)
                .step_by(2)
                .cloned()
                .collect::<Vec<_>>()
                .join(" ▸ ")
        };
        let map = MapImage {
            width: w,
            height: h,
            values,
            block,
            x_label: format!("duty factor of {} (outer ▸ inner)", nest(0)),
            y_label: format!("duty factor of {}", nest(1)),
        };
        let title = format!(
            "{}: run {best}'s map, {} of {cells} {}cells ({:.1}%)",
            a.name,
            archive.elites.len(),
            if archive.is_cvt() { "CVT " } else { "" },
            100.0 * archive.elites.len() as f64 / cells as f64
        );
        match plots::write_map_png(&out.join(&file), &title, &map) {
            Ok(()) => qd.images.push((title, file)),
            Err(e) => warnings.push(format!("{file} not written: {e}")),
        }
    }
}

/// The markdown section.
pub fn render_markdown(qd: &QdReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "## Gait maps (MAP-Elites)\n");
    let _ = writeln!(
        s,
        "| arm | runs | QD score (median) | coverage (median) | max fitness (median, m) | best run's map |\n|---|---|---|---|---|---|"
    );
    let med = |o: &Option<Summary>, f: usize| {
        o.as_ref()
            .map_or("–".into(), |x| format!("{:.*}", f, x.median))
    };
    for a in &qd.arms {
        let cells = a.cells.map_or("–".into(), |(c, f)| {
            format!("{f} of {c} cells ({:.1}%)", 100.0 * f as f64 / c as f64)
        });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {cells} |",
            a.name,
            a.runs,
            med(&a.final_summary[0], 1),
            med(&a.final_summary[1], 4),
            med(&a.final_summary[2], 3),
        );
    }
    let offset = qd.arms.first().map_or(0.0, |a| a.qd_offset);
    let _ = writeln!(
        s,
        "\nQD score = Σ over filled cells of (fitness − {offset}); coverage = filled ÷ cells; \
         values after each run's last batch.\n"
    );
    if let Some(c) = &qd.control
        && !qd.tests.is_empty()
    {
        let _ = writeln!(
            s,
            "Against `{c}` (Mann–Whitney; Holm across the arms, per measure):\n\n| arm | measure | n | tested | median diff [95% CI] | Cliff's δ | A12 | p | Holm p |\n|---|---|---|---|---|---|---|---|---|"
        );
        for t in &qd.tests {
            let _ = writeln!(
                s,
                "| {} | {} | {}/{} | {} | {:+.3} [{:+.3}, {:+.3}] | {:+.2} | {:.2} | {} | {} |",
                t.arm,
                t.measure,
                t.n[0],
                t.n[1],
                t.tested.as_str(),
                t.median_diff.estimate,
                t.median_diff.lo,
                t.median_diff.hi,
                t.cliffs_delta,
                t.a12,
                super::fmt_p(t.p),
                super::fmt_p(t.p_holm)
            );
        }
        s.push('\n');
    }
    for (title, file) in &qd.images {
        let _ = writeln!(s, "![{title}]({file})\n");
    }
    s
}
