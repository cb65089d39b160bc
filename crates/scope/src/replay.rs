//! A self-contained HTML page that replays recorded trials of the hexapod in 3D.
//!
//! [`render_html`] turns a trace (one [`TraceRow`] per control step, see docs/design.md "Trace")
//! into one HTML file: the page template, its stylesheet and its script (crates/scope/web/, built
//! into the binary with `include_str!`) and the data as inline JSON. The page needs no network:
//! it has no external script, style, font or image, and no `http(s)` URL at all.
//!
//! The script draws, with a small hand-written canvas-2D perspective renderer, the body (the
//! torso's box, oriented by the body quaternion), the leg segments through the recorded world
//! points (each joint, root to tip, then the foot), the feet (filled when in contact), a ground
//! grid, the body's path and the straight line from the trial's start that the fitness measures.
//! It has play / pause, speed, a time scrubber, four cameras (follow, chase, orbit, fixed) and a
//! panel with the time, the distance so far, the trial and the 54 gait parameters in force.
//!
//! ## Embedded data (schema `scope-replay-1`, [`ReplayData`])
//! Per frame, in flat arrays: `step`, `t_s` (rounded to 0.1 ms), `body` (x, y, z; 1 mm), `quat`
//! (w, x, y, z; 1e-4), `points` (legs × `pts_per_leg` points × xyz, legs in the robot's order; 1 mm),
//! `contact` (bit `l` set when leg `l`'s foot touches the ground) and `distance_m` (exact). The
//! 54 gait parameters are stored only when they change (`params`, rounded to 1e-4 rad). `trials`
//! lists each trial's frame span and its final distance, which is the simulator's fitness for that
//! trial (`TrialResult::distance_m`, the trace's last `distance_m`), kept at full precision.
//! A 15 s trial (470 steps) takes about 0.25 MB.

use serde::{Deserialize, Serialize};

use scope_sim::{Controller, RobotLayout, SimConfig, Simulator, Terrain, TraceRow, TrialResult};

use crate::evolve::BestGenome;

/// The body box drawn when the robot's torso has no box geom: length (x), width (y), height (z),
/// in metres (the Mantis's).
pub const BODY_SIZE_M: [f64; 3] = [2.4, 1.0, 0.25];

/// The name of the data schema embedded in the page.
pub const FORMAT: &str = "scope-replay-1";

const TEMPLATE: &str = include_str!("../web/replay.html");
const STYLE: &str = include_str!("../web/replay.css");
const SCRIPT: &str = include_str!("../web/replay.js");

/// Most trials one page may hold (about 0.25 MB each).
pub const MAX_TRIALS: usize = 200;

/// What the page shows besides the trace: a title, where the gait came from, and (when known)
/// the simulator's result of each trial.
#[derive(Debug, Clone, Default)]
pub struct ReplayMeta {
    /// Page title, e.g. "scope replay: tripod gait".
    pub title: String,
    /// One line naming the source, e.g. "--gait tripod, default config".
    pub source: String,
    /// The simulator's result of each trial of the trace, in order, or empty if unknown (a
    /// trace read from a file). A trial that ended in a fault scores 0 and the page says so.
    pub results: Vec<TrialResult>,
    /// The ground the trials ran on (drawn when it is not flat).
    pub terrain: Terrain,
    /// The damaged legs (`sim.damage`): missing legs are not drawn.
    pub damage: Vec<scope_sim::Damage>,
}

/// A run recorded for the page: the trace and the simulator's result of each trial.
#[derive(Debug, Clone)]
pub struct Recording {
    /// One row per control step of every trial.
    pub trace: Vec<TraceRow>,
    /// One result per trial; `results[k].distance_m` is trial `k`'s fitness.
    pub results: Vec<TrialResult>,
    /// The robot that walked.
    pub robot: RobotLayout,
}

/// Why a trace cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The trace has no rows.
    #[error("the trace has no rows")]
    Empty,
    /// A value is NaN or infinite (JSON cannot carry it and the page could not draw it).
    #[error("trace row {row} (trial {trial}, step {step}): {field} is not finite")]
    NonFinite {
        /// Row index in the trace (0-based, header not counted).
        row: usize,
        /// The row's trial.
        trial: u64,
        /// The row's step.
        step: usize,
        /// The column, named as in the trace CSV header.
        field: String,
    },
    /// The number of trials asked for is out of range.
    #[error("--trials = {0}: allowed 1..={MAX_TRIALS}")]
    Trials(usize),
    /// The simulator could not be built.
    #[error("simulator: {0}")]
    Sim(#[from] scope_sim::SimError),
    /// The genome could not be turned into a policy.
    #[error("genome: {0}")]
    Genome(String),
    /// The embedded data could not be serialised (not expected for finite values).
    #[error("cannot serialise the replay data: {0}")]
    Json(#[from] serde_json::Error),
}

/// One trial's frames in the page: `start..end` (frame indices) and its final distance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialSpan {
    /// The trial number from the trace.
    pub trial: u64,
    /// First frame of the trial.
    pub start: usize,
    /// One past the last frame of the trial.
    pub end: usize,
    /// The trial's fitness: the simulator's `TrialResult::distance_m` when known, else the
    /// `distance_m` of its last row (the same number unless the trial faulted), unrounded.
    pub distance_m: f64,
    /// Why the trial ended early, if it ended in a fault (its fitness is then 0).
    pub fault: Option<String>,
}

/// The gait parameters in force from frame `frame` until the next [`ParamSet`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamSet {
    /// First frame at which these parameters are in force.
    pub frame: usize,
    /// The 54 gait parameters (rounded to 1e-4 rad).
    pub p: Vec<f64>,
}

/// A push on the torso in one frame (`sim.push`): drawn as an arrow into the body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PushMark {
    /// The frame (trace row) it acts in.
    pub frame: usize,
    /// Horizontal force (x, y), N (zero for a kick; 0.1 N).
    pub force_n: [f64; 2],
    /// Velocity kick (x, y), m/s (zero for a force; 1 mm/s).
    pub kick_m_s: [f64; 2],
}

/// The data embedded in the page (schema [`FORMAT`]); see the module docs for units and rounding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayData {
    /// Always [`FORMAT`].
    pub format: String,
    /// Page title.
    pub title: String,
    /// Where the gait came from.
    pub source: String,
    /// The robot's legs, in order.
    pub legs: Vec<String>,
    /// The robot's motors (actuators), in order.
    pub motors: Vec<String>,
    /// Points per leg in `points`: one per joint, then the foot.
    pub pts_per_leg: usize,
    /// The torso box, full sizes (x, y, z), m.
    pub body_size_m: [f64; 3],
    /// The foot radius, m.
    pub foot_radius_m: f64,
    /// The trials, in trace order; their spans cover all frames.
    pub trials: Vec<TrialSpan>,
    /// Step of each frame.
    pub step: Vec<usize>,
    /// Time of each frame, s.
    pub t_s: Vec<f64>,
    /// Body position, 3 per frame, m.
    pub body: Vec<f64>,
    /// Body orientation quaternion (w, x, y, z), 4 per frame.
    pub quat: Vec<f64>,
    /// Each joint and the foot of each leg, `3 · legs · pts_per_leg` per frame, m.
    pub points: Vec<f64>,
    /// Contact bit mask per frame (bit `l` = leg `l`).
    pub contact: Vec<u64>,
    /// Ground-plane distance from the trial's start, per frame, m (unrounded).
    pub distance_m: Vec<f64>,
    /// The gait parameters, stored when they change.
    pub params: Vec<ParamSet>,
    /// The ground's heights under the path, when the ground is not flat (absent on flat
    /// ground, so pages of flat runs are as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terrain: Option<TerrainGrid>,
    /// Legs that are missing (`sim.damage`, kind `missing`), by index: not drawn.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missing_legs: Vec<usize>,
    /// The frames in which a push acts (absent without `sim.push`, so other pages are as
    /// before).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pushes: Vec<PushMark>,
}

/// The ground's heights on a regular grid around the recorded path (for drawing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TerrainGrid {
    /// The terrain's kind (`rough`, `slope`, `steps`).
    pub kind: String,
    /// The grid's first point (x, y), m.
    pub x0: f64,
    /// See `x0`.
    pub y0: f64,
    /// Grid spacing, m.
    pub dx: f64,
    /// Points along x.
    pub nx: usize,
    /// Points along y.
    pub ny: usize,
    /// Heights, row-major in y (`z[j·nx + i]` at `(x0 + i·dx, y0 + j·dx)`), m (1 mm).
    pub z: Vec<f64>,
}

/// Most grid points along one side of the drawn terrain.
const TERRAIN_GRID_MAX: usize = 200;

/// The terrain's heights over the path's bounding box (±3 m), every 0.1 m or coarser so that
/// neither side has more than [`TERRAIN_GRID_MAX`] points.
fn terrain_grid(terrain: &Terrain, body: &[f64]) -> Option<TerrainGrid> {
    if terrain.is_flat() || body.len() < 3 {
        return None;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in body.chunks_exact(3) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let margin = 3.0;
    let (x0, y0) = ((lo[0] - margin).floor(), (lo[1] - margin).floor());
    let span = (hi[0] + margin - x0).max(hi[1] + margin - y0);
    let dx = (span / (TERRAIN_GRID_MAX - 1) as f64).max(0.1);
    let nx = (((hi[0] + margin - x0) / dx).ceil() as usize + 1).min(TERRAIN_GRID_MAX);
    let ny = (((hi[1] + margin - y0) / dx).ceil() as usize + 1).min(TERRAIN_GRID_MAX);
    let z = terrain
        .sample_grid(x0, y0, dx, nx, ny)
        .into_iter()
        .map(|v| round_to(v, POSITION_DECIMALS))
        .collect();
    Some(TerrainGrid {
        kind: terrain.name().to_string(),
        x0,
        y0,
        dx,
        nx,
        ny,
        z,
    })
}

/// Rounds `x` to `decimals` decimal places, mapping −0 to +0 so the JSON stays short.
///
/// `round(x·10^d) / 10^d` divides an integer by an exact power of ten, so the result is the double
/// nearest to the decimal and serialises as at most `d` decimals.
fn round_to(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    (x * scale).round() / scale + 0.0
}

/// Decimal places of positions in the page (1 mm).
pub const POSITION_DECIMALS: i32 = 3;
/// Decimal places of quaternion components in the page.
pub const QUAT_DECIMALS: i32 = 4;
/// Decimal places of times in the page (0.1 ms).
pub const TIME_DECIMALS: i32 = 4;
/// Decimal places of gait parameters in the page (1e-4 rad).
pub const PARAM_DECIMALS: i32 = 4;

/// Builds the data embedded in the page from a trace of `robot` (all its rows, in order).
pub fn replay_data(
    trace: &[TraceRow],
    robot: &RobotLayout,
    meta: &ReplayMeta,
) -> Result<ReplayData, ReplayError> {
    if trace.is_empty() {
        return Err(ReplayError::Empty);
    }
    let pts_per_leg = robot.joints_per_leg() + 1;
    check_finite(trace, robot)?;
    let n = trace.len();
    let mut d = ReplayData {
        format: FORMAT.to_owned(),
        title: meta.title.clone(),
        source: meta.source.clone(),
        legs: robot.legs.clone(),
        motors: robot.actuators.clone(),
        pts_per_leg,
        body_size_m: robot
            .torso_half_size
            .map_or(BODY_SIZE_M, |h| [2.0 * h[0], 2.0 * h[1], 2.0 * h[2]]),
        foot_radius_m: robot.foot_radius_m,
        trials: Vec::new(),
        step: Vec::with_capacity(n),
        t_s: Vec::with_capacity(n),
        body: Vec::with_capacity(3 * n),
        quat: Vec::with_capacity(4 * n),
        points: Vec::with_capacity(3 * robot.legs.len() * pts_per_leg * n),
        contact: Vec::with_capacity(n),
        distance_m: Vec::with_capacity(n),
        params: Vec::new(),
        terrain: None,
        missing_legs: meta
            .damage
            .iter()
            .filter(|d| d.kind == scope_sim::DamageKind::Missing)
            .filter_map(|d| robot.legs.iter().position(|l| *l == d.leg))
            .collect(),
        pushes: Vec::new(),
    };
    for (i, row) in trace.iter().enumerate() {
        let new_trial = d.trials.last().is_none_or(|t| t.trial != row.trial);
        if new_trial {
            d.trials.push(TrialSpan {
                trial: row.trial,
                start: i,
                end: i,
                distance_m: row.distance_m,
                fault: None,
            });
        }
        if let Some(t) = d.trials.last_mut() {
            t.end = i + 1;
            t.distance_m = row.distance_m;
        }
        d.step.push(row.step);
        d.t_s.push(round_to(row.t_s, TIME_DECIMALS));
        d.body
            .extend(row.body_pos.iter().map(|&x| round_to(x, POSITION_DECIMALS)));
        d.quat
            .extend(row.body_quat.iter().map(|&x| round_to(x, QUAT_DECIMALS)));
        for p in &row.points {
            d.points
                .extend(p.iter().map(|&x| round_to(x, POSITION_DECIMALS)));
        }
        let mask =
            row.contact.iter().enumerate().fold(
                0u64,
                |m, (l, &c)| if c && l < 64 { m | (1 << l) } else { m },
            );
        d.contact.push(mask);
        d.distance_m.push(row.distance_m);
        let p: Vec<f64> = row
            .params
            .iter()
            .map(|&x| round_to(x, PARAM_DECIMALS))
            .collect();
        if d.params.last().is_none_or(|last| last.p != p) {
            d.params.push(ParamSet { frame: i, p });
        }
        if row.push_n != [0.0; 2] || row.kick_m_s != [0.0; 2] {
            d.pushes.push(PushMark {
                frame: i,
                force_n: row.push_n.map(|f| round_to(f, 1)),
                kick_m_s: row.kick_m_s.map(|v| round_to(v, 3)),
            });
        }
    }
    for (span, res) in d.trials.iter_mut().zip(&meta.results) {
        span.distance_m = res.distance_m;
        span.fault = res.fault.clone();
    }
    d.terrain = terrain_grid(&meta.terrain, &d.body);
    Ok(d)
}

/// Runs `trials` trials of `ctrl` on a fresh simulator built from `sim`, recording the trace.
pub fn record(
    sim: &SimConfig,
    ctrl: &mut dyn Controller,
    trials: usize,
) -> Result<Recording, ReplayError> {
    if !(1..=MAX_TRIALS).contains(&trials) {
        return Err(ReplayError::Trials(trials));
    }
    let mut simulator = Simulator::new(sim)?;
    let mut trace = Vec::with_capacity(trials * sim.trial_steps);
    let results = (0..trials)
        .map(|_| simulator.run_trial_traced(ctrl, &mut trace))
        .collect();
    Ok(Recording {
        trace,
        results,
        robot: simulator.robot().clone(),
    })
}

/// The replay page of a `best.json` genome: `trials` trials of its policy on a fresh simulator
/// with the run's config (for `scope report`'s `DIR/<method>/best-replay.html`).
///
/// In continuous mode the run evaluated the genome on a robot left by its predecessors, so the
/// replayed distances generally differ from `best.fitness`; the page states both.
pub fn render_best(best: &BestGenome, trials: usize) -> Result<String, ReplayError> {
    let mut policy = best
        .policy()
        .map_err(|e| ReplayError::Genome(e.to_string()))?;
    let rec = record(&best.config.sim, &mut policy, trials)?;
    let meta = ReplayMeta {
        title: format!("scope replay: best {} genome", best.method),
        source: format!(
            "best.json: method {}, seed {}, generation {}, fitness during the run {:.3} m; \
             replayed on a fresh robot",
            best.method, best.config.run.seed, best.generation, best.fitness
        ),
        results: rec.results,
        terrain: best.config.sim.terrain.clone(),
        damage: best.config.sim.damage.clone(),
    };
    render_html(&rec.trace, &rec.robot, &meta)
}

/// Renders the self-contained replay page of a trace of `robot` (see the module docs).
pub fn render_html(
    trace: &[TraceRow],
    robot: &RobotLayout,
    meta: &ReplayMeta,
) -> Result<String, ReplayError> {
    let data = replay_data(trace, robot, meta)?;
    // Inside <script>, "</script" would end the element: JSON allows "\u003c" for '<' in strings
    // (numbers never contain it), so escape every '<'.
    let json = serde_json::to_string(&data)?.replace('<', "\\u003c");
    Ok(crate::template::fill(
        TEMPLATE,
        &[
            ("__TITLE__", &html_escape(&meta.title)),
            ("__STYLE__", STYLE),
            ("__SCRIPT__", SCRIPT),
            ("__DATA__", &json),
        ],
    ))
}

/// Reads the data back out of a page written by [`render_html`] (for tests and tools).
pub fn extract_data(html: &str) -> Option<ReplayData> {
    let open = r#"<script type="application/json" id="scope-data">"#;
    let start = html.find(open)? + open.len();
    let len = html[start..].find("</script>")?;
    serde_json::from_str(&html[start..start + len]).ok()
}

/// Escapes text for an HTML element's content.
fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn check_finite(trace: &[TraceRow], robot: &RobotLayout) -> Result<(), ReplayError> {
    let ppl = robot.joints_per_leg() + 1;
    for (i, row) in trace.iter().enumerate() {
        let bad = |field: String| ReplayError::NonFinite {
            row: i,
            trial: row.trial,
            step: row.step,
            field,
        };
        let named = [("t_s", row.t_s), ("distance_m", row.distance_m)];
        if let Some((name, _)) = named.iter().find(|(_, x)| !x.is_finite()) {
            return Err(bad((*name).to_owned()));
        }
        for (k, x) in row.body_pos.iter().enumerate() {
            if !x.is_finite() {
                return Err(bad(format!("body_{}", ["x", "y", "z"][k])));
            }
        }
        for (k, x) in row.body_quat.iter().enumerate() {
            if !x.is_finite() {
                return Err(bad(format!("body_q{}", ["w", "x", "y", "z"][k])));
            }
        }
        for (k, pt) in row.points.iter().enumerate() {
            for (a, x) in pt.iter().enumerate() {
                if !x.is_finite() {
                    let part = robot.roles.get(k % ppl).map_or("foot", String::as_str);
                    let leg = robot.legs.get(k / ppl).map_or("?", String::as_str);
                    let axis = ["x", "y", "z"][a];
                    return Err(bad(format!("{leg}_{part}_{axis}")));
                }
            }
        }
        if let Some(k) = row.params.iter().position(|x| !x.is_finite()) {
            return Err(bad(format!("p{k}")));
        }
        let push = row.push_n.iter().chain(&row.kick_m_s);
        if let Some(k) = push.clone().position(|x| !x.is_finite()) {
            let cols = ["push_x_n", "push_y_n", "kick_x_m_s", "kick_y_m_s"];
            return Err(bad(cols[k].to_owned()));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assets_have_no_stray_placeholders_or_script_ends() {
        for asset in [STYLE, SCRIPT] {
            for key in ["__TITLE__", "__STYLE__", "__SCRIPT__", "__DATA__"] {
                assert!(!asset.contains(key), "asset contains {key}");
            }
            assert!(!asset.to_ascii_lowercase().contains("</script"));
        }
    }

    #[test]
    fn rounding_gives_short_decimal_json() {
        assert_eq!(
            serde_json::to_string(&round_to(1.234_567, 3)).unwrap(),
            "1.235"
        );
        assert_eq!(
            serde_json::to_string(&round_to(-0.000_1, 3)).unwrap(),
            "0.0"
        );
        assert_eq!(
            serde_json::to_string(&round_to(-12.345_67, 4)).unwrap(),
            "-12.3457"
        );
    }
}
