//! Loading a legged robot's MJCF and finding its legs, joints, actuators and feet by the naming
//! convention ([`RobotLayout`]).
//!
//! # The naming convention
//! - **Root**: a body named `torso` whose first joint is a free joint; its position is the
//!   robot's position.
//! - **Legs**: each leg has a foot geom named `<LEG>_foot`; the legs are taken in the order
//!   their foot geoms appear in the model (the Mantis: RP RM RA LP LM LA).
//! - **Joints**: the hinge joints on the kinematic path from the torso to a foot's body, root to
//!   tip, each named `<LEG>_<role>` (the Mantis: `coxa`, `femur`, `tibia`). Every leg has the same
//!   roles in the same order, at least one.
//! - **Motors**: each joint is driven by exactly one velocity (or position) actuator, of any
//!   name. Motor `i` is joint `i % J` of leg `i / J` (J joints per leg).
//! - **Control limits** (every commanded target is clamped into them): per role, from
//!   `sim.joint_limits_deg`, else from the model's `<custom><numeric name="scope_limits_<role>"
//!   data="MIN MAX"/>` (degrees), else the joint's `range`.
//! - **Reference gaits** (optional): `<numeric name="scope_gait_<name>" data="…"/>`, the 3
//!   gait parameters (phase, amplitude, offset) of every motor; the first one is the model's
//!   reference gait (`scope physics-check`).
//! - **Initial pose**: the first keyframe.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;

use mujoco_rs::mujoco_c::{_mjtGeomBase as mjtGeom, _mjtObjBase as mjtObj, mjtJoint, mjtTrn};
use mujoco_rs::prelude::MjModel;
use mujoco_rs::wrappers::mj_auxiliary::MjVfs;

use crate::config::DamageKind;
use crate::{ConstantGait, SimConfig, SimError, TorqueLimit};

/// The built-in Mantis model (`assets/mantis.xml`), embedded so that the binary runs anywhere.
pub const BUILTIN_MODEL_XML: &str = include_str!("../../../assets/mantis.xml");

/// The robot models compiled into the binary, by the name `sim.model` (and `--model`) accepts:
/// `mantis` (the default, `assets/mantis.xml`), `mantis-16ms` (the first reproduction's
/// model, `assets/mantis-16ms.xml`, for `presets/physics-16ms.toml`) and `quadruped` (a
/// 36 kg four-legged robot written for this project, `assets/quadruped.xml`,
/// `docs/quadruped-design.md`). Any other value of `sim.model` is a path to an MJCF file
/// (write `./mantis` for a file of that name).
pub const BUILTIN_MODELS: [(&str, &str); 3] = [
    ("mantis", BUILTIN_MODEL_XML),
    (
        "mantis-16ms",
        include_str!("../../../assets/mantis-16ms.xml"),
    ),
    ("quadruped", include_str!("../../../assets/quadruped.xml")),
];

/// The names of the built-in models, comma-separated (for error messages).
pub fn builtin_model_names() -> String {
    BUILTIN_MODELS
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The XML of the built-in model called `name`, if there is one.
pub fn builtin_model(name: &str) -> Option<&'static str> {
    BUILTIN_MODELS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, xml)| *xml)
}

/// The name of the root body whose position is the robot's position.
pub const TORSO_BODY: &str = "torso";

/// A robot's legs and joints as the naming convention finds them: everything the control loop,
/// the pose history and the policies need to know about the robot's shape.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotLayout {
    /// The model (a built-in name or the file's path).
    pub model: String,
    /// Leg names, in model order (rows of the pose history).
    pub legs: Vec<String>,
    /// The joint roles of every leg, root to tip (e.g. `coxa`, `femur`, `tibia`).
    pub roles: Vec<String>,
    /// The actuator driving each motor, motor order (leg, then role).
    pub actuators: Vec<String>,
    /// Each motor's control limits in radians, `[min, max]`.
    pub limits_rad: Vec<[f64; 2]>,
    /// The model's reference gaits (`scope_gait_<name>`), in model order.
    pub gaits: Vec<(String, Vec<f64>)>,
    /// Half sizes of the torso's first box geom (for drawing), if it has one.
    pub torso_half_size: Option<[f64; 3]>,
    /// Radius of the first leg's foot (for drawing).
    pub foot_radius_m: f64,
    /// The model's `scope_reset_when_tipped` numeric (non-zero: a continuous-mode trial that
    /// starts tipped over starts from the keyframe; [`SimConfig::reset_when_tipped`]).
    pub reset_when_tipped: bool,
    /// Each motor's reading sign `s` ([`crate::CoxaSign`]): the controller reads `s·q` and
    /// commands `s·target` of the model's joint angle `q` (all 1 but, with `coxa_sign =
    /// "release"`, the coxae whose hinge turns about the torso's −z: the Mantis's left ones).
    /// The limits, the keyframe angles and the reference gaits above are in the controller's
    /// convention.
    pub joint_sign: Vec<f64>,
}

impl RobotLayout {
    /// Loads the model of `cfg` and finds its layout (what [`crate::Simulator::new`] does,
    /// without making the simulation data). Built-in models are loaded once per process.
    pub fn load(cfg: &SimConfig) -> Result<RobotLayout, SimError> {
        static CACHE: Mutex<BTreeMap<String, RobotLayout>> = Mutex::new(BTreeMap::new());
        let builtin = cfg
            .model
            .as_deref()
            .and_then(Path::to_str)
            .and_then(builtin_model)
            .is_some()
            || cfg.model.is_none();
        // The limits come from the config too, so the cache key has both.
        let key = format!(
            "{:?}|{:?}|{:?}",
            cfg.model, cfg.joint_limits_deg, cfg.coxa_sign
        );
        if builtin
            && let Ok(c) = CACHE.lock()
            && let Some(l) = c.get(&key)
        {
            return Ok(l.clone());
        }
        let (_, lay) = load(cfg)?;
        if builtin && let Ok(mut c) = CACHE.lock() {
            c.insert(key, lay.robot.clone());
        }
        Ok(lay.robot)
    }

    /// Motors (actuated joints): legs × joints per leg.
    pub fn motors(&self) -> usize {
        self.legs.len() * self.roles.len()
    }

    /// Joints per leg.
    pub fn joints_per_leg(&self) -> usize {
        self.roles.len()
    }

    /// Values per leg in a pose frame: angle, velocity, acceleration of each joint.
    pub fn frame_cols(&self) -> usize {
        3 * self.roles.len()
    }

    /// Gait parameters a controller emits: phase, amplitude, offset of each motor.
    pub fn gait_params(&self) -> usize {
        3 * self.motors()
    }

    /// The MJCF name of motor `i`'s joint, `<LEG>_<role>` (e.g. `RP_coxa` for motor 0 of the
    /// Mantis).
    pub fn joint_name(&self, i: usize) -> String {
        let j = self.roles.len();
        format!("{}_{}", self.legs[i / j], self.roles[i % j])
    }

    /// The reference gait called `name`, if the model defines it.
    pub fn gait(&self, name: &str) -> Option<&[f64]> {
        self.gaits
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, p)| p.as_slice())
    }

    /// The stand gait: every joint held at the middle of its control range.
    pub fn stand_gait(&self) -> ConstantGait {
        let mid: Vec<f64> = self
            .limits_rad
            .iter()
            .map(|[lo, hi]| 0.5 * (lo + hi))
            .collect();
        ConstantGait::hold(&mid)
    }

    /// The gait called `name`: `stand` ([`RobotLayout::stand_gait`]) or one of the model's
    /// reference gaits; the error lists what the robot has.
    pub fn named_gait(&self, name: &str) -> Result<ConstantGait, String> {
        if name == "stand" {
            return Ok(self.stand_gait());
        }
        self.gait(name)
            .map(|p| ConstantGait(p.to_vec()))
            .ok_or_else(|| {
                let mut names: Vec<&str> = vec!["stand"];
                names.extend(self.gaits.iter().map(|(n, _)| n.as_str()));
                format!(
                    "--gait {name}: the robot {} has the gaits {}",
                    self.model,
                    names.join(", ")
                )
            })
    }

    /// The model's reference gait (its first `scope_gait_*`), if it has one.
    pub fn reference_gait(&self) -> Option<(&str, ConstantGait)> {
        self.gaits
            .first()
            .map(|(n, p)| (n.as_str(), ConstantGait(p.clone())))
    }
}

/// Where things live inside MuJoCo's arrays, per motor and per leg.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    pub robot: RobotLayout,
    pub qpos_adr: Vec<usize>,
    pub dof_adr: Vec<usize>,
    pub joint_id: Vec<usize>,
    pub actuator_id: Vec<usize>,
    pub foot_geom: Vec<usize>,
    pub root_qpos: usize,
    pub root_dof: usize,
    /// The torso's body id (pushes act on it).
    pub torso_body: usize,
    /// Per motor: held at its trial-start angle (`sim.damage`, `locked`).
    pub locked: Vec<bool>,
    /// Per motor: the reading sign ([`RobotLayout::joint_sign`]), applied where angles and
    /// velocities are read and where commands are written, so the physics never sees it.
    pub sign: Vec<f64>,
    /// The keyframe's joint angles, motor order.
    pub key_angles: Vec<f64>,
    /// The actuators are position servos (`biasprm[1] != 0`): ctrl is a target angle.
    pub position_servo: bool,
    /// Each motor's servo gain kv (N·m·s/rad) after the config's overrides.
    pub kv: Vec<f64>,
    /// Each motor's torque limit (N·m): the larger magnitude of its `forcerange`, or infinity
    /// when the actuator is not force-limited.
    pub torque_max: Vec<f64>,
    /// Rough ground's contact planes: (mocap id, what it follows), one per foot, then the
    /// torso (`crate::terrain` module docs). Empty on other ground.
    pub contact_planes: Vec<(usize, PlaneAnchor)>,
}

/// What a rough-ground contact plane is placed under.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum PlaneAnchor {
    /// A foot geom (its centre).
    Geom(usize),
    /// A body (the torso's origin).
    Body(usize),
}

fn describe(path: Option<&Path>) -> String {
    match path {
        Some(p) => match p.to_str().and_then(builtin_model) {
            Some(_) => format!("built-in {}", p.display()),
            None => p.display().to_string(),
        },
        None => "built-in mantis".to_string(),
    }
}

/// MuJoCo's messages can span lines; the user gets one.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Loads the model of `cfg` (or the built-in one), applies the config's overrides (timestep,
/// friction, actuator gain) and checks the naming convention.
pub(crate) fn load(cfg: &SimConfig) -> Result<(Box<MjModel>, Layout), SimError> {
    let path = cfg.model.as_deref();
    let what = describe(path);
    let builtin = path.and_then(|p| p.to_str()).and_then(builtin_model);
    let load_err = |reason: String| SimError::ModelLoad {
        path: what.clone(),
        reason,
    };
    let terrain_err = |reason: String| SimError::ModelConvention {
        path: what.clone(),
        reason: format!("sim.terrain = {}: {reason}", cfg.terrain.name()),
    };
    let flat = cfg.terrain.is_flat();
    let model = match (path, builtin) {
        (None, _) | (Some(_), Some(_)) => {
            let xml = builtin.unwrap_or(BUILTIN_MODEL_XML);
            if flat {
                MjModel::from_xml_string(xml)
            } else {
                MjModel::from_xml_string(&cfg.terrain.edit_xml(xml).map_err(terrain_err)?)
            }
        }
        (Some(p), None) => {
            if p.as_os_str().as_encoded_bytes().contains(&0) {
                return Err(load_err("the path contains a NUL byte".into()));
            }
            if !p.is_file() {
                // A typo of a built-in name lands here too: say which names there are.
                return Err(load_err(format!(
                    "no such file, nor a built-in model ({})",
                    builtin_model_names()
                )));
            }
            if flat {
                MjModel::from_xml(p)
            } else {
                // The edited model goes into a virtual file under the file's own path, so that
                // its includes, meshes and textures still resolve from the file's folder.
                let xml = std::fs::read_to_string(p).map_err(|e| load_err(e.to_string()))?;
                let edited = cfg.terrain.edit_xml(&xml).map_err(terrain_err)?;
                let mut vfs = MjVfs::new();
                vfs.add_from_buffer(p, edited.as_bytes())
                    .map_err(|e| load_err(e.to_string()))?;
                MjModel::from_xml_vfs(p, &vfs)
            }
        }
    }
    .map_err(|e| load_err(one_line(&e.to_string())))?;
    let mut model = Box::new(model);
    let model_name = path.map_or("mantis".to_string(), |p| p.display().to_string());
    let mut layout =
        find_layout(&model, model_name).map_err(|reason| SimError::ModelConvention {
            path: what.clone(),
            reason,
        })?;
    layout.sign = joint_signs(&model, &layout, cfg)?;
    layout.robot.joint_sign = layout.sign.clone();
    for (k, s) in layout.key_angles.iter_mut().zip(&layout.sign) {
        *k *= s;
    }
    for (_, p) in layout.robot.gaits.iter_mut() {
        // −(o + a·sin(·)) = (−o) + (−a)·sin(·): the same physical gait in the new convention.
        for (i, s) in layout.sign.iter().enumerate() {
            p[3 * i + 1] *= s;
            p[3 * i + 2] *= s;
        }
    }
    layout.robot.limits_rad = control_limits(&model, &layout, cfg)?;
    for d in &cfg.damage {
        if !layout.robot.legs.contains(&d.leg) {
            return Err(SimError::config(
                "damage.leg",
                format!("{:?}", d.leg),
                format!(
                    "the robot {} has legs {}",
                    layout.robot.model,
                    layout.robot.legs.join(", ")
                ),
            ));
        }
    }
    apply_overrides(&mut model, &mut layout, cfg);
    if matches!(
        cfg.terrain,
        crate::Terrain::Rough {
            contact: crate::terrain::RoughContact::Planes,
            ..
        }
    ) {
        layout.contact_planes = contact_planes(&mut model, &layout).map_err(terrain_err)?;
    }
    if let Some((n, data)) = cfg.terrain.hfield_data() {
        write_hfield(&mut model, n, &data).map_err(terrain_err)?;
    }
    Ok((model, layout))
}

/// Wires rough ground's mocap planes: plane `i` collides only with leg `i`'s foot, the last
/// with the torso's touching geoms (a contact bit of their own, from bit 30 down).
fn contact_planes(model: &mut MjModel, lay: &Layout) -> Result<Vec<(usize, PlaneAnchor)>, String> {
    let legs = lay.foot_geom.len();
    if legs > 28 {
        return Err(format!(
            "rough ground contact planes support at most 28 legs, the robot has {legs}"
        ));
    }
    let mut out = Vec::with_capacity(legs + 1);
    for i in 0..=legs {
        let name = format!("{}{i}", crate::terrain::CONTACT_PLANE_BODY);
        let b = model
            .name_to_id(mjtObj::mjOBJ_BODY, &name)
            .ok_or_else(|| format!("{name} is missing: the model has {legs} feet named <LEG>_foot and the terrain found another number"))?;
        out.push((
            b,
            if i < legs {
                PlaneAnchor::Geom(lay.foot_geom[i])
            } else {
                PlaneAnchor::Body(lay.torso_body)
            },
        ));
    }
    // SAFETY: ids within the model's counts; plain integers written before any mjData exists.
    unsafe {
        let m = model.ffi_mut();
        let mut planes = Vec::with_capacity(out.len());
        for (i, (b, anchor)) in out.iter().enumerate() {
            let bit = 1i32 << (30 - i);
            let g = *m.body_geomadr.add(*b) as usize;
            *m.geom_conaffinity.add(g) = bit;
            *m.geom_contype.add(g) = 0;
            match *anchor {
                PlaneAnchor::Geom(f) => *m.geom_contype.add(f) |= bit,
                PlaneAnchor::Body(t) => {
                    for k in 0..m.ngeom as usize {
                        if *m.geom_bodyid.add(k) as usize == t && *m.geom_contype.add(k) != 0 {
                            *m.geom_contype.add(k) |= bit;
                        }
                    }
                }
            }
            let mocap = *m.body_mocapid.add(*b);
            if mocap < 0 {
                return Err(format!(
                    "{} is not a mocap body",
                    crate::terrain::CONTACT_PLANE_BODY
                ));
            }
            planes.push((mocap as usize, *anchor));
        }
        // The broad phase filters body pairs by the union of their geoms' bits, compiled
        // before these edits: recompute it.
        for b in 0..m.nbody as usize {
            let (mut t, mut a) = (0, 0);
            for k in 0..m.ngeom as usize {
                if *m.geom_bodyid.add(k) as usize == b {
                    t |= *m.geom_contype.add(k);
                    a |= *m.geom_conaffinity.add(k);
                }
            }
            *m.body_contype.add(b) = t;
            *m.body_conaffinity.add(b) = a;
        }
        Ok(planes)
    }
}

/// The `scope_<kind>_<name>` numerics of the model: `(name, data)` in model order.
fn numerics(m: &MjModel, kind: &str) -> Vec<(String, Vec<f64>)> {
    let f = m.ffi();
    let prefix = format!("scope_{kind}_");
    let (adr, size, data) = (m.numeric_adr(), m.numeric_size(), m.numeric_data());
    (0..f.nnumeric as usize)
        .filter_map(|i| {
            let name = m.id_to_name(mjtObj::mjOBJ_NUMERIC, i)?;
            let rest = name.strip_prefix(&prefix)?;
            let (a, n) = (adr[i] as usize, size[i] as usize);
            Some((rest.to_string(), data[a..a + n].to_vec()))
        })
        .collect()
}

/// Each motor's control limits (radians): the config's per-role table, else the model's
/// `scope_limits_<role>` numerics (degrees), else the joint's range.
fn control_limits(m: &MjModel, lay: &Layout, cfg: &SimConfig) -> Result<Vec<[f64; 2]>, SimError> {
    let roles = &lay.robot.roles;
    for role in cfg.joint_limits_deg.keys() {
        if !roles.contains(role) {
            return Err(SimError::Config {
                field: "joint_limits_deg",
                value: role.clone(),
                allowed: format!(
                    "names a joint role the robot does not have (its roles: {})",
                    roles.join(", ")
                ),
            });
        }
    }
    let from_model: BTreeMap<String, Vec<f64>> = numerics(m, "limits").into_iter().collect();
    let mut per_role = Vec::with_capacity(roles.len());
    for (j, role) in roles.iter().enumerate() {
        let lim = if let Some(d) = cfg.joint_limits_deg.get(role) {
            [d[0].to_radians(), d[1].to_radians()]
        } else if let Some(d) = from_model.get(role) {
            if d.len() != 2 || d[0].partial_cmp(&d[1]).is_none_or(|o| o.is_gt()) {
                return Err(SimError::ModelConvention {
                    path: lay.robot.model.clone(),
                    reason: format!(
                        "scope_limits_{role} must hold two numbers MIN MAX in degrees, MIN <= MAX (it holds {d:?})"
                    ),
                });
            }
            [d[0].to_radians(), d[1].to_radians()]
        } else {
            let jid = lay.joint_id[j];
            if !m.jnt_limited()[jid] {
                return Err(SimError::ModelConvention {
                    path: lay.robot.model.clone(),
                    reason: format!(
                        "joint role {role} has no control limits: give sim.joint_limits_deg.{role}, a <numeric name=\"scope_limits_{role}\" data=\"MIN MAX\"/> (degrees) or a joint range"
                    ),
                });
            }
            let r = m.jnt_range()[jid];
            per_role.push((true, [r[0], r[1]]));
            continue;
        };
        per_role.push((false, lim));
    }
    // Limits given in degrees are the controller's (the release's MOTOR_LIMITS_DEG); a joint
    // range is the model's, so a negated joint reads it mirrored.
    Ok((0..lay.robot.motors())
        .map(|i| match per_role[i % roles.len()] {
            (true, [lo, hi]) if lay.sign[i] < 0.0 => [-hi, -lo],
            (_, lim) => lim,
        })
        .collect())
}

/// Each motor's reading sign for `cfg.coxa_sign`: 1 everywhere for `mirrored`; for `release`,
/// −1 on every leg's first joint whose hinge axis, taken through the bodies' rest orientations
/// into the torso's frame, points down (so that it reads about the torso's +z).
fn joint_signs(m: &MjModel, lay: &Layout, cfg: &SimConfig) -> Result<Vec<f64>, SimError> {
    let motors = lay.robot.motors();
    let mut sign = vec![1.0; motors];
    if cfg.coxa_sign == crate::CoxaSign::Mirrored {
        return Ok(sign);
    }
    // Motors are leg-major: a leg's first joint is motor `leg · per_leg`.
    let per_leg = lay.robot.roles.len().max(1);
    let torso = lay.torso_body;
    for leg in 0..lay.robot.legs.len() {
        let jid = lay.joint_id[leg * per_leg];
        let mut v = m.jnt_axis()[jid];
        let mut b = m.jnt_bodyid()[jid] as usize;
        while b != torso && b != 0 {
            v = rotate(m.body_quat()[b], v);
            b = m.body_parentid()[b] as usize;
        }
        let norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let z = v[2] / norm;
        // Not "more than 0.99" (NaN included: a degenerate axis is refused too).
        if z.abs().partial_cmp(&0.99) != Some(std::cmp::Ordering::Greater) {
            return Err(SimError::config(
                "coxa_sign",
                "\"release\"",
                format!(
                    "turns each leg's first joint about the torso's vertical, but {} turns about ({:.3}, {:.3}, {:.3}) in the torso's frame; use coxa_sign = \"mirrored\"",
                    lay.robot.joint_name(leg * per_leg),
                    v[0] / norm,
                    v[1] / norm,
                    z
                ),
            ));
        }
        if z < 0.0 {
            sign[leg * per_leg] = -1.0;
        }
    }
    Ok(sign)
}

/// `q v q*` for a unit quaternion `q = (w, x, y, z)`: `v + 2w(u×v) + 2u×(u×v)`, `u = (x, y, z)`.
fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let (w, u) = (q[0], [q[1], q[2], q[3]]);
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let c1 = cross(u, v);
    let c2 = cross(u, c1);
    [
        v[0] + 2.0 * (w * c1[0] + c2[0]),
        v[1] + 2.0 * (w * c1[1] + c2[1]),
        v[2] + 2.0 * (w * c1[2] + c2[2]),
    ]
}

/// The hinge joints on the path from the torso to `body`, root to tip.
fn chain_joints(m: &MjModel, torso: usize, body: usize) -> Result<Vec<usize>, String> {
    let parents = m.body_parentid();
    let (jntadr, jntnum) = (m.body_jntadr(), m.body_jntnum());
    let mut path = Vec::new();
    let mut b = body;
    while b != torso {
        if b == 0 {
            return Err("is not attached to the body \"torso\"".into());
        }
        path.push(b);
        b = parents[b] as usize;
    }
    let mut joints = Vec::new();
    for &b in path.iter().rev() {
        for j in 0..jntnum[b].max(0) as usize {
            let jid = jntadr[b] as usize + j;
            if m.jnt_type()[jid] == mjtJoint::mjJNT_HINGE {
                joints.push(jid);
            }
        }
    }
    Ok(joints)
}

fn find_layout(m: &MjModel, model_name: String) -> Result<Layout, String> {
    let f = m.ffi();
    let id = |ty: mjtObj, name: &str| m.name_to_id(ty, name);
    let torso = id(mjtObj::mjOBJ_BODY, TORSO_BODY)
        .ok_or("no body named \"torso\" (the robot's root body)")?;
    let jntadr = m.body_jntadr()[torso];
    if jntadr < 0 || m.jnt_type()[jntadr as usize] != mjtJoint::mjJNT_FREE {
        return Err("the body \"torso\" must have a free joint as its first joint".into());
    }
    let root = jntadr as usize;
    // Legs: the geoms named <LEG>_foot, in model order.
    let (legs, foot_geom) = find_feet(m)?;
    // Joints of each leg: the hinges from the torso to its foot, named <LEG>_<role>.
    let (roles, joint_id) = leg_joints(m, torso, &legs, &foot_geom)?;
    let motors = joint_id.len();
    let (actuator_id, actuators, position_servo) = joint_actuators(m, &joint_id)?;
    if f.nkey < 1 {
        return Err("no keyframe (the first keyframe is the initial pose)".into());
    }
    let key = &m.key_qpos()[..f.nq as usize];
    if !key.iter().all(|v| v.is_finite()) {
        return Err("the first keyframe has non-finite values".into());
    }
    let qpos_adr: Vec<usize> = joint_id
        .iter()
        .map(|&j| m.jnt_qposadr()[j] as usize)
        .collect();
    let gaits = gaits(m, motors)?;
    let torso_half_size = (0..f.ngeom as usize)
        .find(|&g| m.geom_bodyid()[g] as usize == torso && m.geom_type()[g] == mjtGeom::mjGEOM_BOX)
        .map(|g| m.geom_size()[g]);
    Ok(Layout {
        robot: RobotLayout {
            model: model_name,
            foot_radius_m: m.geom_size()[foot_geom[0]][0],
            legs,
            roles,
            actuators,
            limits_rad: Vec::new(),
            gaits,
            torso_half_size,
            reset_when_tipped: numerics(m, "reset")
                .iter()
                .any(|(n, d)| n == "when_tipped" && d.first().is_some_and(|v| *v != 0.0)),
            joint_sign: vec![1.0; motors],
        },
        key_angles: qpos_adr.iter().map(|&a| key[a]).collect(),
        dof_adr: joint_id
            .iter()
            .map(|&j| m.jnt_dofadr()[j] as usize)
            .collect(),
        qpos_adr,
        joint_id,
        actuator_id,
        foot_geom,
        root_qpos: m.jnt_qposadr()[root] as usize,
        torso_body: torso,
        root_dof: m.jnt_dofadr()[root] as usize,
        position_servo,
        kv: vec![0.0; motors],
        torque_max: vec![f64::INFINITY; motors],
        locked: vec![false; motors],
        sign: vec![1.0; motors],
        contact_planes: Vec::new(),
    })
}

/// The legs (the geoms named `<LEG>_foot`, in model order) and their foot geoms.
fn find_feet(m: &MjModel) -> Result<(Vec<String>, Vec<usize>), String> {
    let f = m.ffi();
    let mut legs = Vec::new();
    let mut foot_geom = Vec::new();
    for g in 0..f.ngeom as usize {
        if let Some(leg) = m
            .id_to_name(mjtObj::mjOBJ_GEOM, g)
            .and_then(|n| n.strip_suffix("_foot"))
            .filter(|l| !l.is_empty())
        {
            legs.push(leg.to_string());
            foot_geom.push(g);
        }
    }
    if legs.is_empty() {
        return Err("no geom named <LEG>_foot (each leg needs a foot geom, e.g. RP_foot)".into());
    }
    Ok((legs, foot_geom))
}

/// The joint roles (the same for every leg) and every leg's joints, leg by leg, root to tip:
/// the hinges from the torso to the leg's foot, each named `<LEG>_<role>`.
fn leg_joints(
    m: &MjModel,
    torso: usize,
    legs: &[String],
    foot_geom: &[usize],
) -> Result<(Vec<String>, Vec<usize>), String> {
    let mut roles: Option<Vec<String>> = None;
    let mut joint_id = Vec::new();
    for (leg, &g) in legs.iter().zip(foot_geom) {
        let body = m.geom_bodyid()[g] as usize;
        let chain = chain_joints(m, torso, body).map_err(|e| format!("foot {leg}_foot {e}"))?;
        let mut leg_roles = Vec::new();
        for &j in &chain {
            let name = m.id_to_name(mjtObj::mjOBJ_JOINT, j).unwrap_or("");
            let role = name
                .strip_prefix(leg.as_str())
                .and_then(|r| r.strip_prefix('_'))
                .filter(|r| !r.is_empty())
                .ok_or_else(|| {
                    format!(
                        "joint {:?} on leg {leg}'s chain must be named {leg}_<role> (e.g. {leg}_femur)",
                        name
                    )
                })?;
            leg_roles.push(role.to_string());
        }
        if leg_roles.is_empty() {
            return Err(format!(
                "leg {leg} has no hinge joint between the torso and {leg}_foot"
            ));
        }
        match &roles {
            None => roles = Some(leg_roles),
            Some(r) if *r != leg_roles => {
                return Err(format!(
                    "legs must have the same joints: {} has {} ({}), {leg} has {} ({})",
                    legs[0],
                    r.len(),
                    r.join(", "),
                    leg_roles.len(),
                    leg_roles.join(", ")
                ));
            }
            Some(_) => {}
        }
        joint_id.extend(chain);
    }
    Ok((roles.unwrap_or_default(), joint_id))
}

/// The actuator of each joint (exactly one each, all position or all velocity servos): their
/// ids, names, and whether they are position servos.
fn joint_actuators(
    m: &MjModel,
    joint_id: &[usize],
) -> Result<(Vec<usize>, Vec<String>, bool), String> {
    let f = m.ffi();
    let motors = joint_id.len();
    let mut actuator_id = Vec::with_capacity(motors);
    let mut actuators = Vec::with_capacity(motors);
    let mut position_servo = false;
    for (i, &j) in joint_id.iter().enumerate() {
        let jn = m
            .id_to_name(mjtObj::mjOBJ_JOINT, j)
            .unwrap_or("")
            .to_string();
        let driving: Vec<usize> = (0..f.nu as usize)
            .filter(|&a| {
                m.actuator_trntype()[a] == mjtTrn::mjTRN_JOINT
                    && m.actuator_trnid()[a][0] as usize == j
            })
            .collect();
        let a = match driving.as_slice() {
            [a] => *a,
            [] => {
                return Err(format!(
                    "no actuator drives joint {jn} (each joint needs one)"
                ));
            }
            _ => {
                return Err(format!(
                    "joint {jn} is driven by {} actuators (one allowed)",
                    driving.len()
                ));
            }
        };
        let pos = m.actuator_biasprm()[a][1] != 0.0;
        if i > 0 && pos != position_servo {
            return Err(format!(
                "the actuator of {jn} is a {} servo, unlike the first motor's",
                if pos { "position" } else { "velocity" }
            ));
        }
        position_servo = pos;
        actuator_id.push(a);
        actuators.push(
            m.id_to_name(mjtObj::mjOBJ_ACTUATOR, a)
                .map_or(format!("actuator{a}"), str::to_string),
        );
    }
    Ok((actuator_id, actuators, position_servo))
}

/// The model's reference gaits (`scope_gait_<name>` numerics), each of 3 numbers per motor.
fn gaits(m: &MjModel, motors: usize) -> Result<Vec<(String, Vec<f64>)>, String> {
    let gait_params = 3 * motors;
    let mut gaits = Vec::new();
    for (name, p) in numerics(m, "gait") {
        if p.len() != gait_params {
            return Err(format!(
                "scope_gait_{name} holds {} numbers; the robot's {motors} motors take {gait_params} (phase, amplitude, offset each)",
                p.len()
            ));
        }
        gaits.push((name, p));
    }
    Ok(gaits)
}

/// Writes the rough terrain's heights into the compiled model's heightfield `scope_terrain`
/// (MuJoCo keeps the data of a heightfield declared without a file, zeros until written).
fn write_hfield(model: &mut MjModel, n: usize, data: &[f32]) -> Result<(), String> {
    let id = model
        .name_to_id(mjtObj::mjOBJ_HFIELD, "scope_terrain")
        .ok_or("the heightfield scope_terrain is missing after compiling")?;
    // SAFETY: bounds are checked against the sizes MuJoCo reports for this heightfield before
    // any write; no mjData exists yet.
    unsafe {
        let m = model.ffi_mut();
        let (nrow, ncol) = (
            *m.hfield_nrow.add(id) as usize,
            *m.hfield_ncol.add(id) as usize,
        );
        if nrow != n || ncol != n || data.len() != n * n {
            return Err(format!(
                "the heightfield is {nrow} x {ncol}, the terrain has {n} x {n} heights"
            ));
        }
        let adr = *m.hfield_adr.add(id) as usize;
        if adr + data.len() > m.nhfielddata as usize {
            return Err("the heightfield's data lies outside the model's".into());
        }
        std::ptr::copy_nonoverlapping(data.as_ptr(), m.hfield_data.add(adr), data.len());
    }
    Ok(())
}

fn apply_overrides(model: &mut MjModel, lay: &mut Layout, cfg: &SimConfig) {
    let dt = cfg.effective_physics_dt_s();
    let (ng, nb) = (
        mujoco_rs::mujoco_c::mjNGAIN as usize,
        mujoco_rs::mujoco_c::mjNBIAS as usize,
    );
    // SAFETY: we write plain numbers into arrays of the sizes the model reports, before any
    // mjData exists for this model.
    unsafe {
        let m = model.ffi_mut();
        m.opt.timestep = dt;
        if let Some(mu) = cfg.friction {
            for g in 0..m.ngeom as usize {
                *m.geom_friction.add(3 * g) = mu;
            }
        }
        for (i, &a) in lay.actuator_id.iter().enumerate() {
            let limited = *m.actuator_forcelimited.add(a);
            let range = [
                *m.actuator_forcerange.add(2 * a),
                *m.actuator_forcerange.add(2 * a + 1),
            ];
            lay.torque_max[i] = if limited {
                range[0].abs().max(range[1].abs())
            } else {
                f64::INFINITY
            };
            // Velocity servo: force = kv·ctrl − kv·qdot (gainprm[0] = kv, biasprm[2] = −kv).
            // Position servo: force = kp·ctrl − kp·q − kv·qdot with kp = P·kv, the same
            // Webots-like servo with ctrl = the velocity-limited target (see sim.rs).
            let kv = match (cfg.actuator_kv, cfg.servo_kv) {
                (Some(kv), _) => {
                    *m.actuator_forcelimited.add(a) = false;
                    lay.torque_max[i] = f64::INFINITY;
                    kv
                }
                (None, Some(kv)) => kv,
                (None, None) => -*m.actuator_biasprm.add(nb * a + 2),
            };
            if cfg.torque_limit == TorqueLimit::Command {
                // The limit moves onto the velocity command (sim.rs); MuJoCo's clamp would make
                // a saturated actuator explicit.
                *m.actuator_forcelimited.add(a) = false;
            }
            lay.kv[i] = kv;
            if lay.position_servo {
                *m.actuator_gainprm.add(ng * a) = cfg.servo_p * kv;
                *m.actuator_biasprm.add(nb * a + 1) = -cfg.servo_p * kv;
            } else {
                *m.actuator_gainprm.add(ng * a) = kv;
            }
            *m.actuator_biasprm.add(nb * a + 2) = -kv;
        }
        apply_conditions(m, lay, cfg, ng, nb);
    }
}

/// The conditions of the world that edit the compiled model: friction and torso-mass factors,
/// motor strength, damaged legs.
///
/// # Safety
/// Writes plain numbers into the model's arrays, at indices of the sizes it reports, before any
/// mjData exists for it.
unsafe fn apply_conditions(
    m: &mut mujoco_rs::mujoco_c::mjModel,
    lay: &mut Layout,
    cfg: &SimConfig,
    ng: usize,
    nb: usize,
) {
    // SAFETY: as the function's contract says.
    unsafe {
        if let Some(s) = cfg.friction_scale {
            for g in 0..m.ngeom as usize {
                *m.geom_friction.add(3 * g) *= s;
            }
        }
        if let Some(s) = cfg.mass_scale {
            let b = lay.torso_body;
            *m.body_mass.add(b) *= s;
            for k in 0..3 {
                *m.body_inertia.add(3 * b + k) *= s;
            }
        }
        if let Some(s) = cfg.motor_strength {
            for (i, &a) in lay.actuator_id.iter().enumerate() {
                lay.torque_max[i] *= s;
                *m.actuator_forcerange.add(2 * a) *= s;
                *m.actuator_forcerange.add(2 * a + 1) *= s;
            }
        }
        let jpl = lay.robot.joints_per_leg().max(1);
        for d in &cfg.damage {
            let Some(leg) = lay.robot.legs.iter().position(|l| *l == d.leg) else {
                continue;
            };
            for i in leg * jpl..(leg + 1) * jpl {
                match d.kind {
                    DamageKind::Unpowered => {
                        // No gain, no bias: the actuator's force is 0 whatever its command.
                        let a = lay.actuator_id[i];
                        *m.actuator_gainprm.add(ng * a) = 0.0;
                        *m.actuator_biasprm.add(nb * a + 1) = 0.0;
                        *m.actuator_biasprm.add(nb * a + 2) = 0.0;
                        lay.kv[i] = 0.0;
                    }
                    DamageKind::Locked | DamageKind::Missing => {
                        // Held as a mechanical lock would hold it: by a servo without a torque
                        // limit (a limited one gives way under the robot's weight).
                        let a = lay.actuator_id[i];
                        *m.actuator_forcelimited.add(a) = false;
                        lay.torque_max[i] = f64::INFINITY;
                        lay.locked[i] = true;
                    }
                    DamageKind::Shortened => {}
                }
            }
            match d.kind {
                DamageKind::Missing => remove_leg(m, lay, leg),
                DamageKind::Shortened => shorten_leg(m, lay, leg, d.shortened_fraction()),
                _ => {}
            }
        }
    }
}

/// The bodies of leg `leg`: the body of its first joint and every body below it.
///
/// # Safety
/// `m` is a valid compiled model.
unsafe fn leg_bodies(m: &mujoco_rs::mujoco_c::mjModel, lay: &Layout, leg: usize) -> Vec<usize> {
    let jpl = lay.robot.joints_per_leg().max(1);
    // SAFETY: ids within the model's counts.
    unsafe {
        let root = *m.jnt_bodyid.add(lay.joint_id[leg * jpl]) as usize;
        (0..m.nbody as usize)
            .filter(|&b| {
                let mut x = b;
                while x != 0 {
                    if x == root {
                        return true;
                    }
                    x = *m.body_parentid.add(x) as usize;
                }
                false
            })
            .collect()
    }
}

/// `missing`: the leg's bodies weigh (almost) nothing and its geoms neither collide nor show.
/// The joints' armature keeps the mass matrix positive definite without the links' mass.
///
/// # Safety
/// As [`apply_conditions`].
unsafe fn remove_leg(m: &mut mujoco_rs::mujoco_c::mjModel, lay: &Layout, leg: usize) {
    // SAFETY: as the function's contract says.
    unsafe {
        let bodies = leg_bodies(m, lay, leg);
        for &b in &bodies {
            *m.body_mass.add(b) *= 1e-9;
            for k in 0..3 {
                *m.body_inertia.add(3 * b + k) *= 1e-9;
            }
        }
        for g in 0..m.ngeom as usize {
            if bodies.contains(&(*m.geom_bodyid.add(g) as usize)) {
                *m.geom_contype.add(g) = 0;
                *m.geom_conaffinity.add(g) = 0;
                *m.geom_rgba.add(4 * g + 3) = 0.0;
            }
        }
    }
}

/// `shortened`: the body carrying the foot is `f` of its length (see [`DamageKind::Shortened`]).
///
/// # Safety
/// As [`apply_conditions`].
unsafe fn shorten_leg(m: &mut mujoco_rs::mujoco_c::mjModel, lay: &Layout, leg: usize, f: f64) {
    // SAFETY: as the function's contract says.
    unsafe {
        let foot = lay.foot_geom[leg];
        let b = *m.geom_bodyid.add(foot) as usize;
        *m.body_mass.add(b) *= f;
        for k in 0..3 {
            *m.body_inertia.add(3 * b + k) *= f * f * f;
            *m.body_ipos.add(3 * b + k) *= f;
        }
        for g in 0..m.ngeom as usize {
            if *m.geom_bodyid.add(g) as usize != b {
                continue;
            }
            let pos = [0, 1, 2].map(|k| *m.geom_pos.add(3 * g + k));
            for (k, p) in pos.iter().enumerate() {
                *m.geom_pos.add(3 * g + k) = f * p;
            }
            if g == foot {
                continue;
            }
            // The geom's own axis most along the joint-to-geom direction is its length.
            let q = [0, 1, 2, 3].map(|k| *m.geom_quat.add(4 * g + k));
            let local = rotate_inverse(q, pos);
            let axis = (0..3)
                .max_by(|&i, &j| local[i].abs().total_cmp(&local[j].abs()))
                .unwrap_or(0);
            let size = m.geom_size.add(3 * g);
            let t = *m.geom_type.add(g);
            if t == mjtGeom::mjGEOM_BOX as i32 {
                *size.add(axis) *= f;
            } else if (t == mjtGeom::mjGEOM_CAPSULE as i32 || t == mjtGeom::mjGEOM_CYLINDER as i32)
                && axis == 2
            {
                *size.add(1) *= f;
            }
            // The bounding sphere and box the collision phases use.
            let sz = [0, 1, 2].map(|k| *size.add(k));
            let (rb, half) = if t == mjtGeom::mjGEOM_BOX as i32 {
                ((sz[0] * sz[0] + sz[1] * sz[1] + sz[2] * sz[2]).sqrt(), sz)
            } else if t == mjtGeom::mjGEOM_CAPSULE as i32 {
                (sz[0] + sz[1], [sz[0], sz[0], sz[0] + sz[1]])
            } else if t == mjtGeom::mjGEOM_CYLINDER as i32 {
                (
                    (sz[0] * sz[0] + sz[1] * sz[1]).sqrt(),
                    [sz[0], sz[0], sz[1]],
                )
            } else {
                continue;
            };
            *m.geom_rbound.add(g) = rb;
            for (k, h) in half.iter().enumerate() {
                *m.geom_aabb.add(6 * g + k) = 0.0;
                *m.geom_aabb.add(6 * g + 3 + k) = *h;
            }
        }
    }
}

/// `v` rotated by the inverse of the unit quaternion `q` (w, x, y, z): `rotate` by its
/// conjugate.
fn rotate_inverse(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    rotate([q[0], -q[1], -q[2], -q[3]], v)
}
