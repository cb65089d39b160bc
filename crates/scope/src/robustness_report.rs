//! What `scope evaluate` writes from the trials of a [`scope_run::robustness`] plan: the typed
//! table (`evaluations.parquet` or `.csv`), `summary.json` and `report.md` with a heatmap.
//!
//! **Retained distance.** For a genome and a condition, its distance is the median over the
//! condition's trials; its *retained* distance is that ÷ the same genome's distance under the
//! suite's reference condition (`flat`): 1 = unaffected, 0.5 = half the distance. A genome that
//! walks no distance on the reference has no retained distance (counted, left out).
//!
//! **Per arm and condition**: the median retained distance over the arm's runs, with a 95%
//! percentile-bootstrap CI of that median (2000 resamples, seeded by the cell's position).
//!
//! **Against the control arm** (the suite's `control`, or `--control`): for every other arm and
//! every condition but the reference, a two-sided Mann–Whitney U test of retained distance over
//! runs, Holm-adjusted across all those (arm, condition) tests, Vargha–Delaney A12 (the chance
//! that a run of the arm retains more than a run of the control) and the bootstrap 95% CI of the
//! difference of medians — the tests and effect sizes of docs/ablations.md.

use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use scope_run::robustness::{Plan, TrialRecord};

use crate::stats::{self, Alternative};

/// Bootstrap resamples for every CI of the report.
pub const RESAMPLES: usize = 2000;

/// One arm under one condition.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct Cell {
    /// The arm.
    pub arm: String,
    /// The condition.
    pub condition: String,
    /// Runs with a retained distance.
    pub runs: usize,
    /// Runs left out: no distance on the reference condition.
    pub runs_without_reference: usize,
    /// Trials per run under this condition.
    pub trials_per_run: usize,
    /// Median over runs of the run's median distance, m.
    pub median_distance_m: f64,
    /// Median over runs of retained distance.
    pub median_retained: Option<f64>,
    /// 95% bootstrap CI of `median_retained`.
    pub ci: Option<[f64; 2]>,
    /// Median over runs of the run's along-track retained progress: with `u` the unit
    /// direction of the run's mean displacement on the reference condition,
    /// `median over trials of ((dx, dy) · u) / |d_ref|`. Unlike the retained distance, a
    /// push's slide does not add to it unless it is along the way the gait walks.
    pub median_along_retained: Option<f64>,
    /// Share of trials in which the body tipped over.
    pub tipped_share: f64,
    /// Trials that ended in a simulator fault.
    pub faults: usize,
}

/// One arm against the control under one condition.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct Test {
    /// The arm.
    pub arm: String,
    /// The control arm.
    pub control: String,
    /// The condition.
    pub condition: String,
    /// Runs of the arm and of the control.
    pub n: [usize; 2],
    /// Two-sided Mann–Whitney p.
    pub p: f64,
    /// Holm-adjusted p across every test of the report.
    pub p_holm: f64,
    /// Vargha–Delaney A12 of the arm over the control.
    pub a12: f64,
    /// Median retained distance of the arm minus the control's.
    pub median_diff: f64,
    /// Its 95% bootstrap CI.
    pub ci: [f64; 2],
}

/// `summary.json`.
#[derive(Serialize, Clone, Debug)]
pub struct Summary {
    /// The suite's file.
    pub suite: String,
    /// The reference condition.
    pub reference: String,
    /// The control arm, if any.
    pub control: Option<String>,
    /// Arms, in order.
    pub arms: Vec<String>,
    /// Conditions, in suite order.
    pub conditions: Vec<String>,
    /// Every (arm, condition).
    pub cells: Vec<Cell>,
    /// Every arm against the control.
    pub tests: Vec<Test>,
    /// Trials in the evaluation.
    pub trials: usize,
    /// Wall time of this invocation's trials, s, and their rate (trials per s).
    pub wall_s: f64,
    /// Trials per second of this invocation (0 if it only read a finished journal).
    pub trials_per_s: f64,
    /// Threads.
    pub jobs: usize,
}

fn median(v: &[f64]) -> f64 {
    stats::median(v).unwrap_or(f64::NAN)
}

/// Percentile bootstrap 95% CI of the median of `v`.
fn median_ci(v: &[f64], seed: u64) -> [f64; 2] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut buf = vec![0.0; v.len()];
    let mut meds = Vec::with_capacity(RESAMPLES);
    for _ in 0..RESAMPLES {
        for b in buf.iter_mut() {
            *b = v[rng.random_range(0..v.len())];
        }
        meds.push(median(&buf));
    }
    [
        stats::quantile(&meds, 0.025).unwrap_or(f64::NAN),
        stats::quantile(&meds, 0.975).unwrap_or(f64::NAN),
    ]
}

/// Per (arm, run): the run's median distance and along-track retained progress under each
/// condition (suite order).
struct RunRow {
    arm: String,
    distance: Vec<Option<f64>>,
    along: Vec<Option<f64>>,
}

/// The along-track retained progress of one run's trials under each condition (see
/// [`Cell::median_along_retained`]); all `None` without a reference displacement.
fn along_track(per_condition: &[Vec<&TrialRecord>], ref_idx: usize) -> Vec<Option<f64>> {
    let r = &per_condition[ref_idx];
    if r.is_empty() {
        return vec![None; per_condition.len()];
    }
    let n = r.len() as f64;
    let (rx, ry) = r
        .iter()
        .fold((0.0, 0.0), |(x, y), t| (x + t.dx_m / n, y + t.dy_m / n));
    let norm = rx.hypot(ry);
    per_condition
        .iter()
        .map(|ts| {
            (!ts.is_empty() && norm > 0.0).then(|| {
                let a: Vec<f64> = ts
                    .iter()
                    .map(|t| (t.dx_m * rx + t.dy_m * ry) / (norm * norm))
                    .collect();
                median(&a)
            })
        })
        .collect()
}

/// The statistics of the report from the trials of `plan`.
pub fn analyse(
    plan: &Plan,
    trials: &[TrialRecord],
    control: Option<&str>,
    timing: (f64, usize),
) -> Summary {
    let conditions: Vec<String> = plan
        .suite
        .conditions
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let reference = plan.suite.suite.reference.clone();
    let ref_idx = conditions.iter().position(|c| *c == reference).unwrap_or(0);
    let mut arms: Vec<String> = Vec::new();
    for s in &plan.subjects {
        if !arms.contains(&s.arm) {
            arms.push(s.arm.clone());
        }
    }
    let mut rows: Vec<RunRow> = Vec::new();
    for s in &plan.subjects {
        let per_condition: Vec<Vec<&TrialRecord>> = conditions
            .iter()
            .map(|c| {
                trials
                    .iter()
                    .filter(|t| t.arm == s.arm && t.run == s.run && &t.condition == c)
                    .collect()
            })
            .collect();
        let distance = per_condition
            .iter()
            .map(|ts| {
                let d: Vec<f64> = ts.iter().map(|t| t.distance_m).collect();
                (!d.is_empty()).then(|| median(&d))
            })
            .collect();
        rows.push(RunRow {
            arm: s.arm.clone(),
            distance,
            along: along_track(&per_condition, ref_idx),
        });
    }
    let retained = |r: &RunRow, c: usize| match (r.distance[c], r.distance[ref_idx]) {
        (Some(d), Some(f)) if f > 0.0 => Some(d / f),
        _ => None,
    };
    let mut cells = Vec::new();
    for (ai, arm) in arms.iter().enumerate() {
        for (ci, cond) in conditions.iter().enumerate() {
            let runs: Vec<&RunRow> = rows.iter().filter(|r| &r.arm == arm).collect();
            let ret: Vec<f64> = runs.iter().filter_map(|r| retained(r, ci)).collect();
            let dist: Vec<f64> = runs.iter().filter_map(|r| r.distance[ci]).collect();
            let along: Vec<f64> = runs.iter().filter_map(|r| r.along[ci]).collect();
            let ts: Vec<&TrialRecord> = trials
                .iter()
                .filter(|t| &t.arm == arm && &t.condition == cond)
                .collect();
            let trials_per_run = plan
                .units
                .iter()
                .find(|u| plan.subjects[u.subject].arm == *arm && u.condition == ci)
                .map_or(0, |u| u.trials);
            cells.push(Cell {
                arm: arm.clone(),
                condition: cond.clone(),
                runs: ret.len(),
                runs_without_reference: runs.len() - ret.len(),
                trials_per_run,
                median_distance_m: median(&dist),
                median_retained: (!ret.is_empty()).then(|| median(&ret)),
                ci: (!ret.is_empty()).then(|| median_ci(&ret, (ai * 1000 + ci) as u64)),
                median_along_retained: (!along.is_empty()).then(|| median(&along)),
                tipped_share: ts.iter().filter(|t| t.tipped_over).count() as f64
                    / ts.len().max(1) as f64,
                faults: ts.iter().filter(|t| !t.fault.is_empty()).count(),
            });
        }
    }
    let mut tests = Vec::new();
    if let Some(ctrl) = control.filter(|c| arms.iter().any(|a| a == c)) {
        for (ai, arm) in arms.iter().enumerate().filter(|(_, a)| *a != ctrl) {
            for (ci, cond) in conditions.iter().enumerate().filter(|(i, _)| *i != ref_idx) {
                let of = |name: &str| -> Vec<f64> {
                    rows.iter()
                        .filter(|r| r.arm == name)
                        .filter_map(|r| retained(r, ci))
                        .collect()
                };
                let (a, b) = (of(arm), of(ctrl));
                if a.is_empty() || b.is_empty() {
                    continue;
                }
                let mw = stats::mann_whitney_u(&a, &b, Alternative::TwoSided, stats::Method::Auto);
                let a12 = stats::vargha_delaney_a12(&a, &b).unwrap_or(f64::NAN);
                let boot = stats::bootstrap_median_diff_ci(
                    &a,
                    &b,
                    RESAMPLES,
                    0.95,
                    (ai * 1000 + ci) as u64,
                );
                let Ok(mw) = mw else { continue };
                let (d, lo, hi) =
                    boot.map_or((f64::NAN, f64::NAN, f64::NAN), |b| (b.estimate, b.lo, b.hi));
                tests.push(Test {
                    arm: arm.clone(),
                    control: ctrl.to_string(),
                    condition: cond.clone(),
                    n: [a.len(), b.len()],
                    p: mw.p,
                    p_holm: f64::NAN,
                    a12,
                    median_diff: d,
                    ci: [lo, hi],
                });
            }
        }
        let ps: Vec<f64> = tests.iter().map(|t| t.p).collect();
        if let Ok(adj) = stats::holm(&ps) {
            for (t, p) in tests.iter_mut().zip(adj) {
                t.p_holm = p;
            }
        }
    }
    let (wall_s, jobs) = timing;
    Summary {
        suite: plan.suite.source_name.clone(),
        reference,
        control: control.map(String::from),
        arms,
        conditions,
        cells,
        tests,
        trials: trials.len(),
        wall_s,
        trials_per_s: 0.0,
        jobs,
    }
}

fn fmt(v: Option<f64>, d: usize) -> String {
    v.filter(|x| x.is_finite())
        .map_or("–".into(), |x| format!("{x:.d$}"))
}

/// `report.md`: the heatmap, the table with CIs and the tests against the control.
pub fn render_markdown(s: &Summary, heatmap: Option<&str>, description: Option<&str>) -> String {
    let mut m = String::new();
    m.push_str(&format!("# Robustness: {}\n\n", s.suite));
    if let Some(d) = description {
        m.push_str(&format!("{d}\n\n"));
    }
    m.push_str(&format!(
        "{} trials; {} arm(s) × {} conditions. **Retained distance** = a genome's median \
         distance under the condition ÷ its distance under `{}` (1 = unaffected). Cells: the \
         median over runs, with its 95% bootstrap CI.\n\n",
        s.trials,
        s.arms.len(),
        s.conditions.len(),
        s.reference
    ));
    if let Some(h) = heatmap {
        m.push_str(&format!("![median retained distance]({h})\n\n"));
    }
    m.push_str("## Median retained distance\n\n| arm |");
    for c in &s.conditions {
        m.push_str(&format!(" {c} |"));
    }
    m.push_str("\n|---|");
    m.push_str(&"---:|".repeat(s.conditions.len()));
    m.push('\n');
    for a in &s.arms {
        m.push_str(&format!("| {a} |"));
        for c in &s.conditions {
            let cell = s.cells.iter().find(|x| &x.arm == a && &x.condition == c);
            m.push_str(&format!(
                " {} |",
                fmt(cell.and_then(|x| x.median_retained), 2)
            ));
        }
        m.push('\n');
    }
    m.push_str(
        "\n## Every cell\n\nAlong-track retained: progress along the direction the same genome \
         walks on the reference, over its reference distance (a push's slide adds to the \
         distance, not to this, unless it is along that direction).\n\n\
         | arm | condition | runs | trials/run | median distance (m) | median retained | 95% CI \
         | along-track retained | tipped | faults |\n\
         |---|---|---:|---:|---:|---:|---|---:|---:|---:|\n",
    );
    for c in &s.cells {
        let ci =
            c.ci.map_or("–".into(), |[lo, hi]| format!("[{lo:.3}, {hi:.3}]"));
        let left_out = if c.runs_without_reference > 0 {
            format!(
                " (+{} without a reference distance)",
                c.runs_without_reference
            )
        } else {
            String::new()
        };
        m.push_str(&format!(
            "| {} | {} | {}{} | {} | {} | {} | {} | {} | {:.0}% | {} |\n",
            c.arm,
            c.condition,
            c.runs,
            left_out,
            c.trials_per_run,
            fmt(Some(c.median_distance_m), 2),
            fmt(c.median_retained, 3),
            ci,
            fmt(c.median_along_retained, 3),
            100.0 * c.tipped_share,
            c.faults
        ));
    }
    if let Some(ctrl) = &s.control {
        m.push_str(&format!(
            "\n## Against the control `{ctrl}`\n\nTwo-sided Mann–Whitney U on retained distance \
             over runs; p Holm-adjusted across all {} tests; A12 = P(a run of the arm retains \
             more than one of the control); Δ = difference of median retained distance with its \
             bootstrap 95% CI.\n\n| arm | condition | n | p | p (Holm) | A12 | Δ median | 95% CI |\n\
             |---|---|---|---:|---:|---:|---:|---|\n",
            s.tests.len()
        ));
        for t in &s.tests {
            m.push_str(&format!(
                "| {} | {} | {} vs {} | {} | {} | {:.2} | {:+.3} | [{:+.3}, {:+.3}] |\n",
                t.arm,
                t.condition,
                t.n[0],
                t.n[1],
                crate::report::fmt_p(t.p),
                crate::report::fmt_p(t.p_holm),
                t.a12,
                t.median_diff,
                t.ci[0],
                t.ci[1]
            ));
        }
        if s.tests.is_empty() {
            m.push_str("(no arm besides the control had runs to test)\n");
        }
    }
    m.push_str(&format!(
        "\n{} trials in {:.1} s on {} thread(s) in this invocation.\n",
        s.trials, s.wall_s, s.jobs
    ));
    m
}

/// The trials as a typed table: Parquet (`csv = false`) or CSV bytes, columns as
/// [`scope_run::robustness::COLUMNS`].
pub fn table_bytes(trials: &[TrialRecord], csv: bool) -> Result<Vec<u8>, String> {
    if csv {
        let mut w = csv::Writer::from_writer(Vec::new());
        for t in trials {
            w.serialize(t).map_err(|e| e.to_string())?;
        }
        return w.into_inner().map_err(|e| e.to_string());
    }
    let schema = Arc::new(Schema::new(vec![
        Field::new("arm", DataType::Utf8, false),
        Field::new("run", DataType::UInt64, false),
        Field::new("seed", DataType::UInt64, false),
        Field::new("condition", DataType::Utf8, false),
        Field::new("trial", DataType::UInt64, false),
        Field::new("distance_m", DataType::Float64, false),
        Field::new("tipped_over", DataType::Boolean, false),
        Field::new("fault", DataType::Utf8, true),
        Field::new("height_min_m", DataType::Float64, false),
        Field::new("height_max_m", DataType::Float64, false),
        Field::new("rate_clamps", DataType::UInt64, false),
        Field::new("limit_clamps", DataType::UInt64, false),
        Field::new("dx_m", DataType::Float64, false),
        Field::new("dy_m", DataType::Float64, false),
    ]));
    let col_s = |f: fn(&TrialRecord) -> &str| -> ArrayRef {
        Arc::new(StringArray::from_iter_values(trials.iter().map(f)))
    };
    let col_u = |f: fn(&TrialRecord) -> u64| -> ArrayRef {
        Arc::new(UInt64Array::from_iter_values(trials.iter().map(f)))
    };
    let col_f = |f: fn(&TrialRecord) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(trials.iter().map(f)))
    };
    let cols: Vec<ArrayRef> = vec![
        col_s(|t| &t.arm),
        col_u(|t| t.run),
        col_u(|t| t.seed),
        col_s(|t| &t.condition),
        col_u(|t| t.trial),
        col_f(|t| t.distance_m),
        Arc::new(BooleanArray::from_iter(
            trials.iter().map(|t| Some(t.tipped_over)),
        )),
        Arc::new(StringArray::from_iter(
            trials
                .iter()
                .map(|t| (!t.fault.is_empty()).then_some(t.fault.as_str())),
        )),
        col_f(|t| t.height_min_m),
        col_f(|t| t.height_max_m),
        col_u(|t| t.rate_clamps),
        col_u(|t| t.limit_clamps),
        col_f(|t| t.dx_m),
        col_f(|t| t.dy_m),
    ];
    let batch = RecordBatch::try_new(schema.clone(), cols).map_err(|e| e.to_string())?;
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .build();
    let mut w = parquet::arrow::ArrowWriter::try_new(Vec::new(), schema, Some(props))
        .map_err(|e| e.to_string())?;
    w.write(&batch).map_err(|e| e.to_string())?;
    w.into_inner().map_err(|e| e.to_string())
}

/// Writes the heatmap of median retained distance (arms × conditions) to `path`.
pub fn write_heatmap(path: &Path, s: &Summary) -> Result<(), crate::plots::PlotError> {
    let values: Vec<Vec<Option<f64>>> = s
        .arms
        .iter()
        .map(|a| {
            s.conditions
                .iter()
                .map(|c| {
                    s.cells
                        .iter()
                        .find(|x| &x.arm == a && &x.condition == c)
                        .and_then(|x| x.median_retained)
                })
                .collect()
        })
        .collect();
    crate::plots::write_heatmap_png(
        path,
        &format!("median retained distance ({})", s.suite),
        &s.arms,
        &s.conditions,
        &values,
    )
}
