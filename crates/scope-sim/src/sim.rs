//! The simulator: one MuJoCo world, the servo and CPG control loop, trials and their fitness.

use std::sync::Once;

use mujoco_rs::mujoco_c::{mjtState, mjtWarning};
use mujoco_rs::prelude::{MjData, MjLogMessage, MjModel, MjtLogLevel};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::gait::cpg_target;
use crate::history::{PoseHistory, PoseSensor};
use crate::model::{self, Layout, RobotLayout};
use crate::push::PushStep;
use crate::trace::TraceRow;
use crate::{Controller, ServoUpdate, SimConfig, SimError, TorqueLimit, TrialMode};

/// The outcome of one trial (one fitness evaluation).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct TrialResult {
    /// The fitness: ground-plane distance `sqrt(Δx² + Δy²)` of the body between the start and the
    /// end of the trial, in metres (0 after a fault).
    pub distance_m: f64,
    /// The body's ground-plane displacement `(Δx, Δy)` over the trial, m, whose length is
    /// `distance_m` (0 after a fault). It tells a pushed robot's walk from its slide: a push
    /// along the way it walks adds to the distance as much as walking does.
    #[serde(default)]
    pub displacement_m: [f64; 2],
    /// Lowest body (torso centre) height seen at the end of a control step, in metres.
    pub height_min_m: f64,
    /// Highest body height seen at the end of a control step, in metres.
    pub height_max_m: f64,
    /// Whether the body's up axis had a z-component below [`SimConfig::tip_threshold`] at the end
    /// of any control step.
    pub tipped_over: bool,
    /// How many (motor, step) targets the ±rate limit changed.
    pub rate_clamps: u64,
    /// How many (motor, step) targets the joint-limit clamp changed (after the rate limit).
    pub limit_clamps: u64,
    /// `Some(reason)` when the trial ended in a fault (blow-up, MuJoCo warning, non-finite
    /// controller output); the robot was then reset to the keyframe.
    pub fault: Option<String>,
    /// The trial started from the keyframe because the robot was tipped over at its start
    /// (continuous mode with [`SimConfig::reset_when_tipped`]).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub tip_reset: bool,
    /// Per leg (the robot's order), the fraction of the trial's control steps at whose end its
    /// foot touched something: Cully et al.'s duty factor, the gait-map descriptor.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub duty_factor: Vec<f64>,
}

/// Everything a simulator needs to continue bit-identically: MuJoCo's whole integration state
/// (`mj_getState(mjSTATE_INTEGRATION)`: time, qpos, qvel, act, warm start, ctrl, applied forces,
/// …), the pose history and sensor, the motor targets and gait parameters in force, and the
/// counters.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct SimSnapshot {
    /// The configuration of the simulator that took the snapshot (a restore needs the same).
    pub config: SimConfig,
    /// MuJoCo's compile signature of the model the state belongs to.
    pub model_signature: u64,
    /// The state vector of `mj_getState` with the full integration spec.
    pub physics: Vec<f64>,
    /// The pose history.
    pub history: PoseHistory,
    /// The pose sensor (last frame, for finite differences).
    pub sensor: PoseSensor,
    /// The motor targets in force (motor order).
    pub targets: Vec<f64>,
    /// The gait parameters in force.
    pub params: Vec<f64>,
    /// Simulated seconds since the simulator was made or, in reset mode, since the trial began
    /// (the sensor's clock).
    pub clock_s: f64,
    /// Trials run.
    pub trials: u64,
    /// Trials that ended in a fault.
    pub faults: u64,
    /// Trials that started from the keyframe because the robot was tipped over.
    #[serde(default)]
    pub tip_resets: u64,
    /// The sensor-noise stream (where it is in its sequence).
    #[serde(default = "default_noise_rng")]
    pub sensor_rng: ChaCha8Rng,
    /// The conditions' stream (random push directions, randomised worlds), where it is in its
    /// sequence.
    #[serde(default = "default_noise_rng")]
    pub condition_rng: ChaCha8Rng,
    /// With `window = "handover"`: the next evaluation's window, begun at the end of the last
    /// one (its first decision made by the last controller).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub handover: Option<TrialState>,
    /// With `sim.latency_steps`: the last readings (sensor clock, joint angles), oldest first.
    #[serde(default, skip_serializing_if = "std::collections::VecDeque::is_empty")]
    pub delayed: std::collections::VecDeque<(f64, Vec<f64>)>,
}

fn default_noise_rng() -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(0)
}

/// One MuJoCo world with the hexapod, driven by the paper's control loop.
///
/// Each control step (`control_dt_s`, 32 ms):
/// 1. In a *read* step (the first `read_steps` of every control cycle) the motors hold their last
///    targets; after the last read step the sensor takes a frame, pushes it into the pose history
///    and the controller emits new gait parameters.
/// 2. In a *tracking* step, every motor's target is the CPG value
///    `offset + amplitude·sin(2πF·t + phase)` at the step's start time `t`, clamped first to the
///    measured angle ± `rate_limit_deg`, then to the joint limits.
/// 3. Physics: `substeps` MuJoCo steps; before each, every velocity actuator gets
///    `ctrl = clamp(P·(target − angle), ±max_velocity)` (Webots' position servo). With
///    `slices > 1` the target moves from the step's start angle to the new target in equal parts.
///
/// A trial is `trial_steps` control steps and always starts a new control cycle. The type is
/// `Send`; runs in parallel use one simulator each. Same config and same controller outputs give
/// bit-identical trials.
pub struct Simulator {
    /// The world of the trial in force: the config, or with `sim.randomize` the world drawn
    /// for the current trial (whose config is then `base`).
    cfg: SimConfig,
    /// With `sim.randomize`: the config as given.
    base: Option<Box<SimConfig>>,
    data: MjData<Box<MjModel>>,
    lay: Layout,
    substeps: usize,
    history: PoseHistory,
    sensor: PoseSensor,
    targets: Vec<f64>,
    params: Vec<f64>,
    limits: Vec<[f64; 2]>,
    /// Scratch (allocation-free control steps): angles at the step's start, CPG targets,
    /// angles and velocities for the servo.
    start: Vec<f64>,
    cpg: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    clock_s: f64,
    trials: u64,
    faults: u64,
    tip_resets: u64,
    /// Continuous mode: start a trial from the keyframe when the robot starts it tipped over.
    reset_when_tipped: bool,
    /// How far the keyframe is raised (or lowered) so that the feet rest on the terrain: the
    /// highest ground under any foot at the origin (0 on flat ground).
    spawn_lift_m: f64,
    physics_wall: std::time::Duration,
    /// The sensor-noise stream (used only with `sensor_noise_rad > 0`).
    sensor_rng: ChaCha8Rng,
    /// The conditions' stream (random push directions; used only with `sim.push`).
    condition_rng: ChaCha8Rng,
    /// The heading (rad) of the push in progress.
    push_heading: f64,
    /// This control step's push on the torso, for the trace: the horizontal force (N) and the
    /// velocity kick (m/s), each (x, y), zero when none.
    push_now: ([f64; 2], [f64; 2]),
    /// The angles the locked motors (`sim.damage`) hold during this trial.
    lock_angles: Vec<f64>,
    /// `sim.latency_steps`: the last `latency_steps + 1` readings (sensor clock, angles).
    delayed: std::collections::VecDeque<(f64, Vec<f64>)>,
    /// A trial driven step by step ([`Simulator::step_trial`]), while it lasts.
    stepping: Option<TrialState>,
    /// With `window = "handover"`: the next window, begun by the last trial.
    handover: Option<TrialState>,
    /// The ground's surface (heights and gradients for rough ground's contact planes and the
    /// fault check).
    surface: crate::terrain::Surface,
}

/// What one control step of [`Simulator::step_trial`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepOutcome {
    /// The step's index within its trial (0-based).
    pub step: usize,
    /// The distance from the trial's start after the step, m (0 after a fault).
    pub distance_m: f64,
    /// The body is tipped over now (up axis below `tip_threshold`).
    pub tipped_over: bool,
    /// A frame was pushed into the pose history in this step (the last read step of a cycle).
    pub frame: bool,
    /// The trial's result, when it ended with this step (its last step, or a fault).
    pub finished: Option<TrialResult>,
}

/// A trial (a measured window) in progress: its number, start, running result and the next
/// control step. Opaque: a [`SimSnapshot`] carries the hand-over window already begun.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialState {
    trial: u64,
    p0: [f64; 3],
    res: TrialResult,
    step: usize,
    /// Per leg: control steps that ended with its foot in contact.
    contact_steps: Vec<u32>,
    /// The control cycle's phase at the window's step 0 (0 unless `window = "handover"`).
    #[serde(default)]
    phase0: usize,
    /// Control steps the window spans.
    len: usize,
}

/// What a probe sees each tracking step (tests): the angles measured at the step's start and
/// the commanded targets.
#[derive(Clone, Debug)]
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) struct Probe {
    pub measured: Vec<f64>,
    pub commanded: Vec<f64>,
}

static QUIET: Once = Once::new();
static LOAD_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Drops MuJoCo's warnings and infos (faults are detected from `mjData.warning` and reported in
/// [`TrialResult::fault`]); they would otherwise go to stderr and `MUJOCO_LOG.TXT`. A MuJoCo
/// error (fatal: MuJoCo then ends the process) is still printed, on one line.
fn quiet_handler(msg: &MjLogMessage) {
    if msg.level() == MjtLogLevel::mjLOG_ERROR {
        // MuJoCo formats its own messages in ASCII, so reading the subject cannot fail.
        eprintln!("error: MuJoCo: {}", msg.subject().replace('\n', " "));
    }
}

/// Silences MuJoCo's console and log-file output, once per process. [`Simulator::new`] calls it;
/// call it yourself before using MuJoCo from several threads by other means.
pub fn silence_mujoco_log() {
    QUIET.call_once(|| {
        // SAFETY: the `Once` makes every other caller of `Simulator::new` wait, and scope-sim
        // touches MuJoCo only after this point.
        unsafe { mujoco_rs::prelude::set_log_handler(quiet_handler) };
    });
}

const FAULT_WARNINGS: [(mjtWarning, &str); 6] = [
    (mjtWarning::mjWARN_CONTACTFULL, "contact buffer full"),
    (mjtWarning::mjWARN_CNSTRFULL, "constraint buffer full"),
    (mjtWarning::mjWARN_BADQPOS, "bad qpos (NaN or huge)"),
    (mjtWarning::mjWARN_BADQVEL, "bad qvel (NaN or huge)"),
    (mjtWarning::mjWARN_BADQACC, "bad qacc (NaN or huge)"),
    (mjtWarning::mjWARN_BADCTRL, "bad ctrl (NaN or huge)"),
];

/// The joint angles, motor order, into `out` (no allocation: the control loop calls it every
/// substep).
fn read_angles(data: &MjData<Box<MjModel>>, lay: &Layout, out: &mut [f64]) {
    let q = data.qpos();
    // × 1 is exact: the default convention reads the model's angles bit for bit.
    for ((o, &a), s) in out.iter_mut().zip(&lay.qpos_adr).zip(&lay.sign) {
        *o = s * q[a];
    }
}

/// The joint velocities, motor order, into `out`.
fn read_velocities(data: &MjData<Box<MjModel>>, lay: &Layout, out: &mut [f64]) {
    let v = data.qvel();
    for ((o, &a), s) in out.iter_mut().zip(&lay.dof_adr).zip(&lay.sign) {
        *o = s * v[a];
    }
}

impl Simulator {
    /// Validates `cfg`, loads the model and places the robot in its keyframe pose.
    pub fn new(cfg: &SimConfig) -> Result<Self, SimError> {
        cfg.validate()?;
        silence_mujoco_log();
        let mut sim = Simulator::build(cfg)?;
        if let Some(r) = &cfg.randomize {
            // Until the first trial draws its world: the config's own, without the ranges.
            let world = r.draw(cfg, &sim.lay.robot.legs, 0);
            let mut s = Simulator::build(&world)?;
            s.base = Some(Box::new(cfg.clone()));
            sim = s;
        }
        Ok(sim)
    }

    /// A simulator of exactly `cfg` (no draws), in its keyframe pose.
    fn build(cfg: &SimConfig) -> Result<Self, SimError> {
        let (model, lay) = {
            // The MJCF parser and compiler use process-wide state in some MuJoCo versions;
            // loading one model at a time costs a few ms per simulator and rules that out.
            let _guard = LOAD_LOCK.lock().unwrap_or_else(|e| e.into_inner());
            model::load(cfg)?
        };
        let data = MjData::try_new(model).map_err(|e| SimError::ModelLoad {
            path: cfg
                .model
                .as_ref()
                .map_or("built-in mantis".into(), |p| p.display().to_string()),
            reason: e.to_string(),
        })?;
        let n = lay.robot.motors();
        let lay_reset_when_tipped = lay.robot.reset_when_tipped;
        let mut sim = Simulator {
            cfg: cfg.clone(),
            base: None,
            data,
            substeps: cfg.substeps(),
            history: PoseHistory::with_layout(
                lay.robot.legs.len(),
                lay.robot.frame_cols(),
                cfg.history_frames,
                cfg.history_layout,
            ),
            sensor: PoseSensor::new(),
            targets: lay.key_angles.clone(),
            params: vec![0.0; lay.robot.gait_params()],
            limits: lay.robot.limits_rad.clone(),
            start: vec![0.0; n],
            cpg: vec![0.0; n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            lay,
            clock_s: 0.0,
            trials: 0,
            faults: 0,
            tip_resets: 0,
            reset_when_tipped: cfg.reset_when_tipped.unwrap_or(lay_reset_when_tipped),
            spawn_lift_m: 0.0,
            physics_wall: std::time::Duration::ZERO,
            sensor_rng: default_noise_rng(),
            condition_rng: default_noise_rng(),
            push_heading: 0.0,
            push_now: ([0.0; 2], [0.0; 2]),
            lock_angles: Vec::new(),
            delayed: std::collections::VecDeque::new(),
            stepping: None,
            handover: None,
            surface: crate::terrain::Surface::new(&cfg.terrain),
        };
        sim.history.clear();
        sim.reset_to_keyframe(0.0);
        if !cfg.terrain.is_flat() {
            sim.spawn_lift_m = sim.spawn_lift();
            sim.reset_to_keyframe(0.0);
        }
        sim.fill_delay();
        Ok(sim)
    }

    /// With `sim.latency_steps = L`: the readings of the last L control steps, as if the robot
    /// had stood still in its current pose (at the start, and at every reset-mode trial).
    fn fill_delay(&mut self) {
        self.delayed.clear();
        let l = self.cfg.latency_steps;
        if l == 0 {
            return;
        }
        let mut q = vec![0.0; self.lay.qpos_adr.len()];
        read_angles(&self.data, &self.lay, &mut q);
        for k in (1..=l).rev() {
            self.delayed
                .push_back((self.clock_s - k as f64 * self.cfg.control_dt_s, q.clone()));
        }
    }

    /// With `sim.randomize`, at the start of a trial: draws the trial's world from the
    /// conditions' stream and rebuilds the model when it differs from the one in force.
    fn draw_world(&mut self) -> Result<(), SimError> {
        let Some(base) = self.base.take() else {
            return Ok(());
        };
        let seed = self.condition_rng.next_u64();
        let world = match &base.randomize {
            Some(r) => r.draw(&base, &self.lay.robot.legs, seed),
            None => (*base).clone(),
        };
        if world != self.cfg {
            let fresh = Simulator::build(&world)?;
            // Only the physics and what it implies change; the streams, counters and the
            // controller's side (history, sensor) go on.
            self.cfg = fresh.cfg;
            self.data = fresh.data;
            self.lay = fresh.lay;
            self.substeps = fresh.substeps;
            self.limits = fresh.limits;
            self.spawn_lift_m = fresh.spawn_lift_m;
            self.surface = fresh.surface;
            self.reset_when_tipped = fresh.reset_when_tipped;
        }
        self.base = Some(base);
        Ok(())
    }

    /// Seeds the sensor noise (`sensor_noise_rad`): a run seeds it from its own seed, so that
    /// the noise is the same for the same run and different across runs.
    pub fn seed_sensor_noise(&mut self, seed: u64) {
        self.sensor_rng = ChaCha8Rng::seed_from_u64(seed);
    }

    /// Seeds the conditions' stream (the directions of `sim.push` with `direction = "random"`):
    /// a run seeds it from its own seed, as it does the sensor noise.
    pub fn seed_conditions(&mut self, seed: u64) {
        self.condition_rng = ChaCha8Rng::seed_from_u64(seed);
    }

    /// The configuration in force.
    pub fn config(&self) -> &SimConfig {
        self.base.as_deref().unwrap_or(&self.cfg)
    }

    /// The world of the current (or last) trial: [`Simulator::config`] itself, or with
    /// `sim.randomize` the world drawn for that trial.
    pub fn world(&self) -> &SimConfig {
        &self.cfg
    }

    /// The pose history (what the controller sees).
    pub fn history(&self) -> &PoseHistory {
        &self.history
    }

    /// Trials that ended in a fault so far.
    pub fn faults(&self) -> u64 {
        self.faults
    }

    /// Trials run so far.
    pub fn trials(&self) -> u64 {
        self.trials
    }

    /// MuJoCo's simulation time in seconds (reset to 0 by every reset-mode trial).
    pub fn time_s(&self) -> f64 {
        self.data.time()
    }

    /// The robot's legs, joints and motors (the naming convention of `model.rs`).
    pub fn robot(&self) -> &RobotLayout {
        &self.lay.robot
    }

    /// The current joint angles, motor order.
    pub fn joint_angles(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.lay.qpos_adr.len()];
        read_angles(&self.data, &self.lay, &mut q);
        q
    }

    /// The current joint velocities (rad/s), motor order.
    pub fn joint_velocities(&self) -> Vec<f64> {
        let mut v = vec![0.0; self.lay.dof_adr.len()];
        read_velocities(&self.data, &self.lay, &mut v);
        v
    }

    /// The body (torso) position and orientation quaternion `(w, x, y, z)` in the world.
    pub fn body_pose(&self) -> ([f64; 3], [f64; 4]) {
        let q = &self.data.qpos()[self.lay.root_qpos..self.lay.root_qpos + 7];
        ([q[0], q[1], q[2]], [q[3], q[4], q[5], q[6]])
    }

    /// The body's linear and angular velocity `(vx, vy, vz, wx, wy, wz)` (the free joint's qvel:
    /// linear in the world frame, angular in the body frame).
    pub fn body_velocity(&self) -> [f64; 6] {
        let v = &self.data.qvel()[self.lay.root_dof..self.lay.root_dof + 6];
        std::array::from_fn(|i| v[i])
    }

    /// World positions of the foot centres (legs in the robot's order).
    pub fn foot_positions(&mut self) -> Vec<[f64; 3]> {
        self.data.kinematics();
        let g = self.data.geom_xpos();
        self.lay.foot_geom.iter().map(|&f| g[f]).collect()
    }

    /// The radius of each foot geom (for ground clearance).
    pub fn foot_radii(&self) -> Vec<f64> {
        let s = self.data.model().geom_size();
        self.lay.foot_geom.iter().map(|&f| s[f][0]).collect()
    }

    /// Wall time spent inside MuJoCo's `mj_step` since the simulator was made (the rest of a
    /// trial's time is the control loop, the sensor and the controller). Not part of snapshots.
    pub fn physics_wall_time(&self) -> std::time::Duration {
        self.physics_wall
    }

    /// Read-only access to MuJoCo's data (model, state, contacts, timers) for what this crate
    /// does not wrap.
    pub fn mujoco_data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// Physics substeps per control step.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Runs one trial with `ctrl` and returns its fitness and diagnostics.
    pub fn run_trial(&mut self, ctrl: &mut dyn Controller) -> TrialResult {
        self.run(ctrl, None, None)
    }

    /// Like [`Simulator::run_trial`], and appends one [`TraceRow`] per control step to `trace`.
    /// The physics is the same as without a trace (bit-identical results).
    pub fn run_trial_traced(
        &mut self,
        ctrl: &mut dyn Controller,
        trace: &mut Vec<TraceRow>,
    ) -> TrialResult {
        self.run(ctrl, Some(trace), None)
    }

    #[cfg(test)]
    pub(crate) fn run_trial_probed(
        &mut self,
        ctrl: &mut dyn Controller,
        probe: &mut Vec<Probe>,
    ) -> TrialResult {
        self.run(ctrl, None, Some(probe))
    }

    /// Starts a trial driven one control step at a time ([`Simulator::step_trial`]), as
    /// [`Simulator::run_trial`] starts one (the mode's reset, the trial's number). A trial in
    /// progress is dropped. `Some` is a trial that ended at once (a randomised world that does
    /// not load).
    pub fn start_trial(&mut self) -> Option<TrialResult> {
        self.stepping = None;
        match self.begin_trial() {
            Ok(st) => {
                self.stepping = Some(st);
                None
            }
            Err(res) => Some(res),
        }
    }

    /// One control step of the trial [`Simulator::start_trial`] started (starting one if none
    /// is in progress), with `params` as the gait parameters in force from this step on (3 per
    /// motor; the controller's output, which a trial run by [`Simulator::run_trial`] gets once
    /// per cycle). The same steps with the same parameters are the same trial as
    /// `run_trial`'s, bit for bit. Errors for a wrong number of parameters.
    pub fn step_trial(&mut self, params: &[f64]) -> Result<StepOutcome, SimError> {
        if self.cfg.window == crate::Window::Handover {
            return Err(SimError::config(
                "window",
                "\"handover\"",
                "trials driven step by step use window = \"trial\" (a hand-over window needs the next controller)",
            ));
        }
        if params.len() != self.params.len() {
            return Err(SimError::config(
                "params",
                params.len(),
                format!("need {} gait parameters (3 per motor)", self.params.len()),
            ));
        }
        if self.stepping.is_none()
            && let Some(res) = self.start_trial()
        {
            return Ok(StepOutcome {
                step: 0,
                distance_m: 0.0,
                tipped_over: false,
                frame: false,
                finished: Some(res),
            });
        }
        let Some(mut st) = self.stepping.take() else {
            return Err(SimError::Snapshot("no trial in progress".into()));
        };
        self.params.copy_from_slice(params);
        let c = (st.step + st.phase0) % self.cfg.cycle_steps();
        let frame = c + 1 == self.cfg.read_steps;
        match self.control_step(&mut st, None, None) {
            Err(res) => Ok(StepOutcome {
                step: st.step - 1,
                distance_m: 0.0,
                tipped_over: res.tipped_over,
                frame,
                finished: Some(res),
            }),
            Ok(()) => {
                let out = StepOutcome {
                    step: st.step - 1,
                    distance_m: st.res.distance_m,
                    tipped_over: self.up_z() < self.cfg.tip_threshold,
                    frame,
                    finished: (st.step >= st.len).then(|| st.res.clone()),
                };
                if out.finished.is_none() {
                    self.stepping = Some(st);
                }
                Ok(out)
            }
        }
    }

    /// Holds the current targets for `steps` control steps, with no controller and no frames
    /// (for tests and settling). Returns `Some(reason)` on a fault.
    pub fn hold(&mut self, steps: usize) -> Option<String> {
        for _ in 0..steps {
            read_angles(&self.data, &self.lay, &mut self.start);
            let fault = self.physics_step();
            self.clock_s += self.cfg.control_dt_s;
            if let Some(f) = fault {
                self.fault_reset();
                return Some(f);
            }
        }
        None
    }

    /// Sets the targets the motors hold until the next tracking step (motor order, radians;
    /// extra values are ignored, missing ones keep their target).
    pub fn set_targets(&mut self, targets: &[f64]) {
        let n = targets.len().min(self.targets.len());
        self.targets[..n].copy_from_slice(&targets[..n]);
    }

    fn reset_to_keyframe(&mut self, time_s: f64) {
        // The model always has keyframe 0 (checked at load).
        let _ = self.data.reset_keyframe(0);
        if self.spawn_lift_m != 0.0 {
            let z = self.lay.root_qpos + 2;
            self.data.qpos_mut()[z] += self.spawn_lift_m;
        }
        self.data.set_time(time_s);
        self.targets.clone_from(&self.lay.key_angles);
        self.data.forward();
    }

    /// The lift that puts the keyframe's feet on the terrain: the highest ground within each
    /// foot's radius (+2 cm) of where the foot stands on flat ground, over all feet. Called with
    /// the robot in the unlifted keyframe.
    fn spawn_lift(&mut self) -> f64 {
        let feet = self.foot_positions();
        let radii = self.foot_radii();
        let mut pts = Vec::new();
        for (p, r) in feet.iter().zip(&radii) {
            let reach = r + 0.02;
            for i in -4..=4 {
                for j in -4..=4 {
                    pts.push((p[0] + reach * i as f64 / 4.0, p[1] + reach * j as f64 / 4.0));
                }
            }
        }
        pts.into_iter()
            .map(|(x, y)| self.surface.height(x, y))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Trials that started from the keyframe because the robot was tipped over at their start.
    pub fn tip_resets(&self) -> u64 {
        self.tip_resets
    }

    /// After a fault: back to the keyframe, keeping the simulation clock running in continuous
    /// mode (the CPG phase and the sensor's dt stay meaningful).
    fn fault_reset(&mut self) {
        let t = self.data.time();
        let t = if t.is_finite() { t } else { 0.0 };
        self.reset_to_keyframe(t);
        self.faults += 1;
    }

    /// One control step of physics: `substeps` MuJoCo steps towards `self.targets`, sliced from
    /// `self.start` (the angles at the step's start) when `slices > 1`. Returns a fault reason.
    fn physics_step(&mut self) -> Option<String> {
        let slices = self.cfg.slices;
        let n = self.substeps;
        let per_substep = self.cfg.servo_update == ServoUpdate::Substep;
        for s in 0..n {
            // Slice k (1-based) covers substeps [(k-1)·n/slices, k·n/slices).
            let k = (s * slices) / n + 1;
            let new_slice = s == 0 || k != ((s - 1) * slices) / n + 1;
            if per_substep || new_slice {
                let frac = k as f64 / slices as f64;
                self.servo(frac);
            }
            if !self.lay.contact_planes.is_empty() {
                self.place_contact_planes();
            }
            let t0 = std::time::Instant::now();
            self.data.step();
            self.physics_wall += t0.elapsed();
            let w = &self.data.ffi().warning;
            for (kind, what) in FAULT_WARNINGS {
                if w[kind as usize].number > 0 {
                    return Some(format!(
                        "MuJoCo warning: {what} at t = {:.3} s",
                        self.data.time()
                    ));
                }
            }
        }
        self.check_state()
    }

    /// Rough ground: every contact plane to the surface's tangent plane below its foot (or
    /// the torso), from the kinematics of the current state (recomputed here, so that the
    /// planes depend on the state alone: not on whether a trace or a restore touched the
    /// kinematics since the last step).
    fn place_contact_planes(&mut self) {
        self.data.kinematics();
        // SAFETY: mocap ids and geom/body ids from the layout, within the model's counts;
        // plain numbers written into mjData between steps.
        unsafe {
            let d = self.data.ffi_mut();
            for &(mocap, anchor) in &self.lay.contact_planes {
                let p = match anchor {
                    model::PlaneAnchor::Geom(g) => d.geom_xpos.add(3 * g),
                    model::PlaneAnchor::Body(b) => d.xpos.add(3 * b),
                };
                let (x, y) = (*p, *p.add(1));
                let (z, gx, gy) = self.surface.height_and_gradient(x, y);
                // The rotation taking +z to the normal n = (−gx, −gy, 1)/|·|: the quaternion
                // (1 + n_z, z × n) normalised.
                let norm = (gx * gx + gy * gy + 1.0).sqrt();
                let (nx, ny, nz) = (-gx / norm, -gy / norm, 1.0 / norm);
                let (qw, qx, qy) = (1.0 + nz, -ny, nx);
                let qn = (qw * qw + qx * qx + qy * qy).sqrt();
                let pos = d.mocap_pos.add(3 * mocap);
                *pos = x;
                *pos.add(1) = y;
                *pos.add(2) = z;
                let q = d.mocap_quat.add(4 * mocap);
                *q = qw / qn;
                *q.add(1) = qx / qn;
                *q.add(2) = qy / qn;
                *q.add(3) = 0.0;
            }
        }
    }

    /// Webots' position servo, from the current state: the velocity command
    /// `V = clamp(P·(target − q), ±v_max)` (with the torque limit on the command,
    /// `V ∈ q̇ ± τ_max/kv`), written to the actuators (a velocity servo takes V; a position servo
    /// takes `q + V/P`, the same command). `frac` is the slice's share of the move from `start`.
    fn servo(&mut self, frac: f64) {
        let p = self.cfg.servo_p;
        let vmax = self.cfg.max_velocity_rad_s;
        let on_command = self.cfg.torque_limit == TorqueLimit::Command;
        let sliced = self.cfg.slices > 1;
        read_angles(&self.data, &self.lay, &mut self.q);
        read_velocities(&self.data, &self.lay, &mut self.qd);
        let (q, qd, start, targets) = (&self.q, &self.qd, &self.start, &self.targets);
        let lay = &self.lay;
        let c = self.data.ctrl_mut();
        for i in 0..q.len() {
            if lay.kv[i] == 0.0 {
                // An unpowered motor (`sim.damage`): no gain, and no command either.
                c[lay.actuator_id[i]] = 0.0;
                continue;
            }
            let tgt = if sliced {
                start[i] + frac * (targets[i] - start[i])
            } else {
                targets[i]
            };
            let v = (p * (tgt - q[i])).clamp(-vmax, vmax);
            let cmd = if on_command {
                let dv = lay.torque_max[i] / lay.kv[i];
                let v = v.clamp(qd[i] - dv, qd[i] + dv);
                if lay.position_servo { q[i] + v / p } else { v }
            } else if lay.position_servo {
                // The same command as a position target (kept in this form so that the
                // first reproduction's physics stays bit-identical).
                tgt.clamp(q[i] - vmax / p, q[i] + vmax / p)
            } else {
                v
            };
            // Back to the model's convention (every step above is odd in the angles, so a
            // negated joint gets exactly the negated command).
            c[lay.actuator_id[i]] = lay.sign[i] * cmd;
        }
    }

    /// A blow-up check of the state after a control step.
    fn check_state(&self) -> Option<String> {
        let lim = self.cfg.fault_speed_limit;
        if let Some(i) = self.data.qpos().iter().position(|v| !v.is_finite()) {
            return Some(format!("non-finite qpos[{i}]"));
        }
        if let Some((i, v)) = self
            .data
            .qvel()
            .iter()
            .enumerate()
            .find(|(_, v)| v.is_nan() || v.abs() > lim)
        {
            return Some(format!("blow-up: |qvel[{i}]| = {v:.3e} > {lim}"));
        }
        let a = self.lay.root_qpos;
        let mut z = self.data.qpos()[a + 2];
        if !self.cfg.terrain.is_flat() {
            // Above (or below) the ground under the body, not the origin's.
            z -= self
                .surface
                .height(self.data.qpos()[a], self.data.qpos()[a + 1]);
        }
        if !(-1.0..=self.cfg.fault_height_limit_m).contains(&z) {
            return Some(format!("blow-up: body height {z:.3e} m"));
        }
        None
    }

    /// The z-component of the body's up axis: `1 − 2(qx² + qy²)` for the unit quaternion.
    fn up_z(&self) -> f64 {
        let (_, q) = self.body_pose();
        let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]) / n2
    }

    fn run(
        &mut self,
        ctrl: &mut dyn Controller,
        mut trace: Option<&mut Vec<TraceRow>>,
        mut probe: Option<&mut Vec<Probe>>,
    ) -> TrialResult {
        let mut st = match self.handover.take() {
            Some(st) => st,
            None => match self.begin_trial() {
                Ok(st) => st,
                Err(res) => return res,
            },
        };
        while st.step < st.len {
            if let Err(res) = self.control_step(&mut st, Some(&mut *ctrl), probe.as_deref_mut()) {
                return res;
            }
            if let Some(tr) = trace.as_deref_mut() {
                tr.push(self.trace_row(st.trial, st.step - 1, st.res.distance_m));
            }
        }
        if self.cfg.window == crate::Window::Handover {
            self.begin_handover(&st, ctrl, trace);
        }
        st.res
    }

    /// The release's hand-over: the next window starts where this one was measured, in the
    /// middle of a control cycle, and `ctrl` (this window's controller) still runs it up to and
    /// including its first decision; the next controller takes over from there. A fault on
    /// the way drops the begun window (the next trial then starts a new cycle, as the first).
    fn begin_handover(
        &mut self,
        done: &TrialState,
        ctrl: &mut dyn Controller,
        mut trace: Option<&mut Vec<TraceRow>>,
    ) {
        let cycle = self.cfg.cycle_steps();
        let Ok(mut next) = self.begin_trial() else {
            return;
        };
        next.phase0 = (done.phase0 + done.len) % cycle;
        next.len = self.cfg.window_steps();
        loop {
            let c = (next.step + next.phase0) % cycle;
            if self
                .control_step(&mut next, Some(&mut *ctrl), None)
                .is_err()
            {
                return;
            }
            if let Some(tr) = trace.as_deref_mut() {
                tr.push(self.trace_row(next.trial, next.step - 1, next.res.distance_m));
            }
            if c + 1 == self.cfg.read_steps || next.step >= next.len {
                break;
            }
        }
        self.handover = Some(next);
    }

    /// The start of a trial: the mode's reset (or continuous mode's tip reset and recentring),
    /// the trial's number and start, the locked joints' angles. `Err` is a trial that ended at
    /// once (a randomised world that does not load).
    fn begin_trial(&mut self) -> Result<TrialState, TrialResult> {
        let mut tip_reset = false;
        match self.cfg.mode {
            TrialMode::Reset => {
                if let Err(e) = self.draw_world() {
                    self.trials += 1;
                    self.faults += 1;
                    return Err(TrialResult {
                        distance_m: 0.0,
                        displacement_m: [0.0; 2],
                        height_min_m: 0.0,
                        height_max_m: 0.0,
                        tipped_over: false,
                        rate_clamps: 0,
                        limit_clamps: 0,
                        fault: Some(format!("the trial's drawn world does not load: {e}")),
                        tip_reset: false,
                        duty_factor: Vec::new(),
                    });
                }
                self.reset_to_keyframe(0.0);
                // Nothing of the previous trial reaches the controller: the history, the
                // sensor's finite differences and its clock start over, as in a fresh simulator.
                self.history.clear();
                self.sensor = PoseSensor::new();
                self.clock_s = 0.0;
                self.fill_delay();
            }
            TrialMode::Continuous => {
                if self.reset_when_tipped && self.up_z() < self.cfg.tip_threshold {
                    let t = self.data.time();
                    self.reset_to_keyframe(t);
                    self.tip_resets += 1;
                    tip_reset = true;
                }
                self.recentre_if_far();
            }
        }
        let trial = self.trials;
        self.trials += 1;
        let (p0, _) = self.body_pose();
        let res = TrialResult {
            distance_m: 0.0,
            displacement_m: [0.0; 2],
            height_min_m: p0[2],
            height_max_m: p0[2],
            tipped_over: self.up_z() < self.cfg.tip_threshold,
            rate_clamps: 0,
            limit_clamps: 0,
            fault: None,
            tip_reset,
            duty_factor: Vec::new(),
        };
        if self.lay.locked.iter().any(|&l| l) {
            // Locked joints hold the angles they start the trial with.
            let mut lock = vec![0.0; self.lay.qpos_adr.len()];
            read_angles(&self.data, &self.lay, &mut lock);
            for (i, &l) in self.lay.locked.iter().enumerate() {
                if l {
                    self.targets[i] = lock[i];
                }
            }
            self.lock_angles = lock;
        }
        Ok(TrialState {
            trial,
            p0,
            res,
            step: 0,
            contact_steps: vec![0; self.lay.foot_geom.len()],
            phase0: 0,
            len: self.cfg.trial_steps,
        })
    }

    /// Control step `st.step` of the trial: the CPG targets (tracking steps), pushes, physics,
    /// and at the end of the read steps a frame for the pose history and, with `ctrl`, new gait
    /// parameters (without one, the parameters in force stay). `Err` is the trial ended by a
    /// fault.
    fn control_step(
        &mut self,
        st: &mut TrialState,
        ctrl: Option<&mut dyn Controller>,
        probe: Option<&mut Vec<Probe>>,
    ) -> Result<(), TrialResult> {
        let step = st.step;
        st.step += 1;
        let cycle = self.cfg.cycle_steps();
        let read = self.cfg.read_steps;
        let rate = self.cfg.rate_limit_deg.to_radians();
        let f_hz = self.cfg.frequency_hz;
        let cdt = self.cfg.control_dt_s;
        let res = &mut st.res;
        let c = (step + st.phase0) % cycle;
        read_angles(&self.data, &self.lay, &mut self.start);
        if c >= read {
            let t = self.data.time();
            let start = &self.start;
            let tg = &mut self.cpg;
            for i in 0..tg.len() {
                if self.lay.locked[i] {
                    // A locked joint ignores the gait (no command, so no clamp).
                    tg[i] = self.lock_angles[i];
                    continue;
                }
                let raw = cpg_target(&self.params, i, f_hz, t);
                let r = raw.clamp(start[i] - rate, start[i] + rate);
                if r != raw {
                    res.rate_clamps += 1;
                }
                let [lo, hi] = self.limits[i];
                let l = r.clamp(lo, hi);
                if l != r {
                    res.limit_clamps += 1;
                }
                tg[i] = l;
            }
            self.targets.copy_from_slice(&self.cpg);
            if let Some(p) = probe {
                p.push(Probe {
                    measured: self.start.clone(),
                    commanded: self.cpg.clone(),
                });
            }
        }
        self.push_now = ([0.0; 2], [0.0; 2]);
        if self.cfg.push.is_some() {
            self.push(step as f64 * cdt);
        }
        let fault = self.physics_step();
        self.clock_s += cdt;
        if let Some(f) = fault {
            return Err(self.end_with_fault(st.res.clone(), f));
        }
        let latency = self.cfg.latency_steps;
        if latency > 0 {
            // Keep the last L + 1 readings; the frame takes the oldest (L steps ago).
            let mut q = if self.delayed.len() > latency {
                self.delayed.pop_front().map(|(_, q)| q).unwrap_or_default()
            } else {
                vec![0.0; self.q.len()]
            };
            q.resize(self.q.len(), 0.0);
            read_angles(&self.data, &self.lay, &mut q);
            self.delayed.push_back((self.clock_s, q));
        }
        if c == read - 1 {
            let mut clock = self.clock_s;
            if let Some((t, q)) = self.delayed.front().filter(|_| latency > 0) {
                clock = *t;
                self.q.copy_from_slice(q);
            } else {
                read_angles(&self.data, &self.lay, &mut self.q);
            }
            let sigma = self.cfg.sensor_noise_rad;
            if sigma > 0.0 {
                for q in self.q.iter_mut() {
                    let n: f64 = StandardNormal.sample(&mut self.sensor_rng);
                    *q += sigma * n;
                }
            }
            let frame = self
                .sensor
                .frame(clock, &self.q, self.lay.robot.joints_per_leg());
            self.history.push_frame(&frame);
            if let Some(ctrl) = ctrl {
                ctrl.gait_params(&self.history, &mut self.params);
            }
            if let Some(k) = self.params.iter().position(|v| !v.is_finite()) {
                let f = format!("controller output p{k} = {} is not finite", self.params[k]);
                self.params.fill(0.0);
                return Err(self.end_with_fault(st.res.clone(), f));
            }
        }
        let (pos, _) = self.body_pose();
        let res = &mut st.res;
        res.height_min_m = res.height_min_m.min(pos[2]);
        res.height_max_m = res.height_max_m.max(pos[2]);
        if self.up_z() < self.cfg.tip_threshold {
            res.tipped_over = true;
        }
        let p0 = st.p0;
        res.displacement_m = [pos[0] - p0[0], pos[1] - p0[1]];
        res.distance_m = (res.displacement_m[0].powi(2) + res.displacement_m[1].powi(2)).sqrt();
        // The duty factor so far: the feet in contact at the end of this step (no allocation:
        // a few feet against a few contacts).
        let n = st.step as f64;
        res.duty_factor.resize(st.contact_steps.len(), 0.0);
        for (leg, &g) in self.lay.foot_geom.iter().enumerate() {
            let touching = self.touches(g);
            st.contact_steps[leg] += touching as u32;
            res.duty_factor[leg] = st.contact_steps[leg] as f64 / n;
        }
        Ok(())
    }

    /// `sim.push` at the control step starting at trial time `t`: sets (or clears) the force
    /// on the torso, or kicks its horizontal velocity.
    fn push(&mut self, t: f64) {
        // Borrowed, not cloned: this runs every control step of a pushed trial.
        let Some(p) = &self.cfg.push else {
            return;
        };
        let step = p.step(t, self.cfg.control_dt_s);
        if step == PushStep::Start {
            self.push_heading = match p.heading_rad() {
                Some(h) => h,
                None => self.condition_rng.random_range(0.0..std::f64::consts::TAU),
            };
        }
        let (c, s) = (self.push_heading.cos(), self.push_heading.sin());
        let torso = self.lay.torso_body;
        match (step, p.force_n, p.velocity_m_s) {
            (PushStep::None, ..) => self.data.xfrc_applied_mut()[torso] = [0.0; 6],
            (_, Some(f), _) => {
                self.data.xfrc_applied_mut()[torso] = [f * c, f * s, 0.0, 0.0, 0.0, 0.0];
                self.push_now.0 = [f * c, f * s];
            }
            (PushStep::Start, None, Some(v)) => {
                let d = self.lay.root_dof;
                let qvel = self.data.qvel_mut();
                qvel[d] += v * c;
                qvel[d + 1] += v * s;
                self.push_now.1 = [v * c, v * s];
            }
            _ => {}
        }
    }

    fn end_with_fault(&mut self, mut res: TrialResult, reason: String) -> TrialResult {
        self.fault_reset();
        res.distance_m = 0.0;
        res.displacement_m = [0.0; 2];
        res.fault = Some(reason);
        res
    }

    /// Continuous mode, between trials: on flat ground back to the origin beyond
    /// `recentre_distance_m` (the paper's rule); on another terrain by whole periods, so the
    /// ground under the robot is the same ([`crate::Terrain::recentre`]).
    fn recentre_if_far(&mut self) {
        let a = self.lay.root_qpos;
        let (x, y) = (self.data.qpos()[a], self.data.qpos()[a + 1]);
        if self.cfg.terrain.is_flat() {
            if (x * x + y * y).sqrt() > self.cfg.recentre_distance_m {
                let q = self.data.qpos_mut();
                q[a] = 0.0;
                q[a + 1] = 0.0;
                self.data.forward();
            }
        } else if let Some((dx, dy, dz)) = self.cfg.terrain.recentre(x, y) {
            let q = self.data.qpos_mut();
            q[a] += dx;
            q[a + 1] += dy;
            q[a + 2] += dz;
            self.data.forward();
        }
    }

    /// Whether geom `g` is in one of the current contacts (a foot on the ground).
    fn touches(&self, g: usize) -> bool {
        self.data
            .contact()
            .iter()
            .any(|con| con.geom[0] as usize == g || con.geom[1] as usize == g)
    }

    fn trace_row(&mut self, trial: u64, step: usize, distance_m: f64) -> TraceRow {
        // mj_step leaves the kinematics of the state before its last integration; recompute them
        // for the current state (this touches no state, so a traced run stays bit-identical).
        self.data.kinematics();
        let (pos, quat) = self.body_pose();
        let anchors = self.data.xanchor();
        let geoms = self.data.geom_xpos();
        let legs = self.lay.foot_geom.len();
        let jpl = self.lay.robot.joints_per_leg();
        let mut points = Vec::with_capacity(legs * (jpl + 1));
        for leg in 0..legs {
            for j in 0..jpl {
                points.push(anchors[self.lay.joint_id[jpl * leg + j]]);
            }
            points.push(geoms[self.lay.foot_geom[leg]]);
        }
        let contact: Vec<bool> = self
            .lay
            .foot_geom
            .iter()
            .map(|&g| self.touches(g))
            .collect();
        TraceRow {
            trial,
            step,
            t_s: self.data.time(),
            body_pos: pos,
            body_quat: quat,
            q: self.joint_angles(),
            points,
            contact,
            distance_m,
            params: self.params.clone(),
            push_n: self.push_now.0,
            kick_m_s: self.push_now.1,
        }
    }

    /// The whole state, for checkpoints.
    pub fn snapshot(&self) -> SimSnapshot {
        let spec = mjtState::mjSTATE_INTEGRATION as u32;
        SimSnapshot {
            config: self.config().clone(),
            model_signature: self.data.model().signature(),
            physics: self.data.state(spec).to_vec(),
            history: self.history.clone(),
            sensor: self.sensor.clone(),
            targets: self.targets.clone(),
            params: self.params.clone(),
            clock_s: self.clock_s,
            trials: self.trials,
            faults: self.faults,
            tip_resets: self.tip_resets,
            sensor_rng: self.sensor_rng.clone(),
            condition_rng: self.condition_rng.clone(),
            delayed: self.delayed.clone(),
            handover: self.handover.clone(),
        }
    }

    /// Restores a [`SimSnapshot`] of a simulator with the same model and configuration; the run
    /// then continues bit-identically.
    pub fn restore(&mut self, s: &SimSnapshot) -> Result<(), SimError> {
        if s.config != *self.config() {
            return Err(SimError::Snapshot(
                "it was taken with another [sim] configuration".into(),
            ));
        }
        self.transplant(s)
    }

    /// Puts this simulator in the state of a snapshot taken by a simulator of the same model
    /// whose physics settings may differ (another physics step, servo or solver option): the
    /// robot's positions, velocities and actuator state, the time, the pose history and sensor,
    /// the targets and gait parameters, the counters. `scope physics-check` uses it to start
    /// a setting and its fine reference from the same state, so that they are compared on
    /// paired trials. With the same configuration it is [`Simulator::restore`].
    pub fn transplant(&mut self, s: &SimSnapshot) -> Result<(), SimError> {
        let spec = mjtState::mjSTATE_INTEGRATION as u32;
        // A randomised world is redrawn (and the robot placed) at the next trial's start: the
        // physics state of the last drawn world is not needed, and may belong to another model.
        let physics = self.base.is_none();
        if physics && s.model_signature != self.data.model().signature() {
            return Err(SimError::Snapshot(
                "it belongs to another robot model".into(),
            ));
        }
        let need = self.data.model().state_size(spec);
        if physics && s.physics.len() != need {
            return Err(SimError::Snapshot(format!(
                "physics state has {} values, the model needs {need}",
                s.physics.len()
            )));
        }
        if s.history.frames() != self.history.frames() {
            return Err(SimError::Snapshot(format!(
                "pose history has {} frames, sim.history_frames = {}",
                s.history.frames(),
                self.history.frames()
            )));
        }
        if s.targets.len() != self.targets.len() {
            return Err(SimError::Snapshot(format!(
                "{} motor targets, the robot has {} motors",
                s.targets.len(),
                self.targets.len()
            )));
        }
        if s.params.len() != self.params.len() {
            return Err(SimError::Snapshot(format!(
                "{} gait parameters, the robot takes {}",
                s.params.len(),
                self.params.len()
            )));
        }
        if (s.history.rows(), s.history.frame_cols())
            != (self.history.rows(), self.history.frame_cols())
        {
            return Err(SimError::Snapshot(format!(
                "pose history of {} legs x {} values per frame, the robot has {} x {}",
                s.history.rows(),
                s.history.frame_cols(),
                self.history.rows(),
                self.history.frame_cols()
            )));
        }
        if physics {
            self.data
                .set_state(&s.physics, spec)
                .map_err(|e| SimError::Snapshot(e.to_string()))?;
        }
        // SAFETY: plain integers in mjData's warning statistics; they only feed fault detection.
        unsafe {
            for w in self.data.ffi_mut().warning.iter_mut() {
                w.number = 0;
                w.lastinfo = 0;
            }
        }
        self.history = s.history.clone();
        self.sensor = s.sensor.clone();
        self.targets.clone_from(&s.targets);
        self.params.clone_from(&s.params);
        self.clock_s = s.clock_s;
        self.trials = s.trials;
        self.faults = s.faults;
        self.tip_resets = s.tip_resets;
        self.sensor_rng = s.sensor_rng.clone();
        self.condition_rng = s.condition_rng.clone();
        self.delayed = s.delayed.clone();
        self.handover = s.handover.clone();
        // A snapshot of a build before latency existed has no readings: as at the start.
        if self.cfg.latency_steps > 0 && self.delayed.is_empty() {
            self.fill_delay();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PoseHistory;

    /// Wild gait parameters that hit both clamps often: big amplitudes, offsets far outside the
    /// limits, a different set every cycle.
    struct Wild(u64);
    impl Controller for Wild {
        fn gait_params(&mut self, _h: &PoseHistory, out: &mut [f64]) {
            for (k, o) in out.iter_mut().enumerate() {
                // A tiny deterministic LCG; the values only need to be varied.
                self.0 = self
                    .0
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
                *o = match k % 3 {
                    0 => 6.0 * u - 3.0,
                    1 => 2.0 * u,
                    _ => 6.0 * u - 3.0,
                };
            }
        }
    }

    #[test]
    fn every_commanded_angle_respects_the_joint_limits_and_the_rate_limit() {
        let cfg = SimConfig {
            trial_steps: 300,
            ..SimConfig::default()
        };
        let mut sim = Simulator::new(&cfg).unwrap();
        let rate = 5f64.to_radians();
        let limits =
            [[-15.0f64, 15.0], [40.0, 80.0], [-150.0, -105.0]].map(|l| l.map(f64::to_radians));
        let mut total = (0, 0);
        for ctrl in [
            &mut Wild(1) as &mut dyn Controller,
            &mut crate::tripod_gait(),
        ] {
            let mut probe = Vec::new();
            let r = sim.run_trial_probed(ctrl, &mut probe);
            assert_eq!(r.fault, None);
            // 300 steps, 1 read step per 98-step cycle: 4 cycles started, 4 read steps.
            assert_eq!(probe.len(), 296);
            for p in &probe {
                for i in 0..18 {
                    let [lo, hi] = limits[i % 3];
                    let (c, m) = (p.commanded[i], p.measured[i]);
                    assert!(lo <= c && c <= hi, "motor {i}: {c} outside [{lo}, {hi}]");
                    // The rate limit holds unless the measured angle is itself outside the
                    // limits (the limit clamp comes last, as in the release).
                    let outside = (lo - m).max(m - hi).max(0.0);
                    assert!(
                        (c - m).abs() <= rate.max(outside) + 1e-12,
                        "motor {i}: {m} -> {c}"
                    );
                }
            }
            total.0 += r.rate_clamps;
            total.1 += r.limit_clamps;
        }
        // The wild controller must exercise both clamps, or this test shows nothing.
        assert!(total.0 > 1000 && total.1 > 1000, "{total:?}");
    }

    #[test]
    fn frames_come_once_per_cycle_differenced_over_the_time_between_them() {
        let cfg = SimConfig {
            history_frames: 8,
            ..SimConfig::default()
        };
        let mut sim = Simulator::new(&cfg).unwrap();
        struct Count(usize);
        impl Controller for Count {
            fn gait_params(&mut self, h: &PoseHistory, out: &mut [f64]) {
                self.0 += 1;
                // The newest frame is the current pose: the RP femur within its control range.
                assert!((0.5..1.5).contains(&h.get(0, 3)), "{}", h.get(0, 3));
                out.copy_from_slice(&crate::tripod_gait().0);
            }
        }
        let mut c = Count(0);
        sim.run_trial(&mut c);
        // 470 = 4·98 + 78: five cycles, five frames.
        assert_eq!(c.0, 5);
        sim.run_trial(&mut c);
        assert_eq!(c.0, 10);
        // Slot k holds frame 10 − k. Frame 6 (the first of trial 2) came 78 control steps after
        // frame 5; frame 7 came 98 steps after frame 6.
        let h = sim.history();
        for leg in 0..6 {
            for j in 0..3 {
                let pos = |slot: usize| h.get(leg, 9 * slot + 3 * j);
                let vel = |slot: usize| h.get(leg, 9 * slot + 3 * j + 1);
                let acc = |slot: usize| h.get(leg, 9 * slot + 3 * j + 2);
                let (dt78, dt98) = (78.0 * 0.032, 98.0 * 0.032);
                assert!((vel(4) - (pos(4) - pos(5)) / dt78).abs() < 1e-12);
                assert!((vel(3) - (pos(3) - pos(4)) / dt98).abs() < 1e-12);
                assert!((acc(3) - (vel(3) - vel(4)) / dt98).abs() < 1e-12);
            }
        }
    }
}
