//! Sweeps model variants: hold the keyframe for 5 s, then a tripod trial.
use scope_sim::{BUILTIN_MODEL_XML, ConstantGait, SimConfig, Simulator, TrialMode, tripod_gait};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // args: dt, then pairs "from=>to" replacements in the XML
    let dt: f64 = args[0].parse().unwrap();
    let mut xml = BUILTIN_MODEL_XML.to_string();
    for rep in &args[1..] {
        let (a, b) = rep.split_once("=>").unwrap();
        assert!(xml.contains(a), "{a} not in xml");
        xml = xml.replace(a, b);
    }
    let path = format!("/tmp/scope-sim-sweep-{}.xml", std::process::id());
    std::fs::write(&path, xml).unwrap();
    let cfg = SimConfig {
        physics_dt_s: dt,
        model: Some(path.clone().into()),
        trial_steps: 156,
        mode: TrialMode::Continuous,
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(&cfg).unwrap();
    let key = sim.joint_angles();
    let r = sim.run_trial(&mut ConstantGait::hold(&key));
    let mut zs = Vec::new();
    for _ in 0..32 {
        sim.hold(1);
        zs.push(sim.body_pose().0[2]);
    }
    let (lo, hi) = zs
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &z| (a.min(z), b.max(z)));
    println!(
        "hold 5 s: z [{:.3}, {:.3}] fault {:?}; next 1 s: z in [{lo:.4}, {hi:.4}]",
        r.height_min_m, r.height_max_m, r.fault
    );
    let cfg = SimConfig {
        mode: TrialMode::Reset,
        trial_steps: 470,
        ..cfg
    };
    let mut sim = Simulator::new(&cfg).unwrap();
    let mut times = Vec::new();
    let mut r = sim.run_trial(&mut tripod_gait());
    for _ in 0..7 {
        let t0 = cpu_ns();
        r = sim.run_trial(&mut tripod_gait());
        times.push(std::time::Duration::from_nanos(cpu_ns() - t0));
    }
    times.sort();
    let el = times[3];
    println!(
        "tripod: dist {:.3} z [{:.3}, {:.3}] rate {} lim {} fault {:?}  {:.1} ms",
        r.distance_m,
        r.height_min_m,
        r.height_max_m,
        r.rate_clamps,
        r.limit_clamps,
        r.fault,
        el.as_secs_f64() * 1e3
    );
    let _ = std::fs::remove_file(path);
}

/// CPU time of this thread in ns (not wall time, so other load on the machine matters less).
fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}
