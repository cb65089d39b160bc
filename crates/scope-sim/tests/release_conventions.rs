//! The release's three conventions (`sim.coxa_sign`, `sim.window`, `sim.history_layout`), each
//! pinned to what the authors' code does (their Webots model, `mantis.py`'s message loop,
//! `supervisor.py`'s measurement, `SCOPE.py`'s history), not to our own output.

use std::cell::RefCell;
use std::rc::Rc;

use scope_sim::{
    Controller, CoxaSign, HistoryLayout, PoseHistory, SimConfig, Simulator, TraceRow, TrialMode,
    Window,
};

/// Motor order RPC RPF RPT RMC RMF RMT RAC RAF RAT LPC LPF LPT LMC LMF LMT LAC LAF LAT.
const RPC: usize = 0;
const RAC: usize = 6;
const LPC: usize = 9;
const LMC: usize = 12;
const LAC: usize = 15;
const LEFT_COXAE: [usize; 3] = [LPC, LMC, LAC];

fn release_sign() -> SimConfig {
    SimConfig {
        coxa_sign: CoxaSign::Release,
        ..SimConfig::default()
    }
}

#[test]
fn the_home_pose_reads_as_the_webots_model_under_the_release_sign() {
    // mantis_robot.txt: every coxa hinge about +z; RPC −0.6, RAC +0.6, LAC −0.6, LPC +0.6.
    let rel = Simulator::new(&release_sign()).unwrap().joint_angles();
    let ours = Simulator::new(&SimConfig::default())
        .unwrap()
        .joint_angles();
    assert!((rel[RPC] + 0.6).abs() < 1e-12 && (rel[RAC] - 0.6).abs() < 1e-12);
    assert!((rel[LAC] + 0.6).abs() < 1e-12, "LAC {}", rel[LAC]);
    assert!((rel[LPC] - 0.6).abs() < 1e-12, "LPC {}", rel[LPC]);
    assert_eq!(rel[LMC], 0.0);
    // The mirrored model reads the left coxae the other way; every other joint the same.
    for i in 0..18 {
        let s = if LEFT_COXAE.contains(&i) { -1.0 } else { 1.0 };
        assert_eq!(rel[i], s * ours[i], "motor {i}");
    }
    assert_eq!(
        Simulator::new(&release_sign()).unwrap().robot().joint_sign,
        (0..18)
            .map(|i| if LEFT_COXAE.contains(&i) { -1.0 } else { 1.0 })
            .collect::<Vec<_>>()
    );
}

/// The foot's x (forward) relative to the torso's, before and after a +0.1 rad step on one
/// coxa's target held for a second (relative: a stance foot on friction 12 moves the body).
fn foot_x_after_a_positive_coxa_command(cfg: &SimConfig, motor: usize) -> (f64, f64) {
    let mut sim = Simulator::new(cfg).unwrap();
    let leg = motor / 3;
    let rel = |sim: &mut Simulator| sim.foot_positions()[leg][0] - sim.body_pose().0[0];
    let before = rel(&mut sim);
    let mut t = sim.joint_angles();
    t[motor] += 0.1;
    sim.set_targets(&t);
    assert!(sim.hold(30).is_none());
    (before, rel(&mut sim))
}

#[test]
fn a_positive_left_coxa_command_swings_the_foot_backward_under_the_release_sign() {
    for m in LEFT_COXAE {
        let (b, a) = foot_x_after_a_positive_coxa_command(&release_sign(), m);
        assert!(a < b - 0.02, "release, motor {m}: foot x {b} -> {a}");
        let (b, a) = foot_x_after_a_positive_coxa_command(&SimConfig::default(), m);
        assert!(a > b + 0.02, "mirrored, motor {m}: foot x {b} -> {a}");
    }
    // The right side is the same in both: forward.
    let (b, a) = foot_x_after_a_positive_coxa_command(&release_sign(), RAC);
    assert!(a > b + 0.02, "release, RAC: foot x {b} -> {a}");
}

/// A policy that depends on the whole history: p = base + 0.05·tanh(W·vec(X)), W fixed.
struct Linear {
    base: Vec<f64>,
    w: Vec<f64>,
}

impl Linear {
    // 0.7071 is an arbitrary step of the weights' sine, not 1/√2 (kept: the weights are the
    // test's data).
    #[allow(clippy::approx_constant)]
    fn new(base: &[f64], inputs: usize) -> Linear {
        let w = (0..base.len() * inputs)
            .map(|k| (k as f64 * 0.7071).sin() * 1e-3)
            .collect();
        Linear {
            base: base.to_vec(),
            w,
        }
    }

    fn eval(&self, x: &[f64], out: &mut [f64]) {
        for (k, o) in out.iter_mut().enumerate() {
            let row = &self.w[k * x.len()..(k + 1) * x.len()];
            let s: f64 = row.iter().zip(x).map(|(w, v)| w * v).sum();
            *o = self.base[k] + 0.05 * s.tanh();
        }
    }
}

impl Controller for Linear {
    fn gait_params(&mut self, h: &PoseHistory, out: &mut [f64]) {
        self.eval(h.as_slice(), out)
    }
}

/// The same policy run on the mirrored model: it sees the left coxa readings negated back (what
/// the release's robot reads) and its left coxa commands are negated (offset and amplitude:
/// −(o + a·sin φ) = (−o) + (−a)·sin φ).
struct NegLeft(Linear);

impl Controller for NegLeft {
    fn gait_params(&mut self, h: &PoseHistory, out: &mut [f64]) {
        let mut x = h.as_slice().to_vec();
        let cols = h.cols();
        for leg in 3..6 {
            for f in 0..h.frames() {
                for c in 0..3 {
                    let i = leg * cols + f * h.frame_cols() + c;
                    x[i] = -x[i];
                }
            }
        }
        self.0.eval(&x, out);
        for m in LEFT_COXAE {
            out[3 * m + 1] = -out[3 * m + 1];
            out[3 * m + 2] = -out[3 * m + 2];
        }
    }
}

#[test]
fn a_trajectory_under_the_release_sign_is_the_mirrored_one_with_left_coxae_negated() {
    let rel_cfg = release_sign();
    let mut rel = Simulator::new(&rel_cfg).unwrap();
    let mut ours = Simulator::new(&SimConfig::default()).unwrap();
    // The tripod in the release's convention (the model's gait converted at load).
    let base = rel.robot().gait("tripod").unwrap().to_vec();
    let inputs = rel.history().as_slice().len();
    let mut a = Linear::new(&base, inputs);
    let mut b = NegLeft(Linear::new(&base, inputs));
    let (mut ta, mut tb): (Vec<TraceRow>, Vec<TraceRow>) = (Vec::new(), Vec::new());
    for _ in 0..3 {
        let ra = rel.run_trial_traced(&mut a, &mut ta);
        let rb = ours.run_trial_traced(&mut b, &mut tb);
        // Bit for bit: the same physics, so the same distances, heights, clamps and contacts.
        assert_eq!(ra, rb);
    }
    assert_eq!(ta.len(), 3 * 470);
    for (x, y) in ta.iter().zip(&tb) {
        assert_eq!(x.body_pos, y.body_pos, "step {}", x.step);
        assert_eq!(x.body_quat, y.body_quat, "step {}", x.step);
        for i in 0..18 {
            let s = if LEFT_COXAE.contains(&i) { -1.0 } else { 1.0 };
            assert_eq!(x.q[i], s * y.q[i], "step {} motor {i}", x.step);
        }
    }
    // The history the release's controller saw differs from ours exactly in the left coxae.
    let (ha, hb) = (rel.history(), ours.history());
    assert_ne!(ha.as_slice(), hb.as_slice());
    let cols = ha.cols();
    for (i, (u, v)) in ha.as_slice().iter().zip(hb.as_slice()).enumerate() {
        let (leg, c) = (i / cols, (i % cols) % ha.frame_cols());
        let s = if leg >= 3 && c < 3 { -1.0 } else { 1.0 };
        assert_eq!(*u, s * v, "X entry {i}");
    }
}

#[test]
fn the_release_history_is_what_scope_py_builds() {
    // SCOPE.py's construct_input, step by step: a queue of 49 zero frames; each call pops the
    // oldest, inserts the new frame in front, and concatenates [frame] + queue.
    let (legs, fc) = (6, 9);
    let mut queue: std::collections::VecDeque<Vec<f64>> =
        (0..49).map(|_| vec![0.0; legs * fc]).collect();
    let mut h = PoseHistory::with_layout(legs, fc, 50, HistoryLayout::Release);
    assert_eq!(h.frames(), 50);
    for t in 0..60 {
        let frame: Vec<f64> = (0..legs * fc).map(|i| (t * 100 + i) as f64 + 0.5).collect();
        queue.pop_back();
        queue.push_front(frame.clone());
        let full: Vec<&Vec<f64>> = std::iter::once(&frame).chain(queue.iter()).collect();
        assert_eq!(full.len(), 50);
        h.push_frame(&frame);
        // Row = leg, columns frame-major: X[leg, 9k + c] = full[k][leg·9 + c].
        for leg in 0..legs {
            for (k, f) in full.iter().enumerate() {
                for c in 0..fc {
                    assert_eq!(
                        h.get(leg, fc * k + c),
                        f[leg * fc + c],
                        "t {t} leg {leg} k {k}"
                    );
                }
            }
        }
        // The newest frame twice.
        for leg in 0..legs {
            for c in 0..fc {
                assert_eq!(h.get(leg, c), h.get(leg, fc + c));
            }
        }
    }
}

fn handover() -> SimConfig {
    SimConfig {
        window: Window::Handover,
        ..SimConfig::default()
    }
}

/// A tripod that marks its decisions: phase offset of motor 0 = `id`·1e-3, and a shared log of
/// (controller id, simulation time) per decision.
struct Marked {
    id: usize,
    base: Vec<f64>,
    log: Rc<RefCell<Vec<(usize, f64)>>>,
    clock: Rc<RefCell<f64>>,
}

impl Controller for Marked {
    fn gait_params(&mut self, _: &PoseHistory, out: &mut [f64]) {
        out.copy_from_slice(&self.base);
        out[0] += self.id as f64 * 1e-3;
        self.log.borrow_mut().push((self.id, *self.clock.borrow()));
    }
}

fn marker(row: &TraceRow, base0: f64) -> usize {
    ((row.params[0] - base0) / 1e-3).round() as usize
}

#[test]
fn a_handover_window_spans_490_steps_and_starts_with_the_predecessors_decision() {
    let cfg = handover();
    assert_eq!(cfg.window_steps(), 490);
    let mut sim = Simulator::new(&cfg).unwrap();
    let base = sim.robot().gait("tripod").unwrap().to_vec();
    let log = Rc::new(RefCell::new(Vec::new()));
    let clock = Rc::new(RefCell::new(0.0));
    let mut trace = Vec::new();
    let mut results = Vec::new();
    for id in 0..4 {
        let mut c = Marked {
            id,
            base: base.clone(),
            log: log.clone(),
            clock: clock.clone(),
        };
        results.push(sim.run_trial_traced(&mut c, &mut trace));
    }
    let rows = |k: u64| trace.iter().filter(|r| r.trial == k).collect::<Vec<_>>();
    // supervisor.py measures TRIAL_STEPS = 470 steps after sending the first chromosome; from
    // then on a measurement waits for the robot's next cycle boundary (mantis.py checks its
    // messages once per 1 + GAIT_STEPS = 98 steps): five whole cycles, 490 steps.
    assert_eq!(rows(0).len(), 470);
    for k in 1..4 {
        let r = rows(k);
        assert_eq!(r.len(), 490, "window {k}");
        assert_eq!(
            r.iter().map(|x| x.step).collect::<Vec<_>>(),
            (0..490).collect::<Vec<_>>()
        );
    }
    let b0 = base[0];
    // Window 0: its genome decides from step 0 (the cycle starts with the trial).
    assert!(rows(0).iter().all(|r| marker(r, b0) == 0));
    for k in 1..4u64 {
        let r = rows(k);
        // The window starts 20 steps before a cycle boundary (470 = 4·98 + 78); the read step
        // at its step 20 is the robot's first after it answered the end-of-trial message, so
        // the decision there is still the predecessor's, and the new genome's first is at the
        // next boundary, step 118: 119 of the 490 steps run on the predecessor's parameters.
        for (s, row) in r.iter().enumerate() {
            let want = if s <= 117 { k - 1 } else { k };
            assert_eq!(marker(row, b0) as u64, want, "window {k} step {s}");
        }
        // The fitness is the displacement between successive measurements.
        let end_prev = rows(k - 1).last().unwrap().body_pos;
        let end = r.last().unwrap().body_pos;
        let (dx, dy) = (end[0] - end_prev[0], end[1] - end_prev[1]);
        assert_eq!(results[k as usize].displacement_m, [dx, dy]);
        assert_eq!(results[k as usize].distance_m, (dx * dx + dy * dy).sqrt());
    }
    // Five decisions per window after the first: one by the predecessor, four by its own.
    let ids: Vec<usize> = log.borrow().iter().map(|(i, _)| *i).collect();
    assert_eq!(
        ids,
        [
            vec![0; 5],
            vec![0, 1, 1, 1, 1],
            vec![1, 2, 2, 2, 2],
            vec![2, 3, 3, 3, 3],
            vec![3],
        ]
        .concat()
    );
}

#[test]
fn a_handover_run_resumes_from_a_snapshot_bit_identically() {
    let cfg = SimConfig {
        coxa_sign: CoxaSign::Release,
        history_layout: HistoryLayout::Release,
        ..handover()
    };
    let mut a = Simulator::new(&cfg).unwrap();
    let inputs = a.history().as_slice().len();
    let base = a.robot().gait("tripod").unwrap().to_vec();
    let mut c = Linear::new(&base, inputs);
    a.run_trial(&mut c);
    a.run_trial(&mut c);
    let snap = a.snapshot();
    assert!(snap.handover.is_some());
    // Through JSON, as a checkpoint stores it.
    let snap: scope_sim::SimSnapshot =
        serde_json::from_str(&serde_json::to_string(&snap).unwrap()).unwrap();
    let ra: Vec<_> = (0..2).map(|_| a.run_trial(&mut c)).collect();
    let mut b = Simulator::new(&cfg).unwrap();
    b.restore(&snap).unwrap();
    let rb: Vec<_> = (0..2).map(|_| b.run_trial(&mut c)).collect();
    assert_eq!(ra, rb);
}

#[test]
fn the_handover_window_is_refused_where_it_has_no_meaning() {
    let cfg = SimConfig {
        mode: TrialMode::Reset,
        ..handover()
    };
    let err = Simulator::new(&cfg).err().unwrap().to_string();
    assert!(
        err.contains("window") && err.contains("continuous") && !err.contains('\n'),
        "{err}"
    );
    let mut sim = Simulator::new(&handover()).unwrap();
    let p = sim.robot().gait("tripod").unwrap().to_vec();
    let err = sim.step_trial(&p).unwrap_err().to_string();
    assert!(err.contains("window"), "{err}");
}

#[test]
fn the_release_sign_is_refused_on_a_robot_whose_coxae_are_not_vertical() {
    // The quadruped's first joints are hip abduction hinges about the body's long axis.
    let cfg = SimConfig {
        model: Some("quadruped".into()),
        ..release_sign()
    };
    let e = Simulator::new(&cfg).err().unwrap().to_string();
    assert!(
        e.contains("coxa_sign") && e.contains("RH_hip") && !e.contains('\n'),
        "{e}"
    );
}
