//! Whole-run properties of the steady-state GA: determinism, bit-identical resumption through
//! serde, stream independence, the operators' effect reconstructed from the logs, and progress
//! on a synthetic fitness.

use scope_evo::ops::{apply_mutations, crossover};
use scope_evo::{GaConfig, Replacement, SteadyStateGa, Told, run_sync};

/// Negative sphere, maximised (optimum 0 at the origin).
fn neg_sphere(g: &[f64]) -> f64 {
    -g.iter().map(|x| x * x).sum::<f64>()
}

/// Runs `generations` generations past the initial population, returning every `Told`.
fn run(ga: &mut SteadyStateGa, generations: u64) -> Vec<Told> {
    let mut log = Vec::new();
    while !ga.is_initialised() || ga.generation() < generations {
        let batch = ga.ask().unwrap();
        let f: Vec<f64> = batch.genomes.iter().map(|g| neg_sphere(g)).collect();
        log.push(ga.tell(&f).unwrap());
    }
    log
}

fn json(ga: &SteadyStateGa) -> String {
    serde_json::to_string(ga).unwrap()
}

#[test]
fn initial_population_lies_in_the_init_range() {
    let cfg = GaConfig {
        init_low: 2.0,
        init_high: 3.5,
        ..GaConfig::default()
    };
    let mut ga = SteadyStateGa::new(cfg, 50, 9).unwrap();
    let batch = ga.ask().unwrap();
    assert_eq!(batch.generation, 0);
    assert_eq!(batch.genomes.len(), 100);
    let genes: Vec<f64> = batch.genomes.iter().flatten().copied().collect();
    assert_eq!(genes.len(), 5000);
    assert!(genes.iter().all(|&x| (2.0..=3.5).contains(&x)));
    let mean = genes.iter().sum::<f64>() / genes.len() as f64;
    assert!((mean - 2.75).abs() < 0.03, "mean {mean}"); // sd of the mean ≈ 0.006
}

#[test]
fn same_seed_same_run_other_seed_other_run() {
    let mut a = SteadyStateGa::new(GaConfig::default(), 12, 5).unwrap();
    let mut b = SteadyStateGa::new(GaConfig::default(), 12, 5).unwrap();
    let mut c = SteadyStateGa::new(GaConfig::default(), 12, 6).unwrap();
    let la = run(&mut a, 300);
    let lb = run(&mut b, 300);
    let lc = run(&mut c, 300);
    assert_eq!(la, lb);
    assert_eq!(a, b);
    assert_eq!(json(&a), json(&b));
    assert_ne!(a.population(), c.population());
    assert_ne!(la[1..], lc[1..]);
}

#[test]
fn serde_round_trip_mid_run_continues_bit_identically() {
    let cfg = GaConfig {
        mutation_rate: 0.2, // many mutations, so lossy floats or a lost rng position would show
        ..GaConfig::default()
    };
    let mut straight = SteadyStateGa::new(cfg.clone(), 20, 77).unwrap();
    let log_straight = run(&mut straight, 400);

    // Between batches: after generation 150 is told.
    let mut first = SteadyStateGa::new(cfg.clone(), 20, 77).unwrap();
    let mut log = run(&mut first, 150);
    let text = json(&first);
    drop(first);
    let mut resumed: SteadyStateGa = serde_json::from_str(&text).unwrap();
    assert_eq!(resumed.generation(), 150);
    log.extend(run(&mut resumed, 400));
    assert_eq!(log, log_straight);
    assert_eq!(resumed, straight);
    assert_eq!(json(&resumed), json(&straight));

    // With a batch pending: asked, serialised, resumed, then told.
    let mut first = SteadyStateGa::new(cfg.clone(), 20, 77).unwrap();
    let mut log = run(&mut first, 150);
    let asked = first.ask().unwrap();
    let mut resumed: SteadyStateGa = serde_json::from_str(&json(&first)).unwrap();
    assert_eq!(resumed.ask().unwrap(), asked);
    log.extend(run(&mut resumed, 400));
    assert_eq!(log, log_straight);
    assert_eq!(resumed, straight);

    // Before the initial population is told.
    let mut first = SteadyStateGa::new(cfg, 20, 77).unwrap();
    first.ask().unwrap();
    let mut resumed: SteadyStateGa = serde_json::from_str(&json(&first)).unwrap();
    assert_eq!(run(&mut resumed, 400), log_straight);
}

#[test]
fn corrupt_state_is_rejected_not_panicking() {
    let mut ga = SteadyStateGa::new(GaConfig::default(), 6, 1).unwrap();
    run(&mut ga, 3);
    ga.ask().unwrap();
    let good = json(&ga);
    let v: serde_json::Value = serde_json::from_str(&good).unwrap();

    let mut short = v.clone();
    short["population"].as_array_mut().unwrap().pop();
    let e = serde_json::from_value::<SteadyStateGa>(short).unwrap_err();
    assert!(e.to_string().contains("population holds 99"), "{e}");

    let mut bad_idx = v.clone();
    bad_idx["pending"]["breeding"]["tournament"][0] = 100.into();
    assert!(serde_json::from_value::<SteadyStateGa>(bad_idx).is_err());

    let mut bad_cfg = v.clone();
    bad_cfg["config"]["tournament"] = 500.into();
    let e = serde_json::from_value::<SteadyStateGa>(bad_cfg).unwrap_err();
    assert!(e.to_string().starts_with("ga.tournament = 500"), "{e}");

    let mut bad_gen = v.clone();
    bad_gen["generation"] = 7.into();
    assert!(serde_json::from_value::<SteadyStateGa>(bad_gen).is_err());

    let mut bad_seed = v;
    bad_seed["seed"] = 2.into();
    let e = serde_json::from_value::<SteadyStateGa>(bad_seed).unwrap_err();
    assert!(e.to_string().contains("does not derive from seed 2"), "{e}");

    assert!(serde_json::from_str::<SteadyStateGa>(&good[..good.len() / 2]).is_err());
}

#[test]
fn each_generation_follows_the_rules() {
    // Reconstruct every generation from the log and the population before it, independently of
    // the GA's internals.
    let cfg = GaConfig {
        mutation_rate: 0.1,
        ..GaConfig::default()
    };
    let mut ga = SteadyStateGa::new(cfg, 9, 11).unwrap();
    run(&mut ga, 0);
    for _ in 0..300 {
        let before = ga.population().to_vec();
        let batch = ga.ask().unwrap();
        let f: Vec<f64> = batch.genomes.iter().map(|g| neg_sphere(g)).collect();
        let told = ga.tell(&f).unwrap();
        let b = told.breeding.unwrap();
        let t = &b.tournament;
        assert_eq!(t.len(), 5);
        let mut d = t.clone();
        d.sort();
        d.dedup();
        assert_eq!(d.len(), 5, "tournament not distinct: {t:?}");
        for w in t.windows(2) {
            let (fa, fb) = (before[w[0]].fitness, before[w[1]].fitness);
            assert!(fa > fb || (fa == fb && w[0] < w[1]), "bad ranking {t:?}");
        }
        assert_eq!(b.parents, [t[0], t[1]]);
        assert_eq!(b.targets, [t[4], t[3]]);
        assert!((1..9).contains(&b.cut));
        let (mut a, mut c) = crossover(&before[t[0]].genome, &before[t[1]].genome, b.cut);
        apply_mutations(&mut a, &b.mutations[0]);
        apply_mutations(&mut c, &b.mutations[1]);
        assert_eq!(batch.genomes, vec![a.clone(), c.clone()]);
        let after = ga.population();
        assert_eq!(after[t[4]].genome, a);
        assert_eq!(after[t[3]].genome, c);
        assert_eq!((after[t[4]].fitness, after[t[3]].fitness), (f[0], f[1]));
        for i in (0..100).filter(|&i| i != t[4] && i != t[3]) {
            assert_eq!(after[i], before[i]);
        }
    }
}

#[test]
fn streams_are_independent() {
    // Changing the mutation settings must not shift the initial population, the tournaments or
    // the cuts (other streams), though it changes the children. The fitness ignores the genome
    // (it is a fixed pseudo-random sequence) so that selection sees the same values in both runs.
    let mk = |rate: f64, sigma: f64| {
        let cfg = GaConfig {
            mutation_rate: rate,
            mutation_sigma: sigma,
            ..GaConfig::default()
        };
        let mut ga = SteadyStateGa::new(cfg, 30, 4).unwrap();
        let init = ga.ask().unwrap();
        let mut n = 0u64;
        let mut fake = |k: usize| -> Vec<f64> {
            (0..k)
                .map(|_| {
                    n += 1;
                    ((n * 2654435761) % 1000) as f64
                })
                .collect()
        };
        ga.tell(&fake(100)).unwrap();
        let mut picks = Vec::new();
        let mut kids = Vec::new();
        for _ in 0..50 {
            kids.push(ga.ask().unwrap());
            let b = ga.tell(&fake(2)).unwrap().breeding.unwrap();
            picks.push((b.tournament, b.cut));
        }
        (init, picks, kids)
    };
    let (i1, p1, k1) = mk(0.0, 0.5);
    let (i2, p2, k2) = mk(0.5, 2.0);
    assert_eq!(i1, i2);
    assert_eq!(p1, p2);
    assert_ne!(k1, k2);
}

#[test]
fn elitism_is_implied_by_the_tournament_rule() {
    // Documented claim: the population's best ranks first in any tournament it is in, so it is
    // never a target and `elitism = true` changes nothing; and the best never gets worse.
    for replacement in [Replacement::Always, Replacement::IfBetter] {
        let cfg = |elitism| GaConfig {
            replacement,
            elitism,
            mutation_rate: 0.05,
            ..GaConfig::default()
        };
        let mut plain = SteadyStateGa::new(cfg(false), 10, 8).unwrap();
        let mut elite = SteadyStateGa::new(cfg(true), 10, 8).unwrap();
        run(&mut plain, 0);
        run(&mut elite, 0);
        let mut best = elite.best().unwrap().fitness;
        for g in 1..=500 {
            // Index of the best before the generation, ties to the lowest index.
            let pop = elite.population();
            let best_idx = (0..pop.len()).find(|&i| pop[i].fitness == best).unwrap();
            let told_plain = run(&mut plain, g);
            let told = run(&mut elite, g);
            assert_eq!(told, told_plain);
            let b = told[0].breeding.as_ref().unwrap();
            assert!(
                !b.targets.contains(&best_idx),
                "best {best_idx} targeted: {b:?}"
            );
            let now = elite.best().unwrap().fitness;
            assert!(now >= best, "best fell from {best} to {now}");
            best = now;
        }
        assert_eq!(plain.population(), elite.population());
    }
}

#[test]
fn if_better_population_fitness_never_decreases() {
    let cfg = GaConfig {
        replacement: Replacement::IfBetter,
        mutation_rate: 0.05,
        ..GaConfig::default()
    };
    let mut ga = SteadyStateGa::new(cfg, 10, 8).unwrap();
    run(&mut ga, 0);
    for g in 1..=500 {
        let before: Vec<f64> = ga.population().iter().map(|i| i.fitness).collect();
        run(&mut ga, g);
        for (i, ind) in ga.population().iter().enumerate() {
            assert!(ind.fitness >= before[i]);
        }
    }
}

#[test]
fn improves_steadily_on_the_sphere() {
    // The paper's settings (rate 0.003, sigma 0.5) on a 108-gene sphere (SCOPE's genome length).
    // Initial mean fitness ≈ −108/3 = −36. Over seeds 0..30 every step below improved by > 2.7.
    let mut ga = SteadyStateGa::new(GaConfig::default(), 108, 2025).unwrap();
    run_sync(&mut ga, 0, neg_sphere).unwrap();
    let mut means = vec![ga.mean_fitness().unwrap()];
    for g in [250, 500, 1000, 2000] {
        run_sync(&mut ga, g, neg_sphere).unwrap();
        means.push(ga.mean_fitness().unwrap());
    }
    eprintln!("population mean at 0/250/500/1000/2000: {means:?}");
    assert!((means[0] + 36.0).abs() < 2.0, "initial mean {}", means[0]);
    for w in means.windows(2) {
        assert!(w[1] > w[0] + 2.0, "not improving steadily: {means:?}");
    }
    // Over seeds 0..30 the mean at 2000 lies in [-9.5, -5.2] (this seed: -7.1).
    assert!(means[4] > 0.33 * means[0], "final mean {means:?}");
}
