//! The quadruped and the terrains (issue 14, "Must hold"): the quadruped stands and trots, the
//! tripod walks on rough ground without faults, the same seed gives the same trials on every
//! terrain, and the continuous-mode recentring keeps the ground under the robot.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scope_sim::{
    BUILTIN_MODEL_XML, ConstantGait, Controller, PoseHistory, SimConfig, Simulator, Terrain,
    TraceRow, TrialMode, TrialResult, tripod_gait,
};

/// Random gait parameters each cycle, for any robot: phases in [−π, π], amplitudes in
/// [0, 0.5], offsets within ±0.4 rad of the middle of each joint's control range.
struct RandomGait {
    rng: ChaCha8Rng,
    mid: Vec<f64>,
}

impl RandomGait {
    fn new(seed: u64, sim: &Simulator) -> Self {
        let mid = sim
            .robot()
            .limits_rad
            .iter()
            .map(|[lo, hi]| 0.5 * (lo + hi))
            .collect();
        RandomGait {
            rng: ChaCha8Rng::seed_from_u64(seed),
            mid,
        }
    }
}

impl Controller for RandomGait {
    fn gait_params(&mut self, _h: &PoseHistory, out: &mut [f64]) {
        for (i, m) in self.mid.iter().enumerate() {
            out[3 * i] = self
                .rng
                .random_range(-std::f64::consts::PI..std::f64::consts::PI);
            out[3 * i + 1] = self.rng.random_range(0.0..0.5);
            out[3 * i + 2] = m + self.rng.random_range(-0.4..0.4);
        }
    }
}

fn quadruped(mode: TrialMode) -> SimConfig {
    SimConfig {
        model: Some("quadruped".into()),
        mode,
        ..SimConfig::default()
    }
}

fn on(terrain: &str, mode: TrialMode) -> SimConfig {
    SimConfig {
        terrain: Terrain::named(terrain).unwrap(),
        mode,
        ..SimConfig::default()
    }
}

#[test]
fn the_quadruped_is_built_in_with_four_legs_of_three_joints() {
    let s = Simulator::new(&quadruped(TrialMode::Reset)).unwrap();
    let r = s.robot();
    assert_eq!(r.legs, ["RH", "RF", "LH", "LF"]);
    assert_eq!(r.roles, ["hip", "thigh", "knee"]);
    assert_eq!((r.motors(), r.gait_params()), (12, 36));
    assert!(r.reset_when_tipped);
    assert!(r.gait("trot").is_some());
    // The Mantis is the default and does not reset when tipped (the paper's world).
    let m = Simulator::new(&SimConfig::default()).unwrap();
    assert!(!m.robot().reset_when_tipped && m.robot().legs.len() == 6);
}

#[test]
fn the_quadruped_stands_in_its_keyframe_for_a_15_s_trial() {
    let mut s = Simulator::new(&quadruped(TrialMode::Reset)).unwrap();
    let (p0, _) = s.body_pose();
    let mut hold = ConstantGait::hold(&s.joint_angles());
    let r = s.run_trial(&mut hold);
    assert_eq!(r.fault, None);
    assert!(!r.tipped_over, "{r:?}");
    // It sags a few millimetres under its own weight and does not creep.
    assert!(r.height_min_m > p0[2] - 0.02, "{r:?} from {}", p0[2]);
    assert!(r.distance_m < 0.02, "{r:?}");
}

#[test]
fn the_trot_walks_at_least_2_m_per_trial() {
    for mode in [TrialMode::Reset, TrialMode::Continuous] {
        let mut s = Simulator::new(&quadruped(mode)).unwrap();
        let mut trot = s.robot().named_gait("trot").unwrap();
        for k in 0..3 {
            let r = s.run_trial(&mut trot);
            assert!(
                r.fault.is_none() && !r.tipped_over && r.distance_m >= 2.0,
                "{mode:?} trial {k}: {r:?}"
            );
        }
    }
}

#[test]
fn the_tripod_walks_3_m_per_trial_on_rough_ground_without_faults() {
    for mode in [TrialMode::Reset, TrialMode::Continuous] {
        let mut s = Simulator::new(&on("rough", mode)).unwrap();
        for k in 0..4 {
            let r = s.run_trial(&mut tripod_gait());
            assert!(
                r.fault.is_none() && r.distance_m >= 3.0,
                "{mode:?} trial {k}: {r:?}"
            );
        }
        assert_eq!(s.faults(), 0);
    }
}

fn trials(cfg: &SimConfig, seed: u64, n: usize) -> (Vec<TrialResult>, Vec<TraceRow>) {
    let mut s = Simulator::new(cfg).unwrap();
    let mut c = RandomGait::new(seed, &s);
    let mut trace = Vec::new();
    let res = (0..n)
        .map(|_| s.run_trial_traced(&mut c, &mut trace))
        .collect();
    (res, trace)
}

#[test]
fn the_same_seed_gives_identical_trials_on_every_terrain() {
    let mut firsts = Vec::new();
    for t in ["flat", "rough", "slope", "steps"] {
        let cfg = SimConfig {
            trial_steps: 200,
            ..on(t, TrialMode::Continuous)
        };
        let (a, ta) = trials(&cfg, 11, 3);
        let (b, tb) = trials(&cfg, 11, 3);
        assert_eq!(a, b, "{t}");
        assert!(ta == tb, "{t}: the traces differ");
        let (c, _) = trials(&cfg, 12, 3);
        assert_ne!(a, c, "{t}: another seed, the same trials");
        firsts.push(a[0].distance_m);
    }
    // The ground matters: no two terrains give the same first trial.
    for i in 0..firsts.len() {
        for j in 0..i {
            assert_ne!(firsts[i], firsts[j], "{firsts:?}");
        }
    }
}

#[test]
fn continuous_walking_on_a_terrain_is_moved_back_by_whole_periods() {
    for t in ["rough", "slope", "steps"] {
        let cfg = on(t, TrialMode::Continuous);
        let terrain = cfg.terrain.clone();
        let mut s = Simulator::new(&cfg).unwrap();
        let mut trace = Vec::new();
        let mut shifted = 0;
        let mut last_end: Option<[f64; 3]> = None;
        for _ in 0..5 {
            let before = trace.len();
            s.run_trial_traced(&mut tripod_gait(), &mut trace);
            // The trial's first row is one control step after the move (a few cm of walking).
            let start = trace[before].body_pos;
            if let Some(end) = last_end {
                let d = [start[0] - end[0], start[1] - end[1], start[2] - end[2]];
                match terrain.recentre(end[0], end[1]) {
                    Some((dx, dy, dz)) => {
                        shifted += 1;
                        let off = [d[0] - dx, d[1] - dy, d[2] - dz];
                        assert!(
                            off.iter().all(|v| v.abs() < 0.1),
                            "{t}: {d:?} vs {dx} {dy} {dz}"
                        );
                        // The ground under the robot is the same after the move.
                        let under = |x: f64, y: f64| terrain.height_at(x, y);
                        assert!(
                            (under(end[0] + dx, end[1] + dy) - dz - under(end[0], end[1])).abs()
                                < 1e-9
                        );
                    }
                    None => assert!(d.iter().all(|v| v.abs() < 0.1), "{t}: moved by {d:?}"),
                }
            }
            last_end = Some(trace[trace.len() - 1].body_pos);
            // Never near an edge: the body stays within two periods of the origin.
            for r in &trace[before..] {
                assert!(
                    r.body_pos[0].abs() < 40.0 && r.body_pos[1].abs() < 40.0,
                    "{t}"
                );
            }
        }
        assert!(
            shifted >= 1,
            "{t}: 5 tripod trials (~55 m) were never moved back"
        );
        assert_eq!(s.faults(), 0, "{t}");
    }
}

#[test]
fn a_tipped_quadruped_starts_its_next_trial_from_the_keyframe() {
    // Random gaits tip the quadruped over within a few trials; each trial after a tip-over
    // starts upright (it is counted), unless the config turns the reset off.
    let mut s = Simulator::new(&quadruped(TrialMode::Continuous)).unwrap();
    let mut c = RandomGait::new(3, &s);
    let res: Vec<TrialResult> = (0..40).map(|_| s.run_trial(&mut c)).collect();
    let tipped_then_reset = res
        .windows(2)
        .filter(|w| w[0].tipped_over && w[1].tip_reset)
        .count();
    assert!(s.tip_resets() > 0, "no random gait tipped it in 40 trials");
    assert_eq!(
        s.tip_resets() as usize,
        res.iter().filter(|r| r.tip_reset).count()
    );
    assert!(tipped_then_reset > 0);
    let mut off = Simulator::new(&SimConfig {
        reset_when_tipped: Some(false),
        ..quadruped(TrialMode::Continuous)
    })
    .unwrap();
    let mut c = RandomGait::new(3, &off);
    for _ in 0..40 {
        assert!(!off.run_trial(&mut c).tip_reset);
    }
    assert_eq!(off.tip_resets(), 0);
}

#[test]
fn a_users_model_file_gets_the_terrain_and_bad_terrains_are_named() {
    let dir = std::env::temp_dir().join(format!("scope-terrain-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("robot.xml");
    std::fs::write(&path, BUILTIN_MODEL_XML).unwrap();
    let by_file = SimConfig {
        model: Some(path.clone()),
        trial_steps: 100,
        ..on("rough", TrialMode::Reset)
    };
    let builtin = SimConfig {
        trial_steps: 100,
        ..on("rough", TrialMode::Reset)
    };
    let a = Simulator::new(&by_file)
        .unwrap()
        .run_trial(&mut tripod_gait());
    let b = Simulator::new(&builtin)
        .unwrap()
        .run_trial(&mut tripod_gait());
    assert_eq!(a, b);

    // No ground geom to replace: a one-line error naming the terrain.
    let no_ground = BUILTIN_MODEL_XML.replace("name=\"ground\"", "name=\"floor\"");
    let p2 = dir.join("no-ground.xml");
    std::fs::write(&p2, no_ground).unwrap();
    let e = Simulator::new(&SimConfig {
        model: Some(p2),
        ..on("steps", TrialMode::Reset)
    })
    .err()
    .expect("a model without a ground geom cannot take a terrain")
    .to_string();
    assert!(
        e.contains("sim.terrain = steps") && e.contains("ground") && !e.contains('\n'),
        "{e}"
    );

    let bad = SimConfig {
        terrain: Terrain::Rough {
            amplitude_m: -0.1,
            wavelength_m: 1.5,
            seed: 1,
            contact: scope_sim::RoughContact::Planes,
        },
        ..SimConfig::default()
    };
    let e = bad.validate().unwrap_err().to_string();
    assert!(
        e.contains("terrain.amplitude_m") && e.contains("-0.1"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn terrains_read_from_toml_and_flat_is_not_written() {
    let cfg: SimConfig = toml::from_str("[terrain]\nkind = \"steps\"\nheight_m = 0.05\n").unwrap();
    assert_eq!(
        cfg.terrain,
        Terrain::Steps {
            height_m: 0.05,
            depth_m: 1.0
        }
    );
    assert!(toml::from_str::<SimConfig>("[terrain]\nkind = \"lava\"\n").is_err());
    assert!(toml::from_str::<SimConfig>("[terrain]\nkind = \"rough\"\nheight = 1\n").is_err());
    // A flat config serialises as before terrains existed (its hash is unchanged).
    let text = toml::to_string(&SimConfig::default()).unwrap();
    assert!(
        !text.contains("terrain") && !text.contains("reset_when_tipped"),
        "{text}"
    );
    let rough = toml::to_string(&on("rough", TrialMode::Continuous)).unwrap();
    let back: SimConfig = toml::from_str(&rough).unwrap();
    assert_eq!(back.terrain, Terrain::named("rough").unwrap());
}

/// The rough surface at its default sizes, touched through contact planes or a heightfield.
fn rough(contact: scope_sim::RoughContact, amplitude_m: f64) -> Terrain {
    Terrain::Rough {
        amplitude_m,
        wavelength_m: 1.5,
        seed: 1,
        contact,
    }
}

#[test]
fn feet_on_rough_ground_rest_on_the_surface_itself_through_their_contact_planes() {
    use scope_sim::RoughContact::{Heightfield, Planes};
    // The gaps between the feet in contact and the ground below them (centre height − ground
    // height − radius): on flat ground they are the contacts' softness under load.
    let gaps = |model: Option<&str>, terrain: Terrain| {
        let cfg = SimConfig {
            model: model.map(Into::into),
            mode: TrialMode::Reset,
            terrain,
            ..SimConfig::default()
        };
        let mut sim = Simulator::new(&cfg).unwrap();
        let radii = sim.foot_radii();
        let jpl = sim.robot().joints_per_leg();
        let mut trace: Vec<TraceRow> = Vec::new();
        let mut g = RandomGait::new(5, &sim);
        let r = sim.run_trial_traced(&mut g, &mut trace);
        assert_eq!(r.fault, None, "{model:?}");
        let mut out = Vec::new();
        for row in &trace {
            for (leg, &c) in row.contact.iter().enumerate() {
                if c {
                    let f = row.points[(jpl + 1) * leg + jpl];
                    out.push(f[2] - cfg.terrain.height_at(f[0], f[1]) - radii[leg]);
                }
            }
        }
        assert!(out.len() > 100, "{}", out.len());
        // The 1st, 50th and 99th percentiles: a single hard impact is chaotic, the spread is not.
        out.sort_by(f64::total_cmp);
        let q = |p: f64| out[((out.len() - 1) as f64 * p).round() as usize];
        (q(0.01), q(0.5), q(0.99))
    };
    for model in [None, Some("quadruped")] {
        let (flat_lo, flat_mid, flat_hi) = gaps(model, Terrain::Flat);
        let (lo, mid, hi) = gaps(model, rough(Planes, 0.1));
        // Every foot in contact rests on the analytic surface: as deep into it as into flat
        // ground (within 1 cm at the 1st percentile, 3 mm at the median), and no higher above
        // it than a 25° tangent plane puts a sphere's centre (r/cos 25° − r < 1.5 cm).
        assert!(
            (lo - flat_lo).abs() < 0.01,
            "{model:?}: q01 {lo} vs flat {flat_lo}"
        );
        assert!(
            (mid - flat_mid).abs() < 0.003,
            "{model:?}: median {mid} vs flat {flat_mid}"
        );
        assert!(
            hi < flat_hi + 0.015,
            "{model:?}: q99 {hi} vs flat {flat_hi}"
        );
    }
    // The same walk on the heightfield of the same surface: within 2% (the heightfield
    // interpolates between grid points; docs/robustness.md has the comparison).
    let walk = |contact| {
        let cfg = SimConfig {
            mode: TrialMode::Reset,
            terrain: rough(contact, 0.08),
            ..SimConfig::default()
        };
        Simulator::new(&cfg).unwrap().run_trial(&mut tripod_gait())
    };
    let (p, h) = (walk(Planes), walk(Heightfield));
    assert!(
        (p.distance_m - h.distance_m).abs() < 0.02 * h.distance_m,
        "{} vs {}",
        p.distance_m,
        h.distance_m
    );
}

#[test]
fn pyramids_climb_or_descend_whichever_way_the_robot_walks() {
    for kind in ["slope-up", "slope-down", "steps-up", "steps-down"] {
        let t = Terrain::at_level(kind, 5).unwrap();
        assert!(t.is_pyramid());
        // Flat platform, then the same height at the same distance in every direction.
        assert_eq!(t.height_at(2.4, -2.4), 0.0);
        let (a, b, c) = (
            t.height_at(6.0, 1.0),
            t.height_at(-1.0, -6.0),
            t.height_at(3.0, 6.0),
        );
        assert!(a == b && b == c && a != 0.0, "{kind}: {a} {b} {c}");
        assert_eq!(a > 0.0, kind.ends_with("-up"), "{kind}");
        let cfg = SimConfig {
            mode: TrialMode::Reset,
            terrain: t.clone(),
            ..SimConfig::default()
        };
        let mut trace = Vec::new();
        let r = Simulator::new(&cfg)
            .unwrap()
            .run_trial_traced(&mut tripod_gait(), &mut trace);
        assert_eq!(r.fault, None, "{kind}");
        // The body follows the ground: its height above the surface under it stays within the
        // Mantis's standing range (not 1 m below the origin's level, as a fault check against
        // z = 0 would have it).
        let last = trace.last().unwrap();
        let above = last.body_pos[2] - t.height_at(last.body_pos[0], last.body_pos[1]);
        assert!(above > 0.2 && above < 1.0, "{kind}: {above}");
        // In continuous mode a pyramid is refused (it does not repeat).
        let bad = SimConfig {
            mode: TrialMode::Continuous,
            ..cfg
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("sim.terrain.kind") && e.contains("reset"), "{e}");
    }
}

#[test]
fn a_trace_or_a_restore_does_not_change_a_trial_on_any_ground() {
    let grounds = [
        Terrain::Flat,
        Terrain::named("rough").unwrap(),
        Terrain::named("slope").unwrap(),
        Terrain::named("steps").unwrap(),
        Terrain::at_level("slope-up", 5).unwrap(),
        Terrain::at_level("slope-down", 5).unwrap(),
        Terrain::at_level("steps-up", 5).unwrap(),
    ];
    for terrain in grounds {
        let cfg = SimConfig {
            mode: TrialMode::Reset,
            trial_steps: 150,
            terrain: terrain.clone(),
            ..SimConfig::default()
        };
        let plain = Simulator::new(&cfg).unwrap().run_trial(&mut tripod_gait());
        let mut trace = Vec::new();
        let traced = Simulator::new(&cfg)
            .unwrap()
            .run_trial_traced(&mut tripod_gait(), &mut trace);
        assert_eq!(plain, traced, "{terrain:?}");
    }
    // Continuous mode on rough ground: a restored simulator continues as the original does.
    let cfg = SimConfig {
        trial_steps: 150,
        terrain: Terrain::named("rough").unwrap(),
        ..SimConfig::default()
    };
    let mut a = Simulator::new(&cfg).unwrap();
    a.run_trial(&mut tripod_gait());
    let snap = a.snapshot();
    let next = a.run_trial(&mut tripod_gait());
    let mut b = Simulator::new(&cfg).unwrap();
    b.restore(&snap).unwrap();
    assert_eq!(b.run_trial(&mut tripod_gait()), next);
}

/// `sim.damage` on the quadruped, by its own leg names (docs/robots.md: legs are named by their
/// foot geoms): a missing leg never touches the ground and changes the trot's distance, an
/// unpowered and a shortened one change it too, and the Mantis's names are refused with the
/// quadruped's.
#[test]
fn damage_works_on_the_quadruped_by_its_leg_names() {
    use scope_sim::{Damage, DamageKind};
    let trot_trial = |damage: Vec<Damage>| {
        let cfg = SimConfig {
            damage,
            ..quadruped(TrialMode::Reset)
        };
        let mut s = Simulator::new(&cfg).unwrap();
        let mut trot = s.robot().named_gait("trot").unwrap();
        let mut trace = Vec::new();
        let r = s.run_trial_traced(&mut trot, &mut trace);
        (r, trace)
    };
    let hurt = |leg: &str, kind, fraction| {
        vec![Damage {
            leg: leg.into(),
            kind,
            fraction,
        }]
    };
    let (base, base_trace) = trot_trial(vec![]);
    // RF is the quadruped's leg 1.
    assert!(base_trace.iter().filter(|t| t.contact[1]).count() > 50);
    let (missing, trace) = trot_trial(hurt("RF", DamageKind::Missing, None));
    assert_eq!(missing.fault, None, "{missing:?}");
    assert!(trace.iter().all(|t| !t.contact[1]));
    // Its duty factor is 0 where the healthy leg's is not (the trot cannot carry a
    // three-legged quadruped: it tips over, as it does not with four legs).
    assert_eq!(missing.duty_factor[1], 0.0);
    assert!(base.duty_factor[1] > 0.1, "{base:?}");
    assert!(!base.tipped_over && missing.tipped_over, "{missing:?}");
    assert_ne!(missing.distance_m, base.distance_m);
    for (kind, fraction) in [
        (DamageKind::Unpowered, None),
        (DamageKind::Locked, None),
        (DamageKind::Shortened, Some(0.5)),
    ] {
        let (r, _) = trot_trial(hurt("LH", kind, fraction));
        assert_eq!(r.fault, None, "{kind:?}: {r:?}");
        assert_ne!(r.distance_m, base.distance_m, "{kind:?}");
    }
    let cfg = SimConfig {
        damage: hurt("RM", DamageKind::Missing, None),
        ..quadruped(TrialMode::Reset)
    };
    let msg = Simulator::new(&cfg).err().unwrap().to_string();
    assert!(
        msg.contains("sim.damage.leg = \"RM\"") && msg.contains("RH, RF, LH, LF"),
        "{msg}"
    );
}
