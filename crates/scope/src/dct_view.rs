//! Pictures of the compression: a pose-history matrix X, its DCT coefficients, the energy kept.
//!
//! [`pose_history_from_trace`] rebuilds X from a trace exactly as the simulator's pose sensor
//! builds it: it replays the trace's joint angles through the same [`PoseSensor`] and
//! [`PoseHistory`] (scope-sim), taking a frame at the same control step of every cycle
//! (`step % cycle_steps == read_steps − 1`, after that step's physics, the angles the trace row
//! records) and feeding the sensor the simulator's clock (`control_dt_s` per control step since the
//! simulator was made). This assumes the trace starts at the simulator's first step, as traces
//! from `scope replay` / `scope simulate` do; the sensor's first frame then has zero velocity and
//! acceleration, like the simulator's. X is the history after the trace's last frame; a trace
//! shorter than `history_frames` cycles (50 cycles ≈ 157 s ≈ 10.4 trials) leaves the oldest
//! frames zero, as in the simulator.
//!
//! [`DctView::new`] takes the full orthonormal 2D DCT-II of X ([`scope_dct::dct2`]) and the
//! retained-energy ratio `ρ(k1, k2) = Σ_{u<k1, v<k2} C[u,v]² / Σ C²` for `k1 = N` and every
//! `k2` ([`scope_dct::retained_energy_ratio`]); [`write_pngs`] draws three PNGs.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use scope_sim::{PoseHistory, PoseSensor, SimConfig, Trace};

use crate::plots::{VIRIDIS, colour_map};

/// File names written by [`write_pngs`], in order.
pub const PNG_NAMES: [&str; 3] = ["pose-history.png", "dct-magnitude.png", "energy-ratio.png"];

/// The energy thresholds the paper recommends choosing (k1, k2) by: ρ ≥ 0.90 … 0.95.
pub const THRESHOLDS: [f64; 2] = [0.90, 0.95];

/// Why the pictures cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum DctViewError {
    /// A trace of hand-over windows: its steps are not aligned with the control cycle.
    #[error(
        "sim.window = \"handover\": dct-view rebuilds the history from traces of window = \"trial\" only (a hand-over window starts mid-cycle)"
    )]
    Handover,
    /// The trace has no sensor step (it is shorter than one read phase).
    #[error("the trace has no pose-sensor step (needs a row with step % {cycle} == {read_step})")]
    NoFrames {
        /// Control steps per cycle.
        cycle: usize,
        /// The step of a cycle at which the sensor reads.
        read_step: usize,
    },
    /// A joint angle in the trace is NaN or infinite.
    #[error("trace row {row} (trial {trial}, step {step}): q_{motor} = {value} is not finite")]
    NonFinite {
        /// Row index (0-based, header not counted).
        row: usize,
        /// The row's trial.
        trial: u64,
        /// The row's step.
        step: usize,
        /// Motor name.
        motor: String,
        /// The value.
        value: f64,
    },
    /// The kept block does not fit X, or the DCT failed.
    #[error("{0}")]
    Dct(#[from] scope_dct::DctError),
    /// Drawing or writing a PNG failed.
    #[error("cannot write {path}: {message}")]
    Png {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// The pose history rebuilt from a trace, with how many frames the trace filled.
#[derive(Debug, Clone)]
pub struct TracedHistory {
    /// X after the trace's last sensor frame.
    pub history: PoseHistory,
    /// Sensor frames the trace contains (X holds the newest `min(frames_taken, frames)`).
    pub frames_taken: usize,
    /// Trace row of the newest frame.
    pub last_frame_row: usize,
    /// The robot's legs (rows of X), from the trace.
    pub legs: Vec<String>,
}

/// Rebuilds the pose history from a trace's joint angles as the simulator's sensor does (see
/// the module docs), with the timing and history length of `cfg`.
pub fn pose_history_from_trace(
    trace: &Trace,
    cfg: &SimConfig,
) -> Result<TracedHistory, DctViewError> {
    if cfg.window == scope_sim::Window::Handover {
        return Err(DctViewError::Handover);
    }
    let cycle = cfg.cycle_steps().max(1);
    let read_step = cfg.read_steps.max(1) - 1;
    let joints = trace.roles.len().max(1);
    let mut history = PoseHistory::with_layout(
        trace.legs.len(),
        3 * joints,
        cfg.history_frames,
        cfg.history_layout,
    );
    let mut sensor = PoseSensor::new();
    let mut clock_s = 0.0;
    let mut frames_taken = 0;
    let mut last_frame_row = None;
    let mut trial = trace.rows.first().map(|r| r.trial);
    for (i, row) in trace.rows.iter().enumerate() {
        // A reset-mode trial starts as a fresh simulator: empty history, new sensor and clock.
        if cfg.mode == scope_sim::TrialMode::Reset && Some(row.trial) != trial {
            history = PoseHistory::with_layout(
                trace.legs.len(),
                3 * joints,
                cfg.history_frames,
                cfg.history_layout,
            );
            sensor = PoseSensor::new();
            clock_s = 0.0;
            trial = Some(row.trial);
        }
        // The simulator advances its clock after every control step's physics, then reads.
        clock_s += cfg.control_dt_s;
        if row.step % cycle != read_step {
            continue;
        }
        if let Some(m) = row.q.iter().position(|v| !v.is_finite()) {
            return Err(DctViewError::NonFinite {
                row: i,
                trial: row.trial,
                step: row.step,
                motor: trace.motors.get(m).cloned().unwrap_or_default(),
                value: row.q[m],
            });
        }
        history.push_frame(&sensor.frame(clock_s, &row.q, joints));
        frames_taken += 1;
        last_frame_row = Some(i);
    }
    match last_frame_row {
        Some(last_frame_row) => Ok(TracedHistory {
            history,
            frames_taken,
            last_frame_row,
            legs: trace.legs.clone(),
        }),
        None => Err(DctViewError::NoFrames { cycle, read_step }),
    }
}

/// X, its full DCT and the energy ratio curve, for one kept block.
#[derive(Debug, Clone)]
pub struct DctView {
    /// Rows of X (legs, 6).
    pub n: usize,
    /// Columns of X (9 · frames, 450).
    pub m: usize,
    /// X, row-major `n × m`.
    pub x: Vec<f64>,
    /// The full orthonormal 2D DCT-II of X, row-major `n × m`.
    pub coeffs: Vec<f64>,
    /// `rho_k2[k2 − 1] = ρ(n, k2)` for `k2 = 1..=m`.
    pub rho_k2: Vec<f64>,
    /// The kept block (k1, k2).
    pub keep: (usize, usize),
    /// `ρ(k1, k2)` of the kept block.
    pub rho_keep: f64,
    /// For each of [`THRESHOLDS`], the smallest `k2` with `ρ(n, k2) ≥` it.
    pub k2_for_threshold: [usize; 2],
    /// Values per leg and frame (3 per joint: 9 for the Mantis).
    pub frame_cols: usize,
    /// Row labels (leg names; `leg 0`, … unless set).
    pub legs: Vec<String>,
}

impl DctView {
    /// Transforms `history` and measures the energy of every `n × k2` block and of `keep`.
    pub fn new(history: &PoseHistory, keep: (usize, usize)) -> Result<Self, DctViewError> {
        let (n, m) = (history.rows(), history.cols());
        let x = history.as_slice().to_vec();
        let coeffs = scope_dct::dct2(&x, n, m)?;
        let rho_keep = scope_dct::retained_energy_ratio(&coeffs, n, m, keep.0, keep.1)?;
        let rho_k2 = (1..=m)
            .map(|k2| scope_dct::retained_energy_ratio(&coeffs, n, m, n, k2))
            .collect::<Result<Vec<_>, _>>()?;
        let mut k2_for_threshold = [m; 2];
        for (k, t) in THRESHOLDS.iter().enumerate() {
            k2_for_threshold[k] = scope_dct::smallest_k2_for_ratio(&coeffs, n, m, n, *t)?.0;
        }
        Ok(DctView {
            n,
            m,
            x,
            coeffs,
            rho_k2,
            keep,
            rho_keep,
            k2_for_threshold,
            frame_cols: history.frame_cols(),
            legs: (0..n).map(|r| format!("leg {r}")).collect(),
        })
    }
}

/// Writes [`PNG_NAMES`] into `out_dir` (which must exist), each atomically (drawn to a
/// temporary sibling, then renamed). `subtitle` goes under each title (e.g. the trace's name).
pub fn write_pngs(
    view: &DctView,
    subtitle: &str,
    out_dir: &Path,
) -> Result<Vec<PathBuf>, DctViewError> {
    let mut written = Vec::new();
    for name in PNG_NAMES {
        let path = out_dir.join(name);
        let drawn = match name {
            "pose-history.png" => draw_png(&path, (1100, 620), |a| draw_pose(a, view, subtitle)),
            "dct-magnitude.png" => draw_png(&path, (1100, 620), |a| draw_dct(a, view, subtitle)),
            _ => draw_png(&path, (900, 520), |a| draw_energy(a, view, subtitle)),
        };
        if let Err(e) = drawn {
            return Err(DctViewError::Png {
                path,
                message: e.to_string(),
            });
        }
        written.push(path);
    }
    Ok(written)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// A white picture drawn by `f`, written atomically ([`crate::plots::write_png_atomic`]).
fn draw_png(
    path: &Path,
    size: (u32, u32),
    f: impl FnOnce(&Area) -> DrawResult,
) -> Result<(), crate::plots::PlotError> {
    let draw_err = |e: String| crate::plots::PlotError::Draw(e);
    crate::plots::write_png_atomic(path, size, |root| {
        root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
        f(root).map_err(|e| draw_err(e.to_string()))
    })
}

/// Red-white-blue, for signed values (negative = blue, positive = red).
const DIVERGING: [(u8, u8, u8); 7] = [
    (33, 102, 172),
    (103, 169, 207),
    (209, 229, 240),
    (247, 247, 247),
    (253, 219, 199),
    (239, 138, 98),
    (178, 24, 43),
];

/// Draws an `n × cols` heat map (`colour(row, col)`), row 0 at the top, rows named `row_names`.
#[allow(clippy::too_many_arguments)]
fn heat_map(
    area: &Area,
    caption: &str,
    n: usize,
    cols: usize,
    x_desc: &str,
    row_names: &[String],
    colour: &dyn Fn(usize, usize) -> RGBColor,
    outline: Option<(usize, usize)>,
) -> DrawResult {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 17))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(0f64..cols as f64, 0f64..n as f64)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_desc)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_labels(0)
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series((0..n).flat_map(|r| {
        (0..cols).map(move |c| {
            let y = (n - 1 - r) as f64;
            Rectangle::new(
                [(c as f64, y), (c as f64 + 1.0, y + 1.0)],
                colour(r, c).filled(),
            )
        })
    }))?;
    // Row names at the row centres (row 0 at the top, as in the matrix), in the label area.
    let base = area.get_base_pixel();
    let style =
        TextStyle::from(("sans-serif", 13).into_font()).pos(Pos::new(HPos::Right, VPos::Center));
    for (r, name) in row_names.iter().enumerate().take(n) {
        let (px, py) = chart.backend_coord(&(0.0, (n - r) as f64 - 0.5));
        area.draw(&Text::new(
            name.clone(),
            (px - base.0 - 6, py - base.1),
            style.clone(),
        ))?;
    }
    if let Some((k1, k2)) = outline {
        let y0 = (n - k1) as f64;
        let style = ShapeStyle {
            color: RGBColor(230, 20, 60).to_rgba(),
            filled: false,
            stroke_width: 3,
        };
        chart.draw_series(std::iter::once(Rectangle::new(
            [(0.0, y0), (k2 as f64, n as f64)],
            style,
        )))?;
    }
    Ok(())
}

/// A vertical colour bar for `[lo, hi]` with a label.
fn colour_bar(
    area: &Area,
    lo: f64,
    hi: f64,
    label: &str,
    colour: &dyn Fn(f64) -> RGBColor,
) -> DrawResult {
    let mut chart = ChartBuilder::on(area)
        .caption(label, ("sans-serif", 12))
        .margin_top(14)
        .margin_bottom(44)
        .margin_right(8)
        .y_label_area_size(44)
        .build_cartesian_2d(0f64..1f64, lo..hi)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .label_style(("sans-serif", 12))
        .draw()?;
    let steps = 100;
    chart.draw_series((0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colour((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))?;
    Ok(())
}

fn draw_pose(root: &Area, v: &DctView, subtitle: &str) -> DrawResult {
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 - 110);
    let scale = v.x.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(1e-12);
    let fc = v.frame_cols.max(1);
    let frames = v.m / fc;
    let caption = format!(
        "Pose history X ({}x{}: {} frames x [pos, vel, acc] of each joint), newest first — {subtitle}",
        v.n, v.m, frames
    );
    let colour = |r: usize, c: usize| colour_map(&DIVERGING, 0.5 + 0.5 * v.x[r * v.m + c] / scale);
    let legs = v.legs.clone();
    let (top, bottom) = left.split_vertically(root.dim_in_pixel().1 / 2);
    heat_map(
        &top,
        &caption,
        v.n,
        v.m,
        &format!("column of X ({fc} per frame; frame 0 = newest)"),
        &legs,
        &colour,
        None,
    )?;
    let zoom = (5 * fc).min(v.m);
    heat_map(
        &bottom,
        &format!("zoom: the newest {} frames (columns 0..{zoom})", zoom / fc),
        v.n,
        zoom,
        "column of X: per frame, each joint's pos, vel, acc (root joint first)",
        &legs,
        &colour,
        None,
    )?;
    colour_bar(&right, -scale, scale, "X (rad, /s, /s²)", &|t| {
        colour_map(&DIVERGING, t)
    })
}

fn draw_dct(root: &Area, v: &DctView, subtitle: &str) -> DrawResult {
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 - 110);
    let (top, bottom) = left.split_vertically(root.dim_in_pixel().1 / 2);
    let logs: Vec<f64> = v
        .coeffs
        .iter()
        .map(|c| c.abs().max(1e-300).log10())
        .collect();
    let hi = logs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let hi = if hi.is_finite() { hi.ceil() } else { 0.0 };
    let lo = hi - 6.0; // six decades; anything smaller shows as the darkest colour
    let colour = |r: usize, c: usize| colour_map(&VIRIDIS, (logs[r * v.m + c] - lo) / (hi - lo));
    let (k1, k2) = v.keep;
    let freqs: Vec<String> = (0..v.n).map(|u| format!("u={u}")).collect();
    let caption = format!(
        "log10 |C|, C = DCT-II(X) ({}x{}); kept block {k1}x{k2} (red) keeps rho = {:.4} — {subtitle}",
        v.n, v.m, v.rho_keep
    );
    heat_map(
        &top,
        &caption,
        v.n,
        v.m,
        "temporal frequency v (rows: spatial frequency u)",
        &freqs,
        &colour,
        Some((k1, k2)),
    )?;
    let zoom = (5 * k2).max(45).min(v.m);
    let caption = format!("zoom: v < {zoom}");
    heat_map(
        &bottom,
        &caption,
        v.n,
        zoom,
        "temporal frequency v",
        &freqs,
        &colour,
        Some((k1, k2)),
    )?;
    colour_bar(&right, lo, hi, "log10 |C|", &|t| colour_map(&VIRIDIS, t))
}

fn draw_energy(root: &Area, v: &DctView, subtitle: &str) -> DrawResult {
    let m = v.m as f64;
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("Retained energy rho(k1 = {}, k2) — {subtitle}", v.n),
            ("sans-serif", 17),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d((1f64..m).log_scale(), 0f64..1.02f64)?;
    chart
        .configure_mesh()
        .x_desc("k2 (temporal coefficients kept, log scale)")
        .y_desc("rho")
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let grey = RGBColor(110, 110, 110);
    for (k, t) in THRESHOLDS.iter().enumerate() {
        let colour = [RGBColor(230, 140, 20), RGBColor(200, 30, 60)][k];
        chart
            .draw_series(DashedLineSeries::new(
                vec![(1.0, *t), (m, *t)],
                6,
                4,
                colour.stroke_width(2),
            ))?
            .label(format!(
                "rho = {t:.2}: smallest k2 = {}",
                v.k2_for_threshold[k]
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
        let k2 = v.k2_for_threshold[k] as f64;
        chart.draw_series(std::iter::once(Circle::new(
            (k2, v.rho_k2[v.k2_for_threshold[k] - 1]),
            5,
            colour.filled(),
        )))?;
    }
    chart
        .draw_series(LineSeries::new(
            v.rho_k2
                .iter()
                .enumerate()
                .map(|(i, r)| ((i + 1) as f64, *r)),
            BLUE.stroke_width(2),
        ))?
        .label(format!("rho({}, k2)", v.n))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    let (k1, k2) = v.keep;
    chart
        .draw_series(std::iter::once(Cross::new(
            (k2 as f64, v.rho_keep),
            7,
            grey.stroke_width(2),
        )))?
        .label(format!("kept block {k1}x{k2}: rho = {:.4}", v.rho_keep))
        .legend(move |(x, y)| Cross::new((x + 9, y), 5, grey.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use scope_sim::TraceRow;

    const LEGS: usize = 6;
    const MOTORS: usize = 18;
    const FRAME_COLS: usize = 9;

    fn row(step: usize, trial: u64, q: [f64; MOTORS]) -> TraceRow {
        TraceRow {
            trial,
            step,
            t_s: 0.0,
            body_pos: [0.0; 3],
            body_quat: [1.0, 0.0, 0.0, 0.0],
            q: q.to_vec(),
            points: vec![[0.0; 3]; LEGS * 4],
            contact: vec![false; LEGS],
            distance_m: 0.0,
            params: vec![0.0; 54],
            push_n: [0.0; 2],
            kick_m_s: [0.0; 2],
        }
    }

    fn trace(rows: Vec<TraceRow>) -> Trace {
        Trace {
            legs: ["RP", "RM", "RA", "LP", "LM", "LA"]
                .map(String::from)
                .to_vec(),
            roles: ["coxa", "femur", "tibia"].map(String::from).to_vec(),
            motors: (0..MOTORS).map(|i| format!("m{i}")).collect(),
            rows,
        }
    }

    /// Independent reference: frames taken by hand at the sensor steps of two 10-step trials with
    /// a 4-step cycle (read at step 0): steps 0, 4, 8 of each trial, clock = 0.5 s per row.
    #[test]
    fn history_follows_the_sensor_schedule_and_differences() {
        let cfg = SimConfig {
            control_dt_s: 0.5,
            read_steps: 1,
            track_steps: 3,
            trial_steps: 10,
            history_frames: 8,
            ..SimConfig::default()
        };
        let angle = |i: usize, r: usize| (i as f64 + 1.0) * 0.01 * (r as f64).powi(2);
        let trace: Vec<TraceRow> = (0..20)
            .map(|r| {
                row(
                    r % 10,
                    (r / 10) as u64,
                    std::array::from_fn(|i| angle(i, r)),
                )
            })
            .collect();
        let h = pose_history_from_trace(&self::trace(trace), &cfg).unwrap();
        let rows = [0usize, 4, 8, 10, 14, 18];
        assert_eq!(h.frames_taken, rows.len());
        assert_eq!(h.last_frame_row, 18);
        let clock = |r: usize| (r + 1) as f64 * 0.5;
        let x = &h.history;
        for (slot, k) in (0..rows.len()).rev().enumerate() {
            for i in 0..MOTORS {
                let pos = angle(i, rows[k]);
                let vel = |k: usize| {
                    if k == 0 {
                        0.0
                    } else {
                        (angle(i, rows[k]) - angle(i, rows[k - 1]))
                            / (clock(rows[k]) - clock(rows[k - 1]))
                    }
                };
                let acc = if k == 0 {
                    0.0
                } else {
                    (vel(k) - vel(k - 1)) / (clock(rows[k]) - clock(rows[k - 1]))
                };
                let col = slot * FRAME_COLS + (i % 3) * 3;
                let leg = i / 3;
                assert!((x.get(leg, col) - pos).abs() < 1e-12);
                assert!((x.get(leg, col + 1) - vel(k)).abs() < 1e-9);
                assert!((x.get(leg, col + 2) - acc).abs() < 1e-9);
            }
        }
        // The two oldest slots were never filled.
        assert!((0..LEGS).all(|l| (6 * FRAME_COLS..8 * FRAME_COLS).all(|c| x.get(l, c) == 0.0)));
    }

    #[test]
    fn a_trace_without_a_sensor_step_is_an_error() {
        let cfg = SimConfig {
            read_steps: 3,
            ..SimConfig::default()
        };
        let t = trace(vec![row(0, 0, [0.0; MOTORS]), row(1, 0, [0.0; MOTORS])]);
        let err = pose_history_from_trace(&t, &cfg).unwrap_err().to_string();
        assert!(err.contains("step % 100 == 2"), "{err}");
        assert!(pose_history_from_trace(&trace(vec![]), &cfg).is_err());
    }

    #[test]
    fn energy_curve_matches_a_naive_sum_and_thresholds() {
        let mut h = PoseHistory::new(LEGS, FRAME_COLS, 50);
        for k in 0..50 {
            let frame: [f64; LEGS * FRAME_COLS] = std::array::from_fn(|j| {
                ((k as f64) * 0.3 + j as f64).sin() * (1.0 + j as f64 / 9.0)
            });
            h.push_frame(&frame);
        }
        let v = DctView::new(&h, (6, 9)).unwrap();
        let total: f64 = v.coeffs.iter().map(|c| c * c).sum();
        // Parseval: the orthonormal transform keeps the energy.
        let ex: f64 = v.x.iter().map(|c| c * c).sum();
        assert!((total - ex).abs() < 1e-9 * ex);
        for k2 in [1, 9, 100, 450] {
            let kept: f64 = (0..6)
                .flat_map(|u| (0..k2).map(move |w| (u, w)))
                .map(|(u, w)| v.coeffs[u * 450 + w].powi(2))
                .sum();
            assert!((v.rho_k2[k2 - 1] - kept / total).abs() < 1e-12);
        }
        assert!((v.rho_keep - v.rho_k2[8]).abs() < 1e-15);
        for (k, t) in THRESHOLDS.iter().enumerate() {
            let k2 = v.k2_for_threshold[k];
            assert!(v.rho_k2[k2 - 1] >= *t && (k2 == 1 || v.rho_k2[k2 - 2] < *t));
        }
        assert!(DctView::new(&h, (7, 9)).is_err());
    }
}
