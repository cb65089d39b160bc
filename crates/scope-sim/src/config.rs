//! The configuration of the simulated world and of the control loop ([`SimConfig`]).

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::{SimError, Terrain};

/// How a trial starts.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum TrialMode {
    /// The paper's protocol: the robot is placed once and never reset; each trial starts where the
    /// last one left the robot (re-centred only beyond [`SimConfig::recentre_distance_m`]).
    #[default]
    Continuous,
    /// Each trial starts as a fresh simulator's first trial would: from the model's keyframe at
    /// simulation time 0, with an empty pose history and a sensor that has seen no frame, so the
    /// same controller gives the same trial every time (independent, repeatable trials; only
    /// the sensor-noise stream, if `sensor_noise_rad > 0`, goes on from trial to trial).
    Reset,
}

/// When the position servo computes its velocity command `V = clamp(P·(target − angle), ±v_max)`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ServoUpdate {
    /// Once per control step, from the angle measured at its start, held through the step's
    /// physics substeps: what Webots does (its servo runs once per basic time step, and the
    /// paper's world has one physics step per 32 ms control step).
    #[default]
    ControlStep,
    /// Before every physics substep, from the angle at that substep (the 16 ms physics of the
    /// first reproduction: two servo updates per control step).
    Substep,
}

/// How the motors' torque limits (the actuators' `forcerange` in the MJCF) are enforced.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TorqueLimit {
    /// On the velocity command: `V` is clamped to `q̇ ± τ_max / kv` (q̇ the joint velocity when
    /// the command is computed) and MuJoCo's own force clamp is switched off, so the servo force
    /// `kv·(V − q̇')` stays within `τ_max` for a joint that does not speed up during the step, and
    /// every actuator stays inside MuJoCo's implicit velocity update. A clamped actuator force
    /// is explicit in MuJoCo (its velocity derivative is zero), and at a 32 ms step a stiff
    /// servo whose force toggles between its limits oscillates and blows up.
    #[default]
    Command,
    /// MuJoCo's actuator force clamp (`forcelimited`): exact, but explicit once saturated
    /// (the first reproduction's physics).
    Force,
}

/// How the left legs' coxa angles are read and commanded (docs/physics.md, "The release's
/// conventions").
///
/// The built-in Mantis mirrors the left coxa hinges (axis −z), so a positive coxa angle swings
/// every leg forward. The authors' Webots model turns every coxa about the body's +z, on both
/// sides (`mantis_robot.txt`: LAC starts at −0.6, LPC at +0.6), so on the left a positive
/// angle swings the leg backward. The physics is the same either way; what differs is the sign
/// of the three left coxa readings (angle, velocity, acceleration in the pose history) and of
/// their commands: `q_release = s·q_model` with `s = sign(axis_z)` of each leg's first joint.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum CoxaSign {
    /// The model's own joint axes (the built-in Mantis: mirrored left coxae).
    #[default]
    Mirrored,
    /// Every leg's first joint (the coxa) read and commanded about the torso's +z axis, as the
    /// release's Webots model has it.
    Release,
}

/// How the pose history X is laid out from the frames taken once per control cycle.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum HistoryLayout {
    /// The paper's X = [f_t, f_t−1, …, f_t−(n−1)] (n = `history_frames`).
    #[default]
    Fifty,
    /// The release's `SCOPE.py` (`construct_input`, lines 27–31): X = [f_t, f_t, f_t−1, …,
    /// f_t−(n−2)]: the newest frame twice, the oldest of the n dropped.
    Release,
}

/// What one evaluation measures in continuous mode.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Window {
    /// Each trial is `trial_steps` control steps from its own start, which begins a new control
    /// cycle, and its genome makes every decision in it.
    #[default]
    Trial,
    /// The release's hand-over (`mantis.py` lines 52–77, `SimulationControl.py` 97–103 and
    /// 124–130, `supervisor.py`'s `fitness_func`): the control cycle never restarts; the first
    /// evaluation spans `trial_steps`, every later one the whole cycles that cover
    /// `trial_steps` (470 → 490 steps, five cycles), measured from where the previous
    /// measurement was taken; the first decision inside a window is still the predecessor's
    /// (the robot reads the supervisor's end-of-trial message at that cycle boundary, and the
    /// new genome only at the next), so with the defaults the first 119 of the 490 steps are
    /// driven by the predecessor. Continuous mode only.
    Handover,
}

/// Everything about the simulated world and the control loop (reference sheet §2-§4, §7).
///
/// Defaults reproduce the paper's protocol; the preset files mirror them.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// The robot: the name of a built-in model ([`crate::BUILTIN_MODELS`]: `mantis`,
    /// `mantis-16ms`, `quadruped`) or the path of an MJCF file. `None` = the built-in Mantis
    /// (`assets/mantis.xml`, embedded in the binary). A user's model must follow the naming
    /// conventions documented in that file.
    pub model: Option<PathBuf>,
    /// The physics substep in seconds; must divide `control_dt_s` (within 1e-6 relative).
    /// Default 0.016 s = two substeps per control step: the fastest step that passes
    /// `scope physics-check` against a 2 ms step (one 32 ms step, the paper's Webots world,
    /// stalls slow moves under load; docs/physics.md).
    pub physics_dt_s: f64,
    /// One control step (Webots' basicTimeStep): 0.032 s.
    pub control_dt_s: f64,
    /// Control steps per cycle during which the motors hold their targets before the frame is
    /// taken and the policy runs: 1.
    pub read_steps: usize,
    /// Control steps per cycle of sine tracking after the read: 97.
    pub track_steps: usize,
    /// Control steps per trial (one fitness evaluation): 470 (about 15 s).
    pub trial_steps: usize,
    /// The CPG frequency F in Hz, the same for every motor: 0.5.
    pub frequency_hz: f64,
    /// The rate limit: each step the target is clamped to the measured angle ± this many degrees: 5.
    pub rate_limit_deg: f64,
    /// Linear slicing: the move to a new target is split into this many equal parts within the
    /// control step (at most the number of physics substeps): 1.
    pub slices: usize,
    /// Frames in the pose history (the paper: 50, i.e. a 6 × 450 matrix).
    pub history_frames: usize,
    /// Continuous (the paper's) or reset trials.
    pub mode: TrialMode,
    /// The body counts as tipped over when the z-component of its up axis falls below this
    /// (cos of the tilt angle; 0.5 = 60° of tilt).
    pub tip_threshold: f64,
    /// The control limits every commanded target is clamped into, in degrees `[min, max]`, per
    /// joint role (e.g. `coxa = [-15, 15]`). Roles not listed take the model's own
    /// (`scope_limits_<role>` numerics, else the joint's range): for the built-in Mantis the
    /// study's coxa [−15°, 15°], femur [40°, 80°], tibia [−150°, −105°] (reference sheet §3).
    /// A role the robot does not have is an error.
    pub joint_limits_deg: BTreeMap<String, [f64; 2]>,
    /// The servo's P gain in 1/s: the commanded joint velocity is P·(target − angle): 10 (Webots).
    pub servo_p: f64,
    /// The servo's velocity limit in rad/s: 10 (Webots' default max velocity).
    pub max_velocity_rad_s: f64,
    /// When the servo computes its velocity command (once per control step, as Webots does).
    pub servo_update: ServoUpdate,
    /// How the torque limits are enforced.
    pub torque_limit: TorqueLimit,
    /// Overrides the velocity gain kv (N·m·s/rad) of every actuator, keeping its torque limit:
    /// the servo's stiffness (a Webots/ODE motor constraint is stiff up to its max torque; see
    /// `docs/physics.md` for the value chosen). Default: the model's own.
    pub servo_kv: Option<f64>,
    /// Overrides the Coulomb friction coefficient of every geom of the model (default: the
    /// model's own, 12 for the built-in Mantis, as in the Webots world).
    pub friction: Option<f64>,
    /// Overrides the velocity gain kv (N·m·s/rad) of every actuator and lifts their force limits.
    /// For experiments and for fault injection (an absurd gain must be survived as a fault).
    pub actuator_kv: Option<f64>,
    /// Sensor noise: the standard deviation (rad) of Gaussian noise added to every joint angle
    /// the pose sensor measures, so the velocities and accelerations differenced from them are
    /// noisy too. Only what the controller sees is noisy (the servo measures the true angle).
    /// Seeded per run ([`crate::Simulator::seed_sensor_noise`]); 0 (default) = none.
    pub sensor_noise_rad: f64,
    /// In continuous mode, the robot is moved back to the origin (x, y) between trials once it
    /// is farther than this: 9000 m (as the release does). Flat ground only: the other
    /// terrains move it back by whole periods ([`Terrain::recentre`]).
    pub recentre_distance_m: f64,
    /// The ground (`[sim.terrain]`, `kind = "flat" | "rough" | "slope" | "steps"` and the
    /// kind's parameters; [`Terrain`]). Default flat, the model's own ground; a flat config
    /// serialises (and hashes) as it did before terrains existed.
    #[serde(skip_serializing_if = "Terrain::is_flat")]
    pub terrain: Terrain,
    /// In continuous mode, whether a trial that starts with the robot tipped over (up axis
    /// below `tip_threshold`) starts from the keyframe instead (counted in
    /// [`crate::TrialResult::tip_reset`]). Default: the model's `scope_reset_when_tipped`
    /// numeric (1 for the quadruped, which cannot right itself), else no (the Mantis, as in the
    /// paper).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reset_when_tipped: Option<bool>,
    /// A state with any joint or body speed above this (rad/s or m/s) is a blow-up: 1000.
    pub fault_speed_limit: f64,
    /// A body higher than this above the ground (or more than 1 m below it) is a blow-up: 10 m
    /// (a Mantis cannot jump a tenth of that with its torque limits).
    pub fault_height_limit_m: f64,
    /// Pushes on the torso during every trial (`[sim.push]`, [`crate::Push`]). Default none; a
    /// config without it serialises (and hashes) as before pushes existed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub push: Option<crate::Push>,
    /// Scales the Coulomb friction of every geom (after `friction`); default none (× 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_scale: Option<f64>,
    /// Scales the torso's mass and inertia; default none (× 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_scale: Option<f64>,
    /// Scales every motor's torque limit (0.7: a weaker robot); default none (× 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_strength: Option<f64>,
    /// Damaged legs (`[[sim.damage]]`, [`Damage`]), any number, each leg at most once.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub damage: Vec<Damage>,
    /// Sensor latency: the frame the policy gets at the end of a cycle's read steps holds the
    /// joint angles measured this many control steps earlier (velocities and accelerations
    /// differenced from those delayed readings). Default 0 (none; serialised only when set).
    #[serde(skip_serializing_if = "is_zero")]
    pub latency_steps: usize,
    /// Ranges instead of values, drawn for each trial (`[sim.randomize]`,
    /// [`crate::Randomize`]); reset mode only. Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub randomize: Option<crate::Randomize>,
    /// The sign convention of the left coxae ([`CoxaSign`]): `mirrored` (default, the built-in
    /// model's) or `release` (the authors' Webots model's). Serialised only when not the default.
    #[serde(skip_serializing_if = "is_default")]
    pub coxa_sign: CoxaSign,
    /// The pose history's layout ([`HistoryLayout`]): `fifty` (default, the paper's) or
    /// `release` (the newest frame twice). Serialised only when not the default.
    #[serde(skip_serializing_if = "is_default")]
    pub history_layout: HistoryLayout,
    /// What an evaluation measures ([`Window`]): `trial` (default) or `handover` (the release's
    /// 490-step window with the predecessor's first decision). Serialised only when not the
    /// default.
    #[serde(skip_serializing_if = "is_default")]
    pub window: Window,
}

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

fn is_zero(v: &usize) -> bool {
    *v == 0
}

/// What is wrong with a damaged leg.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum DamageKind {
    /// The leg's motors give no torque: its joints are limp.
    Unpowered,
    /// The leg's joints are held at the angles they have when each trial starts, by their
    /// servos without a torque limit (as a mechanical lock would hold them); the gait's
    /// commands for them are ignored.
    Locked,
    /// The leg is gone: every body from its first joint to its foot weighs nothing (1e-9 of
    /// its mass) and none of its geoms touches anything or is drawn. Its joints are held at
    /// their trial-start angles (as `locked`), so the pose sensor reads a still leg.
    Missing,
    /// The leg's last link (the body that carries the foot) is `fraction` of its length: the
    /// foot and every geom of that body are moved to `fraction` of their distance from its
    /// joint, the geoms shortened along that direction, and the body's mass scaled by
    /// `fraction` (its inertia by `fraction`³).
    Shortened,
}

/// One damaged leg: `{ leg = "RM", kind = "unpowered" | "locked" | "missing" | "shortened" }`
/// (the leg by its name in the robot's model: the Mantis's RP, RM, RA, LP, LM, LA), with
/// `fraction` for `shortened` (default 0.5).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Damage {
    /// The leg's name.
    pub leg: String,
    /// What is wrong with it.
    pub kind: DamageKind,
    /// For `shortened`: the fraction of the last link's length left, in (0, 1]; default 0.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fraction: Option<f64>,
}

impl Damage {
    /// The fraction of the last link's length a `shortened` leg keeps (0.5 unless given).
    pub fn shortened_fraction(&self) -> f64 {
        self.fraction.unwrap_or(0.5)
    }
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            model: None,
            physics_dt_s: 0.016,
            control_dt_s: 0.032,
            read_steps: 1,
            track_steps: 97,
            trial_steps: 470,
            frequency_hz: 0.5,
            rate_limit_deg: 5.0,
            slices: 1,
            history_frames: 50,
            mode: TrialMode::Continuous,
            tip_threshold: 0.5,
            joint_limits_deg: BTreeMap::new(),
            servo_p: 10.0,
            max_velocity_rad_s: 10.0,
            servo_update: ServoUpdate::ControlStep,
            torque_limit: TorqueLimit::Command,
            servo_kv: None,
            friction: None,
            actuator_kv: None,
            sensor_noise_rad: 0.0,
            recentre_distance_m: 9000.0,
            terrain: Terrain::Flat,
            reset_when_tipped: None,
            fault_speed_limit: 1000.0,
            fault_height_limit_m: 10.0,
            push: None,
            friction_scale: None,
            mass_scale: None,
            motor_strength: None,
            damage: Vec::new(),
            latency_steps: 0,
            randomize: None,
            coxa_sign: CoxaSign::Mirrored,
            history_layout: HistoryLayout::Fifty,
            window: Window::Trial,
        }
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::config(field, v, "must be a finite number > 0"))
    }
}

impl SimConfig {
    /// Whether trials of this world can differ from one another: a random push direction, a
    /// randomised world or sensor noise. Otherwise a reset-mode trial repeats exactly.
    pub fn is_random(&self) -> bool {
        let random_push = self
            .push
            .as_ref()
            .is_some_and(|p| matches!(p.direction, crate::PushDirection::Named(_)));
        random_push || self.randomize.is_some() || self.sensor_noise_rad > 0.0
    }

    /// Physics substeps per control step: `control_dt_s / physics_dt_s`, rounded.
    pub fn substeps(&self) -> usize {
        (self.control_dt_s / self.physics_dt_s).round().max(1.0) as usize
    }

    /// The physics step actually used: `control_dt_s / substeps()` (so that the substeps add up
    /// to the control step exactly, e.g. 0.032 / 3).
    pub fn effective_physics_dt_s(&self) -> f64 {
        self.control_dt_s / self.substeps() as f64
    }

    /// Control steps per control cycle: `read_steps + track_steps` (98 ≈ 3.14 s).
    pub fn cycle_steps(&self) -> usize {
        self.read_steps + self.track_steps
    }

    /// Sets the trial mode. Reset mode also sets `window = "trial"`: a trial that starts from
    /// the keyframe has no predecessor to hand over from, so its measured window is its own.
    /// (Every tool that derives a reset-mode config, such as the robustness suites, the
    /// physics check's isolated trials, `--mode reset` or Python's environment, goes through
    /// here, so a `release` genome evaluates in reset mode instead of being refused; a config
    /// file that asks for both is still refused by `validate`.)
    pub fn set_mode(&mut self, mode: TrialMode) {
        self.mode = mode;
        if mode == TrialMode::Reset {
            self.window = Window::Trial;
        }
    }

    /// Control steps an evaluation after the first spans: `trial_steps`, or with
    /// `window = "handover"` the whole cycles that cover it, `cycle · ⌈trial_steps / cycle⌉`
    /// (490 for the defaults).
    pub fn window_steps(&self) -> usize {
        match self.window {
            Window::Trial => self.trial_steps,
            Window::Handover => self.trial_steps.div_ceil(self.cycle_steps()) * self.cycle_steps(),
        }
    }

    /// Checks every field; the error names the field, its value and the allowed range.
    pub fn validate(&self) -> Result<(), SimError> {
        for (field, v, zero_ok) in [
            ("friction_scale", self.friction_scale, false),
            ("mass_scale", self.mass_scale, false),
            ("motor_strength", self.motor_strength, true),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0)))
            {
                let what = if zero_ok { ">= 0" } else { "> 0" };
                return Err(SimError::config(
                    field,
                    v,
                    format!("must be a finite factor {what} (1 = unchanged)"),
                ));
            }
        }
        for (k, d) in self.damage.iter().enumerate() {
            match (d.kind, d.fraction) {
                (DamageKind::Shortened, Some(f)) if !(f.is_finite() && f > 0.0 && f <= 1.0) => {
                    return Err(SimError::config(
                        "damage.fraction",
                        f,
                        format!(
                            "leg {}: must be in (0, 1] (the share of the last link's length left)",
                            d.leg
                        ),
                    ));
                }
                (DamageKind::Shortened, _) | (_, None) => {}
                (kind, Some(f)) => {
                    return Err(SimError::config(
                        "damage.fraction",
                        f,
                        format!(
                            "leg {}: only a \"shortened\" leg has a fraction, not {kind:?}",
                            d.leg
                        ),
                    ));
                }
            }
            if self.damage[..k].iter().any(|e| e.leg == d.leg) {
                return Err(SimError::config(
                    "damage.leg",
                    format!("{:?}", d.leg),
                    "is damaged twice: give each leg at most once",
                ));
            }
        }
        if let Some(p) = &self.push {
            p.validate()?;
        }
        if self.latency_steps > 10_000 {
            return Err(SimError::config(
                "latency_steps",
                self.latency_steps,
                "must be in 0..=10000 control steps",
            ));
        }
        if let Some(r) = &self.randomize {
            r.validate(self)?;
        }
        if self.window == Window::Handover && self.mode != TrialMode::Continuous {
            return Err(SimError::config(
                "window",
                "\"handover\"",
                "needs mode = \"continuous\" (a reset-mode trial has no predecessor to hand over from); use window = \"trial\"",
            ));
        }
        positive("control_dt_s", self.control_dt_s)?;
        if !(self.physics_dt_s.is_finite() && self.physics_dt_s > 0.0) {
            return Err(SimError::config(
                "physics_dt_s",
                self.physics_dt_s,
                "must be > 0 and divide sim.control_dt_s (e.g. 0.016 = 2 substeps, 0.010666667 = 3)",
            ));
        }
        let ratio = self.control_dt_s / self.physics_dt_s;
        let n = ratio.round();
        if n < 1.0 || (ratio - n).abs() > 1e-6 * ratio || n > 10_000.0 {
            return Err(SimError::config(
                "physics_dt_s",
                self.physics_dt_s,
                format!(
                    "must divide sim.control_dt_s = {} into 1..10000 equal substeps (e.g. 0.016 = 2 substeps, 0.010666667 = 3)",
                    self.control_dt_s
                ),
            ));
        }
        if self.read_steps < 1 || self.read_steps > 1_000_000 {
            return Err(SimError::config(
                "read_steps",
                self.read_steps,
                "must be in 1..=1000000",
            ));
        }
        if self.track_steps > 1_000_000 {
            return Err(SimError::config(
                "track_steps",
                self.track_steps,
                "must be in 0..=1000000",
            ));
        }
        if self.trial_steps < 1 || self.trial_steps > 100_000_000 {
            return Err(SimError::config(
                "trial_steps",
                self.trial_steps,
                "must be in 1..=100000000",
            ));
        }
        if !(self.frequency_hz.is_finite() && self.frequency_hz >= 0.0) {
            return Err(SimError::config(
                "frequency_hz",
                self.frequency_hz,
                "must be a finite number >= 0",
            ));
        }
        positive("rate_limit_deg", self.rate_limit_deg)?;
        if self.slices < 1 || self.slices > self.substeps() {
            return Err(SimError::config(
                "slices",
                self.slices,
                format!(
                    "must be in 1..={} (the physics substeps per control step)",
                    self.substeps()
                ),
            ));
        }
        if self.history_frames < 1 || self.history_frames > 100_000 {
            return Err(SimError::config(
                "history_frames",
                self.history_frames,
                "must be in 1..=100000",
            ));
        }
        if !(self.tip_threshold.is_finite() && (-1.0..=1.0).contains(&self.tip_threshold)) {
            return Err(SimError::config(
                "tip_threshold",
                self.tip_threshold,
                "must be in [-1, 1]",
            ));
        }
        for (role, l) in &self.joint_limits_deg {
            if !(l[0].is_finite()
                && l[1].is_finite()
                && l[0] <= l[1]
                && l[0] >= -360.0
                && l[1] <= 360.0)
            {
                return Err(SimError::Config {
                    field: "joint_limits_deg",
                    value: format!("{role} = [{}, {}]", l[0], l[1]),
                    allowed: "must be [min, max] in degrees with -360 <= min <= max <= 360".into(),
                });
            }
        }
        positive("servo_p", self.servo_p)?;
        positive("max_velocity_rad_s", self.max_velocity_rad_s)?;
        if let Some(f) = self.friction
            && !(f.is_finite() && f >= 0.0)
        {
            return Err(SimError::config(
                "friction",
                f,
                "must be a finite number >= 0",
            ));
        }
        if let Some(kv) = self.servo_kv
            && !(kv.is_finite() && kv > 0.0)
        {
            return Err(SimError::config(
                "servo_kv",
                kv,
                "must be a finite number > 0",
            ));
        }
        if let Some(kv) = self.actuator_kv
            && !(kv.is_finite() && kv >= 0.0)
        {
            return Err(SimError::config(
                "actuator_kv",
                kv,
                "must be a finite number >= 0",
            ));
        }
        if !(self.sensor_noise_rad.is_finite() && self.sensor_noise_rad >= 0.0) {
            return Err(SimError::config(
                "sensor_noise_rad",
                self.sensor_noise_rad,
                "must be a finite number >= 0 (radians)",
            ));
        }
        positive("recentre_distance_m", self.recentre_distance_m)?;
        positive("fault_speed_limit", self.fault_speed_limit)?;
        positive("fault_height_limit_m", self.fault_height_limit_m)?;
        self.terrain.validate()?;
        if self.terrain.is_pyramid() && self.mode != TrialMode::Reset {
            return Err(SimError::config(
                "terrain.kind",
                self.terrain.name(),
                "is centred on the start and does not repeat: it needs sim.mode = \"reset\"",
            ));
        }
        if let Some(p) = &self.model
            && p.as_os_str().is_empty()
        {
            return Err(SimError::config(
                "model",
                "\"\"",
                format!(
                    "must be a built-in model ({}) or a path to an MJCF file, or absent for the built-in Mantis",
                    crate::builtin_model_names()
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_follow_the_paper() {
        let c = SimConfig::default();
        c.validate().unwrap();
        assert_eq!(c.cycle_steps(), 98);
        assert_eq!(c.substeps(), 2);
        assert!((c.trial_steps as f64 * c.control_dt_s - 15.04).abs() < 1e-12);
    }

    #[test]
    fn bad_fields_are_named() {
        let c = SimConfig {
            physics_dt_s: -1.0,
            ..SimConfig::default()
        };
        let msg = c.validate().unwrap_err().to_string();
        assert!(
            msg.starts_with("sim.physics_dt_s = -1: must be > 0 and divide sim.control_dt_s"),
            "{msg}"
        );
        let c = SimConfig {
            physics_dt_s: 0.01,
            ..SimConfig::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("sim.physics_dt_s = 0.01")
        );
        let c = SimConfig {
            physics_dt_s: 0.032 / 3.0,
            ..SimConfig::default()
        };
        c.validate().unwrap();
        assert_eq!(c.substeps(), 3);
        let c = SimConfig {
            slices: 3,
            ..SimConfig::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("sim.slices = 3: must be in 1..=2")
        );
        let c = SimConfig {
            tip_threshold: 2.0,
            ..SimConfig::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("sim.tip_threshold = 2")
        );
    }

    #[test]
    fn reset_mode_takes_the_trials_own_window_and_continuous_keeps_it() {
        let mut c = SimConfig {
            window: Window::Handover,
            ..SimConfig::default()
        };
        assert_eq!(c.window_steps(), 490);
        c.set_mode(TrialMode::Continuous);
        assert_eq!(c.window, Window::Handover);
        c.set_mode(TrialMode::Reset);
        assert_eq!((c.mode, c.window), (TrialMode::Reset, Window::Trial));
        assert!(c.validate().is_ok());
        assert_eq!(c.window_steps(), c.trial_steps);
        // Asked for both at once (a file, not set_mode), it is refused.
        c.window = Window::Handover;
        assert!(c.validate().unwrap_err().to_string().contains("window"));
    }

    #[test]
    fn serde_rejects_unknown_fields_and_fills_defaults() {
        let c: SimConfig =
            serde_json::from_str(r#"{"mode":"reset","physics_dt_s":0.008}"#).unwrap();
        assert_eq!(c.mode, TrialMode::Reset);
        assert_eq!(c.physics_dt_s, 0.008);
        assert_eq!(c.trial_steps, 470);
        assert!(serde_json::from_str::<SimConfig>(r#"{"phyics_dt_s":0.008}"#).is_err());
    }
}
