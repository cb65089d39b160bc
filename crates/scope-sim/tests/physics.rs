//! End-to-end properties of the simulated Mantis (issue 3, "What it must show").

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scope_sim::mujoco_rs::mujoco_c::_mjtObjBase as Obj;
use scope_sim::mujoco_rs::prelude::MjModel;
use scope_sim::{
    BUILTIN_MODEL_XML, ConstantGait, Controller, PoseHistory, RobotLayout, SimConfig, SimError,
    SimSnapshot, Simulator, TrialMode, TrialResult, tripod_gait,
};

/// The Mantis's motors (the robot's motor order).
const MOTORS: usize = 18;

/// The Mantis's actuator names, motor order.
const MOTOR_NAMES: [&str; MOTORS] = [
    "RPC", "RPF", "RPT", "RMC", "RMF", "RMT", "RAC", "RAF", "RAT", "LPC", "LPF", "LPT", "LMC",
    "LMF", "LMT", "LAC", "LAF", "LAT",
];

/// A SCOPE-like stand-in: fresh gait parameters from a seeded rng every cycle (phases in
/// [-π, π], amplitudes in [0, 0.5], offsets around the middle of each joint's range).
struct RandomGait(ChaCha8Rng);

impl Controller for RandomGait {
    fn gait_params(&mut self, _h: &PoseHistory, out: &mut [f64]) {
        let mid = [0.0, 60f64.to_radians(), (-127.5f64).to_radians()];
        for i in 0..MOTORS {
            out[3 * i] = self
                .0
                .random_range(-std::f64::consts::PI..std::f64::consts::PI);
            out[3 * i + 1] = self.0.random_range(0.0..0.5);
            out[3 * i + 2] = mid[i % 3] + self.0.random_range(-0.4..0.4);
        }
    }
}

fn sim(cfg: SimConfig) -> Simulator {
    Simulator::new(&cfg).expect("the built-in model loads")
}

#[test]
fn model_has_18_joints_and_actuators_in_reference_order() {
    let m = MjModel::from_xml_string(BUILTIN_MODEL_XML).unwrap();
    let f = m.ffi();
    assert_eq!(f.nu, 18);
    assert_eq!(f.njnt, 19); // the free root joint + 18 hinges
    for (i, name) in MOTOR_NAMES.iter().enumerate() {
        assert_eq!(m.id_to_name(Obj::mjOBJ_ACTUATOR, i), Some(*name));
        let joint = format!("{}_{}", &name[..2], ["coxa", "femur", "tibia"][i % 3]);
        assert_eq!(m.id_to_name(Obj::mjOBJ_JOINT, i + 1), Some(joint.as_str()));
        // The actuator drives its own joint.
        assert_eq!(m.actuator_trnid()[i][0] as usize, i + 1);
    }
    // §7: body 200 kg + 6 legs × (1 + 2 + 2 + 1) kg = 236 kg.
    assert!(
        (m.totalmass() - 236.0).abs() < 1e-9,
        "total mass {}",
        m.totalmass()
    );
    // The naming convention finds the same legs, joints and motors, in the reference order, and
    // the study's control limits and the tripod from the model's own data.
    let lay = RobotLayout::load(&SimConfig::default()).unwrap();
    assert_eq!(lay.legs, ["RP", "RM", "RA", "LP", "LM", "LA"]);
    assert_eq!(lay.roles, ["coxa", "femur", "tibia"]);
    assert_eq!(lay.actuators, MOTOR_NAMES);
    assert_eq!(
        (lay.motors(), lay.frame_cols(), lay.gait_params()),
        (18, 9, 54)
    );
    for i in 0..MOTORS {
        let d = [[-15.0f64, 15.0], [40.0, 80.0], [-150.0, -105.0]][i % 3];
        assert_eq!(lay.limits_rad[i], [d[0].to_radians(), d[1].to_radians()]);
    }
    assert_eq!(lay.gait("tripod"), Some(tripod_gait().0.as_slice()));
    // The Mantis torques are the force limits.
    let fr = m.actuator_forcerange();
    for i in 0..MOTORS {
        let want = [1900.0, 3750.0, 2050.0][i % 3];
        assert_eq!(fr[i], [-want, want]);
    }
}

#[test]
fn keyframe_rests_on_the_ground_and_holds_still() {
    let mut s = sim(SimConfig::default());
    let feet = s.foot_positions();
    let r = s.foot_radii();
    for leg in 0..6 {
        let gap = feet[leg][2] - r[leg];
        assert!(
            gap.abs() < 0.01,
            "leg {leg}: foot bottom {gap} m from the plane"
        );
    }
    // §7: with femur 0.8 and tibia -2.4 the foot's bottom is 0.67 m below the hip = body centre.
    assert!((s.body_pose().0[2] - 0.6734).abs() < 1e-9);
    // Hold the keyframe pose for 1 s (31.25 control steps).
    assert_eq!(s.hold(32), None);
    let v = s.body_velocity();
    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    assert!(speed < 0.01, "body still moving at {speed} m/s after 1 s");
    let (p, _) = s.body_pose();
    assert!(p[0].abs() < 0.01 && p[1].abs() < 0.01, "body slid to {p:?}");
    assert!(p[2] > 0.6, "body sagged to {}", p[2]);
}

#[test]
fn constant_mid_range_targets_keep_the_body_up_for_30_s() {
    let mut s = sim(SimConfig::default());
    let mid: [f64; MOTORS] =
        std::array::from_fn(|i| [0.0, 60f64.to_radians(), (-127.5f64).to_radians()][i % 3]);
    // Independent reference: the standing height of that posture from the leg geometry (§7).
    let (f, t) = (mid[1], mid[1] + mid[2]);
    let want_z = -(1.5 * f.sin() + 1.6 * t.sin()) + 0.15;
    let mut g = ConstantGait::hold(&mid);
    let mut all = Vec::new();
    for _ in 0..2 {
        all.push(s.run_trial(&mut g));
    }
    for r in &all {
        assert_eq!(r.fault, None);
        assert!(!r.tipped_over);
        assert!(r.height_min_m > 0.25, "body dropped to {}", r.height_min_m);
        assert!(
            r.distance_m < 0.05,
            "standing robot drifted {} m",
            r.distance_m
        );
    }
    let z = s.body_pose().0[2];
    // The servo is a spring of P·kv = 2e4 N·m/rad, so the 236 kg body sags a few cm below the
    // rigid-leg height (Webots' constraint motor would not sag at all).
    assert!(
        z < want_z && want_z - z < 0.06,
        "standing height {z}, rigid geometry says {want_z}"
    );
}

#[test]
fn tripod_walks_at_least_3_m_in_15_s_in_both_modes() {
    for mode in [TrialMode::Continuous, TrialMode::Reset] {
        let mut s = sim(SimConfig {
            mode,
            ..SimConfig::default()
        });
        let r = s.run_trial(&mut tripod_gait());
        assert_eq!(r.fault, None, "{mode:?}");
        assert!(!r.tipped_over, "{mode:?}");
        assert!(
            r.distance_m >= 3.0,
            "{mode:?}: tripod walked only {} m",
            r.distance_m
        );
        // Forward = +x.
        assert!(
            s.body_pose().0[0] > 3.0,
            "{mode:?}: walked to {:?}",
            s.body_pose().0
        );
    }
}

fn run_n(cfg: &SimConfig, n: usize, seed: u64) -> (Vec<TrialResult>, Simulator) {
    let mut s = sim(cfg.clone());
    let mut ctrl = RandomGait(ChaCha8Rng::seed_from_u64(seed));
    let res = (0..n).map(|_| s.run_trial(&mut ctrl)).collect();
    (res, s)
}

#[test]
fn same_inputs_give_bit_identical_trials_and_traces() {
    let cfg = SimConfig {
        trial_steps: 200,
        ..SimConfig::default()
    };
    let (a, _) = run_n(&cfg, 2, 7);
    let (b, _) = run_n(&cfg, 2, 7);
    assert_eq!(a, b);
    let (c, _) = run_n(&cfg, 2, 8);
    assert_ne!(a, c, "a different controller should walk differently");
    // A traced run is the same physics as an untraced one.
    let mut s = sim(cfg.clone());
    let mut ctrl = RandomGait(ChaCha8Rng::seed_from_u64(7));
    let mut trace = Vec::new();
    let t: Vec<_> = (0..2)
        .map(|_| s.run_trial_traced(&mut ctrl, &mut trace))
        .collect();
    assert_eq!(t, a);
    assert_eq!(trace.len(), 400);
    assert_eq!(trace[399].distance_m, a[1].distance_m);
}

#[test]
fn snapshot_restore_mid_run_continues_bit_identically() {
    let cfg = SimConfig {
        trial_steps: 200,
        ..SimConfig::default()
    };
    let mut a = sim(cfg.clone());
    let mut ca = RandomGait(ChaCha8Rng::seed_from_u64(3));
    let first = a.run_trial(&mut ca);
    // Through JSON, as a checkpoint file would be.
    let json = serde_json::to_string(&a.snapshot()).unwrap();
    let ctrl_state = ca.0.clone();
    let rest_a: Vec<_> = (0..2).map(|_| a.run_trial(&mut ca)).collect();

    let mut b = sim(cfg);
    // b has done something else meanwhile; restore must overwrite all of it.
    b.run_trial(&mut tripod_gait());
    let snap: SimSnapshot = serde_json::from_str(&json).unwrap();
    b.restore(&snap).unwrap();
    assert_eq!(b.history(), &snap.history);
    let mut cb = RandomGait(ctrl_state);
    let rest_b: Vec<_> = (0..2).map(|_| b.run_trial(&mut cb)).collect();
    assert_eq!(rest_a, rest_b);
    assert_ne!(rest_a[0], first);
    assert_eq!(a.snapshot(), b.snapshot());
    assert_eq!(b.trials(), 3);

    // A snapshot of another configuration is refused with a message.
    let mut c = sim(SimConfig {
        history_frames: 10,
        ..SimConfig::default()
    });
    let err = c.restore(&snap).unwrap_err().to_string();
    assert!(err.contains("another [sim] configuration"), "{err}");
}

#[test]
fn an_injected_blow_up_is_survived_and_counted() {
    // An absurd actuator gain with no force limit: the motors catapult the robot into the air.
    let cfg = SimConfig {
        actuator_kv: Some(1e9),
        mode: TrialMode::Continuous,
        ..SimConfig::default()
    };
    let mut s = sim(cfg);
    let r1 = s.run_trial(&mut tripod_gait());
    assert!(r1.fault.is_some(), "{r1:?}");
    assert_eq!(r1.distance_m, 0.0);
    assert_eq!(s.faults(), 1);
    // Back at the keyframe, finite, and the next trial runs (and faults again).
    let (p, _) = s.body_pose();
    assert!((p[2] - 0.6734).abs() < 1e-12 && p[0] == 0.0);
    let r2 = s.run_trial(&mut tripod_gait());
    assert!(r2.fault.is_some());
    assert_eq!(s.faults(), 2);
    assert_eq!(s.trials(), 2);
    // The pose history kept its frames through the faults (never cleared).
    assert!(s.history().as_slice().iter().all(|v| v.is_finite()));

    // A controller that emits NaN is a fault too, and the normal robot then walks on.
    struct Nan;
    impl Controller for Nan {
        fn gait_params(&mut self, _h: &PoseHistory, out: &mut [f64]) {
            out.fill(f64::NAN);
        }
    }
    let mut s = sim(SimConfig::default());
    let r = s.run_trial(&mut Nan);
    assert!(
        r.fault.as_deref().unwrap_or("").contains("not finite"),
        "{r:?}"
    );
    assert_eq!(s.faults(), 1);
    let r = s.run_trial(&mut tripod_gait());
    assert_eq!(r.fault, None);
    assert!(r.distance_m > 3.0);
}

fn temp_model(name: &str, xml: &str) -> std::path::PathBuf {
    let p = std::env::temp_dir().join(format!("scope-sim-test-{}-{name}.xml", std::process::id()));
    std::fs::write(&p, xml).unwrap();
    p
}

#[test]
fn a_users_model_loads_by_path_and_bad_models_give_one_line_errors() {
    let good = temp_model("good", BUILTIN_MODEL_XML);
    let mut s = sim(SimConfig {
        model: Some(good.clone()),
        trial_steps: 50,
        ..SimConfig::default()
    });
    let mut b = sim(SimConfig {
        trial_steps: 50,
        ..SimConfig::default()
    });
    assert_eq!(
        s.run_trial(&mut tripod_gait()),
        b.run_trial(&mut tripod_gait())
    );

    // The same robot with position actuators (kp is set to servo_p·kv at load) walks too.
    let xml = BUILTIN_MODEL_XML
        .replace("<velocity kv=", "<position kp=\"1\" kv=")
        .replace("<velocity name=", "<position name=");
    let pos = temp_model("position", &xml);
    let mut s = sim(SimConfig {
        model: Some(pos.clone()),
        ..SimConfig::default()
    });
    let r = s.run_trial(&mut tripod_gait());
    assert!(r.fault.is_none() && r.distance_m > 3.0, "{r:?}");
    let _ = std::fs::remove_file(pos);

    let missing = SimConfig {
        model: Some("/nonexistent/robot.xml".into()),
        ..SimConfig::default()
    };
    let e = Simulator::new(&missing).err().unwrap();
    assert!(matches!(e, SimError::ModelLoad { .. }));
    assert_eq!(
        e.to_string(),
        "cannot load the robot model /nonexistent/robot.xml: no such file, nor a built-in model (mantis, mantis-16ms, quadruped)"
    );

    let broken = temp_model("broken", "<mujoco><worldbody><body></worldbody></mujoco>");
    let e = Simulator::new(&SimConfig {
        model: Some(broken.clone()),
        ..SimConfig::default()
    })
    .err()
    .unwrap();
    assert!(matches!(e, SimError::ModelLoad { .. }), "{e}");
    assert!(!e.to_string().contains('\n'), "{e}");

    // Models that break the naming convention: one line each, naming what is missing.
    let cases = [
        (
            "no-actuator",
            BUILTIN_MODEL_XML.replace(
                "<velocity name=\"LMF\" joint=\"LM_femur\" class=\"femur\"/>",
                "",
            ),
            "no actuator drives joint LM_femur",
        ),
        (
            "renamed-role",
            BUILTIN_MODEL_XML
                .replace("<joint name=\"LM_femur\"", "<joint name=\"LM_thigh\"")
                .replace("joint=\"LM_femur\"", "joint=\"LM_thigh\""),
            "legs must have the same joints: RP has 3 (coxa, femur, tibia), LM has 3 (coxa, thigh, tibia)",
        ),
        (
            "missing-joint",
            BUILTIN_MODEL_XML
                .replace("<joint name=\"LA_tibia\" class=\"tibia\"/>", "")
                .replace(
                    "<velocity name=\"LAT\" joint=\"LA_tibia\" class=\"tibia\"/>",
                    "",
                )
                .replace("0.6 0.8 -2.4\"/>", "0.6 0.8\"/>"),
            "legs must have the same joints: RP has 3 (coxa, femur, tibia), LA has 2 (coxa, femur)",
        ),
        (
            "misnamed-joint",
            BUILTIN_MODEL_XML
                .replace("<joint name=\"RM_tibia\"", "<joint name=\"knee3\"")
                .replace("joint=\"RM_tibia\"", "joint=\"knee3\""),
            "joint \"knee3\" on leg RM's chain must be named RM_<role>",
        ),
        (
            "no-free-joint",
            BUILTIN_MODEL_XML
                .replace("<freejoint name=\"root\"/>", "")
                .replace("qpos=\"0 0 0.6734 1 0 0 0 ", "qpos=\""),
            "the body \"torso\" must have a free joint",
        ),
        (
            "no-feet",
            BUILTIN_MODEL_XML.replace("_foot\"", "_toe\""),
            "no geom named <LEG>_foot",
        ),
    ];
    let mut paths = vec![good, broken];
    for (name, xml, want) in cases {
        let path = temp_model(name, &xml);
        let e = Simulator::new(&SimConfig {
            model: Some(path.clone()),
            ..SimConfig::default()
        })
        .err()
        .unwrap_or_else(|| panic!("{name}: loaded"));
        let msg = e.to_string();
        assert!(msg.contains(want), "{name}: {msg}");
        assert!(!msg.contains('\n'), "{name}: {msg}");
        paths.push(path);
    }
    // A control-limit table naming a role the robot does not have.
    let e = Simulator::new(&SimConfig {
        joint_limits_deg: [("knee".to_string(), [0.0, 10.0])].into_iter().collect(),
        ..SimConfig::default()
    })
    .err()
    .unwrap();
    assert!(
        e.to_string()
            .contains("sim.joint_limits_deg = knee: names a joint role the robot does not have (its roles: coxa, femur, tibia)"),
        "{e}"
    );
    for p in paths {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn continuous_mode_recentres_only_beyond_the_distance_and_slicing_still_walks() {
    let cfg = SimConfig {
        recentre_distance_m: 5.0,
        ..SimConfig::default()
    };
    let mut s = sim(cfg);
    let mut trace = Vec::new();
    let r1 = s.run_trial_traced(&mut tripod_gait(), &mut trace);
    assert!(r1.distance_m > 5.0);
    let end_x = s.body_pose().0[0];
    let r2 = s.run_trial_traced(&mut tripod_gait(), &mut trace);
    // Trial 2 started back at the origin (x, y), height and pose untouched.
    let first = &trace[470];
    assert!(
        first.body_pos[0] < 0.2 && first.body_pos[0] > -0.2,
        "{:?}",
        first.body_pos
    );
    assert!(end_x > 5.0, "trial 1 ended at x = {end_x}");
    assert!(r2.distance_m > 3.0);
    // Within the distance nothing moves the robot: trial 2 of a default run starts where trial 1
    // ended.
    let mut s = sim(SimConfig::default());
    s.run_trial(&mut tripod_gait());
    let end = s.body_pose().0;
    let mut trace = Vec::new();
    s.run_trial_traced(&mut tripod_gait(), &mut trace);
    assert!((trace[0].body_pos[0] - end[0]).abs() < 0.1);

    let mut s = sim(SimConfig {
        slices: 2,
        mode: TrialMode::Reset,
        ..SimConfig::default()
    });
    let r = s.run_trial(&mut tripod_gait());
    assert_eq!(r.fault, None);
    assert!(r.distance_m > 3.0, "{r:?}");
}

#[test]
fn simulators_in_parallel_threads_give_the_same_results_as_one_thread() {
    let cfg = SimConfig {
        trial_steps: 150,
        ..SimConfig::default()
    };
    let serial: Vec<_> = (0..4).map(|seed| run_n(&cfg, 2, seed).0).collect();
    let parallel: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|seed| {
                s.spawn({
                    let cfg = cfg.clone();
                    move || run_n(&cfg, 2, seed).0
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(serial, parallel);
}

/// The first reproduction's physics stays reachable: the built-in `mantis-16ms` model with the
/// servo recomputed every substep and MuJoCo's force clamp walks the tripod exactly as it did
/// (the number `scope simulate --gait tripod --mode reset` printed before the physics changed).
#[test]
fn the_first_reproductions_physics_is_reproduced_bit_for_bit() {
    let cfg = SimConfig {
        model: Some("mantis-16ms".into()),
        physics_dt_s: 0.016,
        servo_update: scope_sim::ServoUpdate::Substep,
        torque_limit: scope_sim::TorqueLimit::Force,
        mode: TrialMode::Reset,
        ..SimConfig::default()
    };
    let r = sim(cfg).run_trial(&mut tripod_gait());
    assert_eq!(r.distance_m, 11.944371240012197);
    assert_eq!(r.fault, None);
}

/// Webots' servo semantics: with `servo_update = control-step` the velocity command is computed
/// once per 32 ms control step, from the state at its start, and held through its substeps
/// (`V = clamp(P·(target − q), ±v_max)`, then with the torque limit on the command kept within
/// `q̇ ± τ_max / kv`); with `substep` it is recomputed before every substep.
#[test]
fn the_servo_command_is_held_through_the_control_step_and_torque_limited() {
    let m = MjModel::from_xml_string(BUILTIN_MODEL_XML).unwrap();
    let kv = -m.actuator_biasprm()[0][2];
    let fmax: Vec<f64> = m.actuator_forcerange().iter().map(|r| r[1]).collect();
    for update in [
        scope_sim::ServoUpdate::ControlStep,
        scope_sim::ServoUpdate::Substep,
    ] {
        let cfg = SimConfig {
            mode: TrialMode::Reset,
            physics_dt_s: 0.008,
            servo_update: update,
            ..SimConfig::default()
        };
        assert_eq!(cfg.substeps(), 4);
        let mut s = sim(cfg);
        // Targets far from the pose, so the command saturates both limits at first.
        let mut targets = s.joint_angles();
        for (i, t) in targets.iter_mut().enumerate() {
            *t += if i % 2 == 0 { 1.0 } else { -1.0 };
        }
        s.set_targets(&targets);
        let (mut same, mut torque_limited) = (0, 0);
        for _ in 0..20 {
            let (q0, qd0) = (s.joint_angles(), s.joint_velocities());
            assert_eq!(s.hold(1), None);
            let ctrl = s.mujoco_data().ctrl().to_vec();
            for i in 0..MOTORS {
                // The independent formula, from the state at the control step's start.
                let v = (10.0 * (targets[i] - q0[i])).clamp(-10.0, 10.0);
                let dv = fmax[i] / kv;
                let want = v.clamp(qd0[i] - dv, qd0[i] + dv);
                same += usize::from(ctrl[i] == want);
                torque_limited += usize::from(want != v);
            }
        }
        match update {
            // Held: the command in force after the step is the one computed at its start.
            scope_sim::ServoUpdate::ControlStep => assert_eq!(same, 20 * MOTORS),
            // Recomputed at the last substep, from another state.
            scope_sim::ServoUpdate::Substep => assert!(same < 20 * MOTORS / 2, "{same}"),
        }
        assert!(
            torque_limited > 20,
            "the torque limit was never reached: {torque_limited}"
        );
    }
}

/// A controller that reads the whole pose history: the tripod's gait parameters shifted by a
/// function of X's entries, so a history that differs gives a trial that differs.
struct HistoryReader;

impl Controller for HistoryReader {
    fn gait_params(&mut self, h: &PoseHistory, out: &mut [f64]) {
        let base = tripod_gait();
        let mut p = vec![0.0; out.len()];
        let mut t = base;
        t.gait_params(h, &mut p);
        let x = h.as_slice();
        let s: f64 = x
            .iter()
            .enumerate()
            .map(|(i, v)| v * ((i % 7) as f64 - 3.0))
            .sum();
        for (k, (o, b)) in out.iter_mut().zip(&p).enumerate() {
            *o = b + 0.02 * (s * (k as f64 + 1.0)).sin();
        }
    }
}

#[test]
fn reset_mode_trials_repeat_and_equal_a_fresh_simulators_first() {
    // Whole 15 s trials: several control cycles, so the sensor's clock and finite differences
    // matter too.
    let cfg = SimConfig {
        mode: TrialMode::Reset,
        ..SimConfig::default()
    };
    let mut s = sim(cfg.clone());
    let runs: Vec<TrialResult> = (0..3).map(|_| s.run_trial(&mut HistoryReader)).collect();
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[1], runs[2]);
    // After another controller's trial too: nothing of it reaches the next one.
    s.run_trial(&mut RandomGait(ChaCha8Rng::seed_from_u64(5)));
    assert_eq!(s.run_trial(&mut HistoryReader), runs[0]);
    assert_eq!(sim(cfg.clone()).run_trial(&mut HistoryReader), runs[0]);
    // In continuous mode the controller does see its predecessor's frames: the second trial
    // starts elsewhere with another history, and differs.
    let mut c = sim(SimConfig {
        mode: TrialMode::Continuous,
        ..cfg
    });
    let first = c.run_trial(&mut HistoryReader);
    assert_eq!(
        first, runs[0],
        "a fresh simulator's first trial is the same in both modes"
    );
    assert_ne!(c.run_trial(&mut HistoryReader), first);
}

fn pushed(force_n: f64, direction: scope_sim::PushDirection) -> SimConfig {
    SimConfig {
        mode: TrialMode::Reset,
        push: Some(scope_sim::Push {
            force_n: Some(force_n),
            velocity_m_s: None,
            duration_s: 0.2,
            first_s: 2.0,
            every_s: Some(4.0),
            direction,
        }),
        ..SimConfig::default()
    }
}

#[test]
fn a_sideways_push_moves_the_torso_sideways_and_a_kick_changes_the_trial() {
    let lateral = |cfg: SimConfig| {
        let mut s = sim(cfg);
        let mut trace = Vec::new();
        let r = s.run_trial_traced(&mut tripod_gait(), &mut trace);
        let y: Vec<f64> = trace.iter().map(|t| t.body_pos[1]).collect();
        (r, y)
    };
    let (calm, y_calm) = lateral(SimConfig {
        mode: TrialMode::Reset,
        ..SimConfig::default()
    });
    let (hit, y_hit) = lateral(pushed(400.0, scope_sim::PushDirection::Degrees(90.0)));
    assert_eq!(hit.fault, None);
    // The same trajectory until the push at 2 s (control step 63), then pushed towards +y
    // (friction 12 holds the feet, so by millimetres at 400 N for 0.2 s).
    assert_eq!(y_hit[..63], y_calm[..63]);
    let shift = |k: usize| y_hit[k] - y_calm[k];
    assert!(
        shift(63) > 0.0 && shift(66) > 0.005,
        "{} {}",
        shift(63),
        shift(66)
    );
    assert_ne!(hit.distance_m, calm.distance_m);
    // The displacement is the body's from the trial's start to its end: the push's share of it is
    // the lateral shift the trace shows at the last step (both trials start at the keyframe), and
    // the distance is its length.
    let n = y_hit.len() - 1;
    let extra_dy = hit.displacement_m[1] - calm.displacement_m[1];
    assert!(extra_dy > 0.005, "{extra_dy}");
    assert!(
        (extra_dy - shift(n)).abs() < 1e-12,
        "{extra_dy} vs {}",
        shift(n)
    );
    for r in [&calm, &hit] {
        let [dx, dy] = r.displacement_m;
        assert_eq!(r.distance_m, (dx.powi(2) + dy.powi(2)).sqrt());
        assert!(dx > 10.0, "the tripod walks along +x: {dx}");
    }
    // A push of 0 N is no push.
    let (zero, _) = lateral(pushed(0.0, scope_sim::PushDirection::Degrees(90.0)));
    assert_eq!(zero, calm);
    // The velocity form: a 1 m/s kick backwards at 1 s.
    let mut kick = pushed(0.0, scope_sim::PushDirection::Degrees(180.0));
    if let Some(p) = kick.push.as_mut() {
        (p.force_n, p.velocity_m_s, p.first_s, p.every_s) = (None, Some(1.0), 1.0, None);
    }
    let (kicked, _) = lateral(kick);
    assert_ne!(kicked.distance_m, calm.distance_m);
}

#[test]
fn random_push_directions_are_seeded_and_resume_bit_identically() {
    let cfg = SimConfig {
        mode: TrialMode::Continuous,
        ..pushed(200.0, scope_sim::PushDirection::default())
    };
    let run = |seed: u64, n: usize| {
        let mut s = sim(cfg.clone());
        s.seed_conditions(seed);
        let r: Vec<TrialResult> = (0..n).map(|_| s.run_trial(&mut tripod_gait())).collect();
        (r, s)
    };
    let (a, _) = run(7, 3);
    assert_eq!(run(7, 3).0, a);
    assert_ne!(run(8, 3).0, a);
    // Continuous mode: stop after one trial, restore into a new simulator, go on.
    let (first, s) = run(7, 1);
    let snap: SimSnapshot =
        serde_json::from_str(&serde_json::to_string(&s.snapshot()).unwrap()).unwrap();
    let mut t = sim(cfg.clone());
    t.restore(&snap).unwrap();
    let rest: Vec<TrialResult> = (0..2).map(|_| t.run_trial(&mut tripod_gait())).collect();
    assert_eq!([first, rest].concat(), a);
}

fn reset_cfg() -> SimConfig {
    SimConfig {
        mode: TrialMode::Reset,
        ..SimConfig::default()
    }
}

fn tripod_trial(cfg: SimConfig) -> (TrialResult, Vec<scope_sim::TraceRow>) {
    let mut trace = Vec::new();
    let r = sim(cfg).run_trial_traced(&mut tripod_gait(), &mut trace);
    (r, trace)
}

#[test]
fn scale_factors_of_one_change_nothing_and_others_change_the_walk() {
    let (base, _) = tripod_trial(reset_cfg());
    /// Sets one factor of a config.
    type SetFactor = fn(&mut SimConfig, f64);
    let with = |f: SetFactor, v: f64| {
        let mut c = reset_cfg();
        f(&mut c, v);
        tripod_trial(c).0
    };
    let factors: [(&str, SetFactor); 3] = [
        ("friction_scale", |c, v| c.friction_scale = Some(v)),
        ("mass_scale", |c, v| c.mass_scale = Some(v)),
        ("motor_strength", |c, v| c.motor_strength = Some(v)),
    ];
    for (name, f) in factors {
        assert_eq!(with(f, 1.0), base, "{name} = 1");
        let other = with(f, if name == "mass_scale" { 1.5 } else { 0.3 });
        assert_eq!(other.fault, None, "{name}");
        assert_ne!(other.distance_m, base.distance_m, "{name}");
    }
    // A robot at a tenth of its strength barely walks.
    assert!(with(factors[2].1, 0.1).distance_m < 0.5 * base.distance_m);
    for (name, f) in factors {
        let mut c = reset_cfg();
        f(&mut c, -1.0);
        let msg = c.validate().unwrap_err().to_string();
        assert!(msg.contains(&format!("sim.{name} = -1")), "{msg}");
    }
}

#[test]
fn damaged_legs_go_limp_or_hold_still_and_bad_legs_are_named() {
    let damaged = |kind: scope_sim::DamageKind, legs: &[&str]| {
        let mut c = reset_cfg();
        c.damage = legs
            .iter()
            .map(|l| scope_sim::Damage {
                leg: l.to_string(),
                kind,
                fraction: None,
            })
            .collect();
        tripod_trial(c)
    };
    let (base, base_trace) = tripod_trial(reset_cfg());
    // RM is the Mantis's leg 1: motors 3, 4, 5 (coxa, femur, tibia). After the first second
    // (the keyframe settling onto the ground).
    let range = |trace: &[scope_sim::TraceRow], m: usize| {
        let q = trace.iter().skip(32).map(|t| t.q[m]);
        q.clone().fold(f64::MIN, f64::max) - q.fold(f64::MAX, f64::min)
    };
    let (locked, trace) = damaged(scope_sim::DamageKind::Locked, &["RM"]);
    assert_eq!(locked.fault, None);
    // A locked joint wobbles by a few degrees under the other legs' impacts (its servo holds
    // it once per control step), far less than it swings when walking.
    for m in 3..6 {
        let held = range(&trace, m);
        assert!(held < 0.06, "locked motor {m} moved {held} rad");
    }
    let swing = range(&base_trace, 3);
    assert!(
        range(&trace, 3) < 0.25 * swing,
        "the healthy coxa swings {swing} rad"
    );
    assert!(range(&trace, 0) > 0.1, "the other legs still walk");
    assert_ne!(locked.distance_m, base.distance_m);
    let (limp, _) = damaged(scope_sim::DamageKind::Unpowered, &["RM", "LM"]);
    assert_eq!(limp.fault, None);
    assert_ne!(limp.distance_m, base.distance_m);
    // With every leg unpowered the robot goes nowhere.
    let all = ["RP", "RM", "RA", "LP", "LM", "LA"];
    let (dead, _) = damaged(scope_sim::DamageKind::Unpowered, &all);
    assert!(dead.distance_m < 0.2, "{dead:?}");
    // A leg the robot does not have, and a leg given twice.
    let mut c = reset_cfg();
    c.damage = vec![scope_sim::Damage {
        leg: "XX".into(),
        kind: scope_sim::DamageKind::Locked,
        fraction: None,
    }];
    let msg = Simulator::new(&c).err().unwrap().to_string();
    assert!(
        msg.contains("sim.damage.leg = \"XX\"") && msg.contains("RP, RM"),
        "{msg}"
    );
    c.damage = vec![
        scope_sim::Damage {
            leg: "RM".into(),
            kind: scope_sim::DamageKind::Locked,
            fraction: None,
        };
        2
    ];
    assert!(c.validate().unwrap_err().to_string().contains("twice"));
}

fn damage(leg: &str, kind: scope_sim::DamageKind, fraction: Option<f64>) -> scope_sim::Damage {
    scope_sim::Damage {
        leg: leg.into(),
        kind,
        fraction,
    }
}

#[test]
fn a_missing_leg_never_touches_the_ground_and_a_shortened_one_is_shorter() {
    use scope_sim::DamageKind::{Missing, Shortened};
    let (base, base_trace) = tripod_trial(reset_cfg());
    let mut c = reset_cfg();
    c.damage = vec![damage("RM", Missing, None)];
    let (missing, trace) = tripod_trial(c);
    assert_eq!(missing.fault, None);
    // RM is leg 1: its foot touches nothing, in any step; the healthy robot's does.
    assert!(trace.iter().all(|t| !t.contact[1]));
    assert!(base_trace.iter().filter(|t| t.contact[1]).count() > 50);
    assert!(trace.iter().filter(|t| t.contact[0]).count() > 50);
    assert_ne!(missing.distance_m, base.distance_m);
    // Cully's worst case, two opposite legs gone: it still stands up (no fault, body above
    // the ground: the torso's half height is 0.125 m).
    let mut c = reset_cfg();
    c.damage = vec![damage("RM", Missing, None), damage("LM", Missing, None)];
    let (two, _) = tripod_trial(c);
    assert_eq!(two.fault, None);
    assert!(two.height_min_m > 0.1, "{two:?}");

    // Shortened: the foot sits at `fraction` of its distance from the last joint (points are
    // the leg's joints root to tip, then the foot).
    let reach = |t: &scope_sim::TraceRow, leg: usize| {
        let (j, f) = (t.points[4 * leg + 2], t.points[4 * leg + 3]);
        ((j[0] - f[0]).powi(2) + (j[1] - f[1]).powi(2) + (j[2] - f[2]).powi(2)).sqrt()
    };
    for fraction in [0.5, 0.8] {
        let mut c = reset_cfg();
        c.damage = vec![damage("RA", Shortened, Some(fraction))];
        let (short, trace) = tripod_trial(c);
        assert_eq!(short.fault, None);
        for t in trace.iter().step_by(50) {
            let ratio = reach(t, 2) / reach(&base_trace[0], 2);
            assert!((ratio - fraction).abs() < 1e-9, "{ratio} vs {fraction}");
            assert!((reach(t, 0) - reach(&base_trace[0], 0)).abs() < 1e-9);
        }
        assert_ne!(short.distance_m, base.distance_m);
    }
    // A fraction outside (0, 1], or on another kind, is named.
    let mut c = reset_cfg();
    c.damage = vec![damage("RA", Shortened, Some(1.5))];
    let msg = c.validate().unwrap_err().to_string();
    assert!(
        msg.contains("sim.damage.fraction = 1.5") && msg.contains("RA"),
        "{msg}"
    );
    c.damage = vec![damage("RA", Missing, Some(0.5))];
    assert!(
        c.validate()
            .unwrap_err()
            .to_string()
            .contains("only a \"shortened\"")
    );
}

#[test]
fn latency_hands_the_policy_the_angles_of_that_many_steps_ago() {
    struct Record(Vec<Vec<f64>>);
    impl Controller for Record {
        fn gait_params(&mut self, h: &scope_sim::PoseHistory, out: &mut [f64]) {
            let newest = (0..6)
                .flat_map(|leg| (0..3).map(move |j| (leg, 3 * j)))
                .map(|(leg, col)| h.get(leg, col))
                .collect();
            self.0.push(newest);
            out.copy_from_slice(&tripod_gait().0);
        }
    }
    for latency in [0usize, 5] {
        let cfg = SimConfig {
            latency_steps: latency,
            ..SimConfig::default()
        };
        let mut s = sim(cfg.clone());
        let mut rec = Record(Vec::new());
        let mut trace = Vec::new();
        s.run_trial_traced(&mut rec, &mut trace);
        assert_eq!(rec.0.len(), 5);
        // Frame k is taken after step 98k; with latency L it holds the angles after step
        // 98k − L (trace rows are measured after their step's physics).
        for k in 1..5 {
            let q = &trace[98 * k - latency].q;
            for (m, qm) in q.iter().enumerate() {
                assert_eq!(rec.0[k][m], *qm, "latency {latency}, frame {k}, motor {m}");
            }
        }
        // Snapshots carry the delayed readings: a restored simulator continues identically.
        let snap = s.snapshot();
        let mut a = Record(Vec::new());
        let ra = s.run_trial(&mut a);
        let mut t = sim(cfg);
        t.restore(&snap).unwrap();
        let mut b = Record(Vec::new());
        let rb = t.run_trial(&mut b);
        assert_eq!(ra.distance_m.to_bits(), rb.distance_m.to_bits());
        assert_eq!(a.0, b.0);
    }
    let bad = SimConfig {
        latency_steps: 20_000,
        ..SimConfig::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("sim.latency_steps = 20000")
    );
}

#[test]
fn a_randomised_world_is_drawn_per_trial_from_the_seeded_stream() {
    let mut cfg = reset_cfg();
    cfg.trial_steps = 120;
    cfg.randomize = Some(scope_sim::Randomize {
        friction_scale: Some([0.3, 1.0]),
        motor_strength: Some([0.3, 1.0]),
        damage_probability: Some(0.5),
        ..Default::default()
    });
    let run = |seed: u64, n: usize| {
        let mut s = sim(cfg.clone());
        s.seed_conditions(seed);
        let d: Vec<u64> = (0..n)
            .map(|_| s.run_trial(&mut tripod_gait()).distance_m.to_bits())
            .collect();
        (d, s)
    };
    let (a, _) = run(7, 4);
    // Different worlds, different walks; the same seed, the same worlds.
    assert!(a.windows(2).any(|w| w[0] != w[1]), "{a:?}");
    assert_eq!(run(7, 4).0, a);
    assert_ne!(run(8, 4).0, a);
    // The config reported is the one given; the world is the trial's draw.
    let (_, s) = run(7, 1);
    assert_eq!(s.config(), &cfg);
    assert!(s.world().randomize.is_none());
    // A snapshot after two trials resumes into the same third and fourth worlds.
    let (_, mut s2) = run(7, 2);
    let snap = s2.snapshot();
    let mut s3 = sim(cfg.clone());
    s3.restore(&snap).unwrap();
    let rest: Vec<u64> = (0..2)
        .map(|_| s3.run_trial(&mut tripod_gait()).distance_m.to_bits())
        .collect();
    assert_eq!(rest, a[2..]);
    let _ = &mut s2;
    // A world drawn with no ranges is the config's own world.
    let mut plain = reset_cfg();
    plain.trial_steps = 120;
    let mut none = plain.clone();
    none.randomize = Some(scope_sim::Randomize::default());
    let d0 = sim(plain).run_trial(&mut tripod_gait()).distance_m;
    let d1 = sim(none).run_trial(&mut tripod_gait()).distance_m;
    assert_eq!(d0.to_bits(), d1.to_bits());
}

#[test]
fn a_trial_stepped_one_control_step_at_a_time_is_run_trials_trial() {
    let cfg = SimConfig {
        mode: TrialMode::Reset,
        trial_steps: 300,
        ..SimConfig::default()
    };
    let whole = sim(cfg.clone()).run_trial(&mut tripod_gait());
    let mut s = sim(cfg);
    let p = tripod_gait().0;
    assert_eq!(s.start_trial(), None);
    let mut frames = 0;
    let mut last = None;
    for k in 0..300 {
        let o = s.step_trial(&p).unwrap();
        assert_eq!(o.step, k);
        frames += o.frame as usize;
        if let Some(r) = o.finished {
            assert_eq!(k, 299);
            last = Some(r);
        }
    }
    let last = last.unwrap();
    assert_eq!(last.distance_m.to_bits(), whole.distance_m.to_bits());
    assert_eq!(last, whole);
    // A frame at the end of each cycle's read step: steps 0, 98, 196, 294.
    assert_eq!(frames, 4);
    // The next step starts the next trial (reset mode: the same trial again).
    let o = s.step_trial(&p).unwrap();
    assert_eq!(o.step, 0);
    assert!(
        s.step_trial(&p[..3])
            .unwrap_err()
            .to_string()
            .contains("sim.params = 3")
    );
}

#[test]
fn the_duty_factor_is_the_share_of_steps_each_foot_touches_the_ground() {
    let mut c = reset_cfg();
    c.damage = vec![damage("LM", scope_sim::DamageKind::Missing, None)];
    for cfg in [reset_cfg(), c] {
        let (r, trace) = tripod_trial(cfg);
        assert_eq!(r.duty_factor.len(), 6);
        for leg in 0..6 {
            let share = trace.iter().filter(|t| t.contact[leg]).count() as f64 / trace.len() as f64;
            assert_eq!(r.duty_factor[leg], share, "leg {leg}");
        }
        // The tripod alternates: every healthy foot is on the ground part of the time only.
        assert!(
            r.duty_factor.iter().any(|&d| d > 0.2 && d < 0.95),
            "{:?}",
            r.duty_factor
        );
    }
    let mut c = reset_cfg();
    c.damage = vec![damage("LM", scope_sim::DamageKind::Missing, None)];
    assert_eq!(tripod_trial(c).0.duty_factor[4], 0.0);
}
