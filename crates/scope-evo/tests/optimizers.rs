//! The [`Optimizer`] contract, checked for all four optimisers through [`AnyOptimizer`]:
//! generation numbering, pending batches, rejected tells, determinism, bit-identical
//! resumption through serde (including mid-run with a batch pending), corrupt states, and the
//! SSGA behaving through the trait exactly as through its inherent API.

use scope_evo::{
    Algorithm, AnyOptimizer, Cmaes, EsConfig, EvoError, GaConfig, Optimizer, SepCmaes, Snes,
    SteadyStateGa, run_optimizer, run_sync,
};

/// Maximised: the negative sphere around (0.5, …, 0.5).
fn fitness(g: &[f64]) -> f64 {
    -g.iter().map(|x| (x - 0.5) * (x - 0.5)).sum::<f64>()
}

fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap()
}

fn new(a: Algorithm, n: usize, seed: u64) -> AnyOptimizer {
    let ga = GaConfig {
        population: 20,
        mutation_rate: 0.2,
        ..GaConfig::default()
    };
    AnyOptimizer::new(a, &ga, &EsConfig::default(), n, seed).unwrap()
}

/// Tells batches until `generation() == g`, returning every batch asked.
fn run(opt: &mut AnyOptimizer, g: u64) -> Vec<scope_evo::Batch> {
    let mut log = Vec::new();
    while !opt.is_initialised() || opt.generation() < g {
        let b = opt.ask().unwrap();
        let f: Vec<f64> = b.genomes.iter().map(|x| fitness(x)).collect();
        opt.tell(&f).unwrap();
        log.push(b);
    }
    log
}

#[test]
fn generations_are_numbered_like_the_ssga() {
    for a in Algorithm::FITNESS_ONLY {
        let mut opt = new(a, 6, 1);
        assert!(!opt.is_initialised());
        assert_eq!((opt.generation(), opt.evaluations()), (0, 0));
        let log = run(&mut opt, 5);
        // The caller's loop ran batches 0..=5.
        let numbers: Vec<u64> = log.iter().map(|b| b.generation).collect();
        assert_eq!(numbers, vec![0, 1, 2, 3, 4, 5], "{a}");
        assert!(opt.is_initialised());
        assert_eq!(opt.generation(), 5);
        let evals: u64 = log.iter().map(|b| b.genomes.len() as u64).sum();
        assert_eq!(opt.evaluations(), evals, "{a}");
        if a != Algorithm::Ssga {
            // λ = 4 + ⌊3 ln 6⌋ = 9 every generation.
            assert!(log.iter().all(|b| b.genomes.len() == 9), "{a}");
        }
        assert!(log.iter().flat_map(|b| &b.genomes).all(|g| g.len() == 6));
        // After batch 0 only: initialised, generation 0.
        let mut opt = new(a, 6, 1);
        run(&mut opt, 0);
        assert!(opt.is_initialised() && opt.generation() == 0, "{a}");
    }
}

#[test]
fn ask_twice_is_the_same_batch_and_consumes_nothing() {
    for a in Algorithm::FITNESS_ONLY {
        let mut opt = new(a, 5, 2);
        for _ in 0..3 {
            let first = opt.ask().unwrap();
            let snapshot = json(&opt);
            let again = opt.ask().unwrap();
            assert_eq!(first, again, "{a}");
            assert_eq!(
                json(&opt),
                snapshot,
                "{a}: a repeated ask changed the state"
            );
            let f: Vec<f64> = first.genomes.iter().map(|x| fitness(x)).collect();
            opt.tell(&f).unwrap();
        }
    }
}

#[test]
fn rejected_tells_leave_the_state_unchanged() {
    for a in Algorithm::FITNESS_ONLY {
        let mut opt = new(a, 5, 3);
        assert_eq!(opt.tell(&[1.0]).unwrap_err(), EvoError::NotAsked, "{a}");
        run(&mut opt, 2);
        assert_eq!(opt.tell(&[1.0]).unwrap_err(), EvoError::NotAsked, "{a}");
        let b = opt.ask().unwrap();
        let before = opt.clone();
        let text = json(&opt);
        let k = b.genomes.len();
        assert_eq!(
            opt.tell(&vec![0.0; k + 1]).unwrap_err(),
            EvoError::FitnessCount {
                expected: k,
                got: k + 1
            }
        );
        let mut f = vec![0.0; k];
        f[1] = f64::NAN;
        assert_eq!(opt.tell(&f).unwrap_err(), EvoError::NanFitness { index: 1 });
        assert_eq!(opt, before, "{a}");
        assert_eq!(json(&opt), text, "{a}");
        assert_eq!(opt.ask().unwrap(), b, "{a}: the batch is still pending");
        // ±∞ are valid fitness values (the worst and the best).
        f[1] = f64::NEG_INFINITY;
        f[0] = f64::INFINITY;
        opt.tell(&f).unwrap();
        assert_eq!(opt.generation(), 3);
    }
}

#[test]
fn same_seed_same_run_other_seed_other_run() {
    for a in Algorithm::FITNESS_ONLY {
        let (mut x, mut y, mut z) = (new(a, 7, 5), new(a, 7, 5), new(a, 7, 6));
        let (lx, ly, lz) = (run(&mut x, 30), run(&mut y, 30), run(&mut z, 30));
        assert_eq!(lx, ly, "{a}");
        assert_eq!(json(&x), json(&y), "{a}");
        assert_ne!(lx, lz, "{a}");
    }
}

/// Serialise/deserialise at generation `cut` (with the next batch pending if `pending`), then
/// continue to `total`: the batches and the final state (byte for byte) must equal an
/// uninterrupted run's.
fn check_resume(a: Algorithm, n: usize, cut: u64, total: u64, pending: bool) {
    let mut straight = new(a, n, 77);
    let log_straight = run(&mut straight, total);

    let mut first = new(a, n, 77);
    let mut log = run(&mut first, cut);
    if pending {
        let asked = first.ask().unwrap();
        let text = json(&first);
        drop(first);
        let mut resumed: AnyOptimizer = serde_json::from_str(&text).unwrap();
        assert_eq!(resumed.ask().unwrap(), asked, "{a}");
        log.extend(run(&mut resumed, total));
        assert_eq!(log, log_straight, "{a}");
        assert_eq!(json(&resumed), json(&straight), "{a}");
        assert_eq!(resumed, straight, "{a}");
    } else {
        let text = json(&first);
        drop(first);
        let mut resumed: AnyOptimizer = serde_json::from_str(&text).unwrap();
        log.extend(run(&mut resumed, total));
        assert_eq!(log, log_straight, "{a}");
        assert_eq!(json(&resumed), json(&straight), "{a}");
    }
}

#[test]
fn serde_round_trip_continues_bit_identically() {
    for a in Algorithm::FITNESS_ONLY {
        for (cut, pending) in [(0, false), (0, true), (17, false), (17, true)] {
            check_resume(a, 8, cut, 60, pending);
        }
        // Before batch 0 is even told.
        let mut straight = new(a, 8, 77);
        let log_straight = run(&mut straight, 10);
        let mut first = new(a, 8, 77);
        first.ask().unwrap();
        let mut resumed: AnyOptimizer = serde_json::from_str(&json(&first)).unwrap();
        assert_eq!(run(&mut resumed, 10), log_straight, "{a}");
    }
}

#[test]
fn cmaes_resumes_mid_run_with_a_pending_batch_and_lazy_eigen_updates() {
    // n = 100 makes the eigendecomposition lazy (when 1/(10 n (c1 + cmu)) ≈ 1.2 generations
    // have passed, i.e. every second generation), so some cuts fall between decompositions,
    // where B and D are older than C.
    let cfg = EsConfig {
        x0: 1.0,
        sigma0: 0.5,
        popsize: None,
    };
    let mk = || Cmaes::new(&cfg, 100, 12).unwrap();
    let drive = |es: &mut Cmaes, g: u64| {
        while !es.is_initialised() || es.generation() < g {
            let b = es.ask().unwrap();
            let f: Vec<f64> = b.genomes.iter().map(|x| fitness(x)).collect();
            es.tell(&f).unwrap();
        }
    };
    let mut straight = mk();
    let gap = straight.params().eigen_gap();
    assert!(gap > 1.0 && gap < 2.0, "{gap}");
    drive(&mut straight, 120);
    for cut in [41, 42, 43] {
        let mut first = mk();
        drive(&mut first, cut);
        let asked = first.ask().unwrap();
        let text = serde_json::to_string(&first).unwrap();
        drop(first);
        let mut resumed: Cmaes = serde_json::from_str(&text).unwrap();
        assert_eq!(resumed.ask().unwrap(), asked);
        drive(&mut resumed, 120);
        assert_eq!(
            serde_json::to_string(&resumed).unwrap(),
            serde_json::to_string(&straight).unwrap(),
            "cut at {cut}"
        );
    }
    // It also made progress towards the optimum, 0.5 everywhere (from -25 at x0).
    assert!(
        fitness(straight.mean()) > -10.0,
        "{}",
        fitness(straight.mean())
    );
}

#[test]
fn ssga_through_the_trait_is_the_inherent_api() {
    let cfg = GaConfig {
        mutation_rate: 0.1,
        ..GaConfig::default()
    };
    let mut inherent = SteadyStateGa::new(cfg.clone(), 9, 4).unwrap();
    let mut via_trait =
        AnyOptimizer::new(Algorithm::Ssga, &cfg, &EsConfig::default(), 9, 4).unwrap();
    let dynamic: &mut dyn Optimizer = &mut via_trait;
    while !inherent.is_initialised() || inherent.generation() < 300 {
        let b = inherent.ask().unwrap();
        assert_eq!(dynamic.ask().unwrap(), b);
        let f: Vec<f64> = b.genomes.iter().map(|x| fitness(x)).collect();
        inherent.tell(&f).unwrap();
        dynamic.tell(&f).unwrap();
        assert_eq!(dynamic.generation(), inherent.generation());
        assert_eq!(dynamic.evaluations(), inherent.evaluations());
        assert_eq!(dynamic.is_initialised(), inherent.is_initialised());
    }
    assert_eq!(dynamic.name(), "ssga");
    assert_eq!(dynamic.genome_len(), 9);
    let AnyOptimizer::Ssga(ga) = &via_trait else {
        panic!("not the GA")
    };
    assert_eq!(ga, &inherent);
    // run_optimizer is run_sync for the GA.
    let mut a = SteadyStateGa::new(cfg.clone(), 9, 4).unwrap();
    let mut b = SteadyStateGa::new(cfg, 9, 4).unwrap();
    run_sync(&mut a, 100, fitness).unwrap();
    run_optimizer(&mut b, 100, fitness).unwrap();
    assert_eq!(a, b);
}

#[test]
fn the_strategies_maximise() {
    // The optimum of `fitness` is 0.5 in every gene; from x0 = 0 every ES's mean gets there.
    for a in [Algorithm::Cmaes, Algorithm::SepCmaes, Algorithm::Snes] {
        let mut opt = new(a, 6, 8);
        run_optimizer(&mut opt, 150, fitness).unwrap();
        let mean = match &opt {
            AnyOptimizer::Cmaes(o) => o.mean().to_vec(),
            AnyOptimizer::SepCmaes(o) => o.mean().to_vec(),
            AnyOptimizer::Snes(o) => o.mean().to_vec(),
            AnyOptimizer::Ssga(_) | AnyOptimizer::MapElites(_) => unreachable!(),
        };
        assert!(fitness(&mean) > -1e-6, "{a}: {mean:?}");
    }
}

#[test]
fn a_diverging_search_is_an_error_not_a_panic_and_leaves_the_state() {
    // Maximising Σx: CSA (and SNES's σ) grow without bound until a number overflows. Near
    // the end the genomes overflow too; a NaN sum (∞ − ∞) is told as the worst fitness.
    let linear = |g: &[f64]| {
        let s = g.iter().sum::<f64>();
        if s.is_nan() { f64::NEG_INFINITY } else { s }
    };
    for a in [Algorithm::Cmaes, Algorithm::SepCmaes, Algorithm::Snes] {
        let mut opt = new(a, 3, 1);
        let err = loop {
            assert!(opt.generation() < 200_000, "{a} did not diverge");
            let b = opt.ask().unwrap();
            let f: Vec<f64> = b.genomes.iter().map(|x| linear(x)).collect();
            let before = opt.clone();
            match opt.tell(&f) {
                Ok(()) => {}
                Err(e) => {
                    assert_eq!(opt, before, "{a}");
                    break e;
                }
            }
        };
        assert!(matches!(err, EvoError::NumericalBreakdown(_)), "{a}: {err}");
        assert!(err.to_string().starts_with(a.name()), "{a}: {err}");
        // The last good state is still a valid checkpoint.
        let back: AnyOptimizer = serde_json::from_str(&json(&opt)).unwrap();
        assert_eq!(back, opt);
    }
}

/// Applies `edit` to the JSON of a state and expects deserialisation to fail with a message
/// containing `needle`.
fn corrupt<T: serde::de::DeserializeOwned + std::fmt::Debug>(
    good: &serde_json::Value,
    edit: impl FnOnce(&mut serde_json::Value),
    needle: &str,
) {
    let mut v = good.clone();
    edit(&mut v);
    let e = serde_json::from_value::<T>(v).unwrap_err().to_string();
    assert!(e.contains(needle), "expected {needle:?} in {e:?}");
}

#[test]
fn corrupt_states_are_rejected_not_panicking() {
    let mut es = new(Algorithm::Cmaes, 4, 1);
    run(&mut es, 3);
    es.ask().unwrap();
    let AnyOptimizer::Cmaes(es) = es else {
        unreachable!()
    };
    let good: serde_json::Value = serde_json::to_value(&es).unwrap();
    type C = Cmaes;
    corrupt::<C>(&good, |v| v["sigma"] = (-1.0).into(), "sigma = -1");
    corrupt::<C>(&good, |v| v["sigma"] = 0.0.into(), "sigma = 0");
    corrupt::<C>(
        &good,
        |v| {
            v["mean"].as_array_mut().unwrap().pop();
        },
        "mean has 3 entries, expected 4",
    );
    corrupt::<C>(&good, |v| v["cov"][1] = 0.5.into(), "cov is not symmetric");
    corrupt::<C>(&good, |v| v["axes"][2] = 0.0.into(), "axes[2] = 0");
    corrupt::<C>(
        &good,
        |v| v["seed"] = 2.into(),
        "does not derive from seed 2",
    );
    corrupt::<C>(
        &good,
        |v| v["pending"]["generation"] = 9.into(),
        "pending batch is generation 9",
    );
    corrupt::<C>(
        &good,
        |v| {
            v["pending"]["z"].as_array_mut().unwrap().pop();
        },
        "pending batch holds",
    );
    corrupt::<C>(
        &good,
        |v| v["config"]["sigma0"] = (-2.0).into(),
        "optimizer.sigma0 = -2",
    );
    corrupt::<C>(&good, |v| v["genome_len"] = 0.into(), "genome_len = 0");
    corrupt::<C>(&good, |v| v["extra"] = 1.into(), "unknown field");
    corrupt::<C>(
        &good,
        |v| v["eigen_iteration"] = 99.into(),
        "eigen_iteration",
    );

    let mut es = new(Algorithm::SepCmaes, 4, 1);
    run(&mut es, 3);
    let AnyOptimizer::SepCmaes(es) = es else {
        unreachable!()
    };
    let good = serde_json::to_value(&es).unwrap();
    corrupt::<SepCmaes>(
        &good,
        |v| v["cov_diag"][0] = (-1.0).into(),
        "cov_diag[0] = -1",
    );
    corrupt::<SepCmaes>(
        &good,
        |v| {
            v["p_c"].as_array_mut().unwrap().push(1.0.into());
        },
        "p_c has 5 entries",
    );

    let mut es = new(Algorithm::Snes, 4, 1);
    run(&mut es, 3);
    let AnyOptimizer::Snes(es) = es else {
        unreachable!()
    };
    let good = serde_json::to_value(&es).unwrap();
    corrupt::<Snes>(&good, |v| v["sigma"][3] = 0.0.into(), "sigma[3] = 0");
    corrupt::<Snes>(
        &good,
        |v| v["seed"] = 5.into(),
        "does not derive from seed 5",
    );

    // Through the enum, and truncated text.
    let any = AnyOptimizer::Snes(es);
    let text = json(&any);
    assert!(text.starts_with("{\"snes\":"), "{}", &text[..20]);
    assert!(serde_json::from_str::<AnyOptimizer>(&text[..text.len() / 2]).is_err());
    let e = serde_json::from_str::<AnyOptimizer>(r#"{"cma":{}}"#).unwrap_err();
    assert!(e.to_string().contains("unknown variant"), "{e}");
}

#[test]
fn edge_sizes_work() {
    // λ = 2 and 3 (μ = 1, μ_eff = 1, so c_μ = 0) and a single gene.
    for a in [Algorithm::Cmaes, Algorithm::SepCmaes, Algorithm::Snes] {
        for (n, popsize) in [
            (1, None),
            (1, Some(2)),
            (3, Some(2)),
            (3, Some(3)),
            (2, Some(50)),
        ] {
            let es = EsConfig {
                popsize,
                ..EsConfig::default()
            };
            let mut opt = AnyOptimizer::new(a, &GaConfig::default(), &es, n, 3).unwrap();
            run_optimizer(&mut opt, 200, fitness).unwrap();
            let back: AnyOptimizer = serde_json::from_str(&json(&opt)).unwrap();
            assert_eq!(back, opt, "{a} n = {n} popsize {popsize:?}");
        }
    }
}

/// `tell_evaluations` is `tell` for the optimisers that need no descriptor: the descriptors
/// are ignored and the runs stay bit-identical, batch for batch.
#[test]
fn telling_evaluations_with_descriptors_is_telling_the_fitness() {
    for a in Algorithm::FITNESS_ONLY {
        let (mut plain, mut rich) = (new(a, 6, 3), new(a, 6, 3));
        assert_eq!(rich.descriptor_dims(), 0, "{a}");
        for _ in 0..5 {
            let b = plain.ask().unwrap();
            assert_eq!(rich.ask().unwrap(), b, "{a}");
            let f: Vec<f64> = b.genomes.iter().map(|x| fitness(x)).collect();
            plain.tell(&f).unwrap();
            let evals: Vec<scope_evo::Evaluation> = f
                .iter()
                .enumerate()
                .map(|(i, &fitness)| scope_evo::Evaluation {
                    fitness,
                    descriptor: (i % 2 == 0).then(|| vec![i as f64, 0.5]),
                })
                .collect();
            rich.tell_evaluations(&evals).unwrap();
        }
        assert_eq!(json(&plain), json(&rich), "{a}");
        // A wrong count is refused like tell's, leaving the batch pending.
        let b = rich.ask().unwrap();
        let one = [scope_evo::Evaluation {
            fitness: 0.0,
            descriptor: None,
        }];
        assert!(rich.tell_evaluations(&one).is_err() || b.genomes.len() == 1);
        assert_eq!(rich.ask().unwrap(), b);
    }
}
