//! [`SteadyStateGa`]: the steady-state GA of the SCOPE study (reference sheet §5), ask/tell shaped.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::EvoError;
use crate::config::{GaConfig, Replacement};
use crate::ops::{
    Mutation, apply_mutations, crossover, draw_cut, draw_mutations, init_genome, rank_tournament,
    select_tournament,
};

/// ChaCha stream numbers, one per purpose. All streams share the key derived from the seed;
/// separate streams keep, e.g., the mutation draws unchanged when selection changes.
const STREAM_INIT: u64 = 1;
const STREAM_SELECTION: u64 = 2;
const STREAM_CROSSOVER: u64 = 3;
const STREAM_MUTATION: u64 = 4;

fn stream(seed: u64, id: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(id);
    rng
}

/// One member of the population: its genes and the fitness it was evaluated at (once; parents
/// are never re-evaluated).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    /// The genes.
    pub genome: Vec<f64>,
    /// The fitness reported by `tell` (higher is better).
    pub fitness: f64,
}

/// What [`SteadyStateGa::ask`] wants evaluated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Batch {
    /// 0 for the initial population; `g >= 1` for the two children of generation `g`.
    pub generation: u64,
    /// The genomes to evaluate, in this order: the initial population by population index, or
    /// `[child A, child B]`.
    pub genomes: Vec<Vec<f64>>,
}

/// How the two children of one generation were bred (population indices are slots in
/// [`SteadyStateGa::population`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Breeding {
    /// The tournament's indices ranked best first (ties: lower index first).
    pub tournament: Vec<usize>,
    /// `[P1, P2]`: the best and second best of the tournament.
    pub parents: [usize; 2],
    /// `[worst, second worst]` of the tournament: the slots child A and child B go to.
    pub targets: [usize; 2],
    /// The crossover cut in `[1, L − 1]`: A = P1[..cut] ++ P2[cut..], B = P2[..cut] ++ P1[cut..].
    pub cut: usize,
    /// The mutations applied to child A and child B after crossover.
    pub mutations: [Vec<Mutation>; 2],
}

/// What [`SteadyStateGa::tell`] did with the fitness values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Told {
    /// The batch's generation (0 = initial population).
    pub generation: u64,
    /// For each batch entry, the population slot it was meant for (initial: `0..population`;
    /// children: the breeding's `targets`).
    pub slots: Vec<usize>,
    /// For each batch entry, whether it entered the population (always true for the initial
    /// population and under [`Replacement::Always`] without elitism).
    pub accepted: Vec<bool>,
    /// How the children were bred; `None` for the initial population.
    pub breeding: Option<Breeding>,
}

/// A batch that has been asked for but not yet told.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Pending {
    generation: u64,
    genomes: Vec<Vec<f64>>,
    breeding: Option<Breeding>,
}

/// The whole serialisable state. Kept separate from [`SteadyStateGa`] so deserialisation can
/// check its invariants before handing out a GA.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    config: GaConfig,
    genome_len: usize,
    seed: u64,
    rng_init: ChaCha8Rng,
    rng_selection: ChaCha8Rng,
    rng_crossover: ChaCha8Rng,
    rng_mutation: ChaCha8Rng,
    /// Empty until the initial population is told.
    population: Vec<Individual>,
    generation: u64,
    evaluations: u64,
    pending: Option<Pending>,
}

/// The steady-state GA of the SCOPE study (reference sheet §5), ask/tell shaped.
///
/// 1. The first [`ask`](Self::ask) returns the whole initial population (genes uniform in
///    `[init_low, init_high]`); evaluate it in index order and [`tell`](Self::tell) the
///    fitnesses.
/// 2. Each later `ask` runs one generation's breeding: a tournament of `tournament` distinct
///    individuals drawn uniformly, ranked by fitness (ties: lower index wins); the best two are
///    parents P1 (better) and P2; single-point crossover at a cut uniform in `[1, L − 1]` gives
///    child A = P1[..cut] ++ P2[cut..] and child B = P2[..cut] ++ P1[cut..]; each gene of each
///    child gets `+ N(0, σ²)` with probability `mutation_rate`. The batch is `[A, B]`.
/// 3. `tell([f_A, f_B])` puts child A into the tournament's worst slot and child B into its
///    second worst, always (paper) or only if strictly fitter ([`Replacement::IfBetter`]);
///    with `elitism` the population's current best is never a target. Parents are never
///    re-evaluated. [`generation`](Self::generation) then advances by one.
///
/// Asking again before telling returns the same pending batch (no randomness is consumed).
/// Randomness comes from four ChaCha8 streams of the seed (init, selection, crossover,
/// mutation). The state serialises with serde (only between whole calls, of course): a
/// deserialised GA continues bit-identically, with or without a pending batch. Deserialisation
/// checks the state's invariants and fails on a corrupt one rather than panicking later.
///
/// With JSON, enable `serde_json`'s `float_roundtrip` feature: without it serde_json may parse
/// some 17-digit floats one ulp off, which breaks bit-identical resumption.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyStateGa {
    state: State,
}

impl SteadyStateGa {
    /// A new GA for genomes of `genome_len` genes (>= 2, for the crossover cut in `[1, L−1]`),
    /// all of whose randomness derives from `seed`. Validates `cfg`.
    pub fn new(cfg: GaConfig, genome_len: usize, seed: u64) -> Result<Self, EvoError> {
        cfg.validate()?;
        if genome_len < 2 {
            return Err(EvoError::InvalidConfig {
                field: "genome_len",
                value: genome_len.to_string(),
                reason: "must be at least 2 (single-point crossover cuts in [1, L-1])".into(),
            });
        }
        Ok(SteadyStateGa {
            state: State {
                config: cfg,
                genome_len,
                seed,
                rng_init: stream(seed, STREAM_INIT),
                rng_selection: stream(seed, STREAM_SELECTION),
                rng_crossover: stream(seed, STREAM_CROSSOVER),
                rng_mutation: stream(seed, STREAM_MUTATION),
                population: Vec::new(),
                generation: 0,
                evaluations: 0,
                pending: None,
            },
        })
    }

    /// The next batch to evaluate: the initial population first, then the two children of the
    /// next generation. If a batch is already pending (asked, not told), returns it again.
    ///
    /// Cannot fail today (the state is validated on construction and deserialisation); the
    /// `Result` leaves room for checks without an API change.
    pub fn ask(&mut self) -> Result<Batch, EvoError> {
        let s = &mut self.state;
        if s.pending.is_none() {
            s.pending = Some(if s.population.is_empty() {
                let genomes = (0..s.config.population)
                    .map(|_| {
                        init_genome(
                            &mut s.rng_init,
                            s.genome_len,
                            s.config.init_low,
                            s.config.init_high,
                        )
                    })
                    .collect();
                Pending {
                    generation: 0,
                    genomes,
                    breeding: None,
                }
            } else {
                breed(s)
            });
        }
        let p = s.pending.as_ref().ok_or(EvoError::NotAsked)?;
        Ok(Batch {
            generation: p.generation,
            genomes: p.genomes.clone(),
        })
    }

    /// Reports the fitness of each genome of the pending batch, in batch order (higher is
    /// better). NaN is rejected (map simulation faults to a number first); on any error the
    /// state is unchanged and the batch stays pending.
    pub fn tell(&mut self, fitness: &[f64]) -> Result<Told, EvoError> {
        let s = &mut self.state;
        let pending = s.pending.as_ref().ok_or(EvoError::NotAsked)?;
        if fitness.len() != pending.genomes.len() {
            return Err(EvoError::FitnessCount {
                expected: pending.genomes.len(),
                got: fitness.len(),
            });
        }
        if let Some(index) = fitness.iter().position(|f| f.is_nan()) {
            return Err(EvoError::NanFitness { index });
        }
        let Some(pending) = s.pending.take() else {
            return Err(EvoError::NotAsked);
        };
        s.evaluations += fitness.len() as u64;
        let Some(breeding) = pending.breeding else {
            let n = pending.genomes.len();
            s.population = pending
                .genomes
                .into_iter()
                .zip(fitness)
                .map(|(genome, &fitness)| Individual { genome, fitness })
                .collect();
            return Ok(Told {
                generation: 0,
                slots: (0..n).collect(),
                accepted: vec![true; n],
                breeding: None,
            });
        };
        // The elite is determined before either child enters, with the same ordering as the
        // tournament ranking.
        let elite = s
            .config
            .elitism
            .then(|| best_index(&s.population))
            .flatten();
        let mut accepted = vec![false; 2];
        for (k, (genome, &f)) in pending.genomes.into_iter().zip(fitness).enumerate() {
            let target = breeding.targets[k];
            let better = f > s.population[target].fitness;
            let allowed = match s.config.replacement {
                Replacement::Always => true,
                Replacement::IfBetter => better,
            } && elite != Some(target);
            if allowed {
                s.population[target] = Individual { genome, fitness: f };
                accepted[k] = true;
            }
        }
        s.generation = pending.generation;
        Ok(Told {
            generation: pending.generation,
            slots: breeding.targets.to_vec(),
            accepted,
            breeding: Some(breeding),
        })
    }

    /// 0 until the initial population is told; then the number of generations completed.
    pub fn generation(&self) -> u64 {
        self.state.generation
    }

    /// Fitness evaluations told so far (population + 2 per generation).
    pub fn evaluations(&self) -> u64 {
        self.state.evaluations
    }

    /// Whether the initial population has been evaluated (told).
    pub fn is_initialised(&self) -> bool {
        !self.state.population.is_empty()
    }

    /// The current population (empty until the initial population is told).
    pub fn population(&self) -> &[Individual] {
        &self.state.population
    }

    /// The best individual currently in the population (ties: lowest index), if any.
    pub fn best(&self) -> Option<&Individual> {
        best_index(&self.state.population).map(|i| &self.state.population[i])
    }

    /// Mean fitness of the current population, if initialised.
    pub fn mean_fitness(&self) -> Option<f64> {
        let p = &self.state.population;
        (!p.is_empty()).then(|| p.iter().map(|i| i.fitness).sum::<f64>() / p.len() as f64)
    }

    /// The configuration.
    pub fn config(&self) -> &GaConfig {
        &self.state.config
    }

    /// Genes per genome.
    pub fn genome_len(&self) -> usize {
        self.state.genome_len
    }

    /// The seed all random streams derive from.
    pub fn seed(&self) -> u64 {
        self.state.seed
    }

    /// Checks the invariants of the state (called on deserialisation).
    fn check(&self) -> Result<(), EvoError> {
        let s = &self.state;
        let bad = |m: String| Err(EvoError::CorruptState(m));
        s.config.validate()?;
        let l = s.genome_len;
        if l < 2 {
            return bad(format!("genome_len = {l}: must be at least 2"));
        }
        let streams = [
            (&s.rng_init, STREAM_INIT, "rng_init"),
            (&s.rng_selection, STREAM_SELECTION, "rng_selection"),
            (&s.rng_crossover, STREAM_CROSSOVER, "rng_crossover"),
            (&s.rng_mutation, STREAM_MUTATION, "rng_mutation"),
        ];
        for (rng, id, name) in streams {
            if rng.get_stream() != id || rng.get_seed() != stream(s.seed, id).get_seed() {
                return bad(format!("{name} does not derive from seed {}", s.seed));
            }
        }
        let pop = s.config.population;
        if !s.population.is_empty() && s.population.len() != pop {
            return bad(format!(
                "population holds {} individuals, config says {pop}",
                s.population.len()
            ));
        }
        for (i, ind) in s.population.iter().enumerate() {
            if ind.genome.len() != l {
                return bad(format!(
                    "individual {i} has {} genes, not {l}",
                    ind.genome.len()
                ));
            }
            if ind.fitness.is_nan() {
                return bad(format!("individual {i} has NaN fitness"));
            }
        }
        let initial_evals = pop as u64;
        let expected_evals = if s.population.is_empty() {
            0
        } else {
            s.generation
                .checked_mul(2)
                .and_then(|g| g.checked_add(initial_evals))
                .unwrap_or(u64::MAX)
        };
        if s.evaluations != expected_evals || (s.population.is_empty() && s.generation != 0) {
            return bad(format!(
                "generation {} with {} evaluations is inconsistent with population {pop}",
                s.generation, s.evaluations
            ));
        }
        let Some(p) = &s.pending else {
            return Ok(());
        };
        if p.genomes.iter().any(|g| g.len() != l) {
            return bad(format!("a pending genome does not have {l} genes"));
        }
        match (&p.breeding, s.population.is_empty()) {
            (None, true) if p.generation == 0 && p.genomes.len() == pop => Ok(()),
            (Some(b), false) if p.generation == s.generation + 1 && p.genomes.len() == 2 => {
                let k = s.config.tournament;
                let mut seen = vec![false; pop];
                for &i in &b.tournament {
                    if i >= pop || std::mem::replace(&mut seen[i], true) {
                        return bad(format!("tournament {:?} is invalid", b.tournament));
                    }
                }
                let t = &b.tournament;
                if t.len() != k
                    || b.parents != [t[0], t[1]]
                    || b.targets != [t[k - 1], t[k - 2]]
                    || !(1..l).contains(&b.cut)
                    || b.mutations.iter().flatten().any(|m| m.gene >= l)
                {
                    return bad("pending breeding is inconsistent".into());
                }
                Ok(())
            }
            _ => bad(format!(
                "pending batch of generation {} ({} genomes) does not fit the state",
                p.generation,
                p.genomes.len()
            )),
        }
    }
}

/// Breeds the next generation's two children (the GA must be initialised).
fn breed(s: &mut State) -> Pending {
    let fitness: Vec<f64> = s.population.iter().map(|i| i.fitness).collect();
    let drawn = select_tournament(&mut s.rng_selection, fitness.len(), s.config.tournament);
    let ranked = rank_tournament(&drawn, &fitness);
    let k = ranked.len();
    let parents = [ranked[0], ranked[1]];
    let targets = [ranked[k - 1], ranked[k - 2]];
    let cut = draw_cut(&mut s.rng_crossover, s.genome_len);
    let (mut a, mut b) = crossover(
        &s.population[parents[0]].genome,
        &s.population[parents[1]].genome,
        cut,
    );
    let (rate, sigma) = (s.config.mutation_rate, s.config.mutation_sigma);
    let ma = draw_mutations(&mut s.rng_mutation, s.genome_len, rate, sigma);
    let mb = draw_mutations(&mut s.rng_mutation, s.genome_len, rate, sigma);
    apply_mutations(&mut a, &ma);
    apply_mutations(&mut b, &mb);
    Pending {
        generation: s.generation + 1,
        genomes: vec![a, b],
        breeding: Some(Breeding {
            tournament: ranked,
            parents,
            targets,
            cut,
            mutations: [ma, mb],
        }),
    }
}

/// Index of the fittest individual, ties to the lowest index (the tournament's ordering).
fn best_index(pop: &[Individual]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, ind) in pop.iter().enumerate() {
        if best.is_none_or(|b| ind.fitness > pop[b].fitness) {
            best = Some(i);
        }
    }
    best
}

impl Serialize for SteadyStateGa {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.state.serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for SteadyStateGa {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let ga = SteadyStateGa {
            state: State::deserialize(deserializer)?,
        };
        ga.check().map_err(serde::de::Error::custom)?;
        Ok(ga)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A GA whose population is set by hand: genome `i` is `[10i, 10i+1, …]`, fitness as given.
    /// `tournament == population` so every individual is in the tournament and the ranking is
    /// known in advance.
    fn hand_ga(fitness: &[f64], cfg: GaConfig) -> SteadyStateGa {
        let l = 4;
        let mut ga = SteadyStateGa::new(cfg, l, 1).unwrap();
        ga.state.population = fitness
            .iter()
            .enumerate()
            .map(|(i, &f)| Individual {
                genome: (0..l).map(|j| (10 * i + j) as f64).collect(),
                fitness: f,
            })
            .collect();
        ga.state.evaluations = fitness.len() as u64;
        ga
    }

    fn cfg5(replacement: Replacement, elitism: bool) -> GaConfig {
        GaConfig {
            population: 5,
            tournament: 5,
            mutation_rate: 0.0,
            replacement,
            elitism,
            ..GaConfig::default()
        }
    }

    #[test]
    fn parents_are_best_two_children_replace_worst_two_even_if_worse() {
        //            0    1    2    3    4
        let f = [2.0, 5.0, 1.0, 4.0, 3.0];
        let mut ga = hand_ga(&f, cfg5(Replacement::Always, false));
        let before = ga.population().to_vec();
        let batch = ga.ask().unwrap();
        assert_eq!(batch.generation, 1);
        let b = ga.state.pending.as_ref().unwrap().breeding.clone().unwrap();
        assert_eq!(b.tournament, vec![1, 3, 4, 0, 2]);
        assert_eq!(b.parents, [1, 3]);
        assert_eq!(b.targets, [2, 0]);
        // Rate 0: the children are the pure crossover of P1 = #1 and P2 = #3 at the cut.
        let (a, c) = crossover(&before[1].genome, &before[3].genome, b.cut);
        assert_eq!(batch.genomes, vec![a.clone(), c.clone()]);
        // Children far worse than anyone still replace the worst (A) and second worst (B).
        let told = ga.tell(&[-10.0, -20.0]).unwrap();
        assert_eq!(told.slots, vec![2, 0]);
        assert_eq!(told.accepted, vec![true, true]);
        let p = ga.population();
        assert_eq!((p[2].genome.clone(), p[2].fitness), (a, -10.0));
        assert_eq!((p[0].genome.clone(), p[0].fitness), (c, -20.0));
        // Everyone else untouched (parents are not re-evaluated).
        for i in [1, 3, 4] {
            assert_eq!(p[i], before[i]);
        }
        assert_eq!(ga.generation(), 1);
        assert_eq!(ga.evaluations(), 7);
    }

    #[test]
    fn if_better_replaces_only_strictly_fitter() {
        let f = [2.0, 5.0, 1.0, 4.0, 3.0];
        let mut ga = hand_ga(&f, cfg5(Replacement::IfBetter, false));
        let before = ga.population().to_vec();
        let batch = ga.ask().unwrap();
        // A (target #2, fitness 1) is worse; B (target #0, fitness 2) is better.
        let told = ga.tell(&[0.5, 2.5]).unwrap();
        assert_eq!(told.accepted, vec![false, true]);
        assert_eq!(ga.population()[2], before[2]);
        assert_eq!(ga.population()[0].genome, batch.genomes[1]);
        assert_eq!(ga.population()[0].fitness, 2.5);
        // A tie keeps the incumbent.
        let mut ga = hand_ga(&f, cfg5(Replacement::IfBetter, false));
        ga.ask().unwrap();
        let told = ga.tell(&[1.0, 2.0]).unwrap();
        assert_eq!(told.accepted, vec![false, false]);
        assert_eq!(ga.population(), &before[..]);
        assert_eq!(ga.generation(), 1);
    }

    #[test]
    fn elitism_guard_protects_the_best() {
        // The tournament rule can never target the best (it ranks first), so force a pending
        // batch that does, to test the guard itself.
        let f = [2.0, 5.0, 1.0, 4.0, 3.0];
        for elitism in [false, true] {
            let mut ga = hand_ga(&f, cfg5(Replacement::Always, elitism));
            ga.ask().unwrap();
            let b = ga
                .state
                .pending
                .as_mut()
                .unwrap()
                .breeding
                .as_mut()
                .unwrap();
            b.targets = [1, 0];
            let told = ga.tell(&[-1.0, -2.0]).unwrap();
            assert_eq!(told.accepted, vec![!elitism, true]);
            let best = ga.best().unwrap().fitness;
            assert_eq!(best, if elitism { 5.0 } else { 4.0 });
        }
    }

    #[test]
    fn ask_twice_returns_the_pending_batch() {
        let mut ga = SteadyStateGa::new(GaConfig::default(), 6, 3).unwrap();
        assert_eq!(ga.tell(&[]).unwrap_err(), EvoError::NotAsked);
        let a = ga.ask().unwrap();
        let b = ga.ask().unwrap();
        assert_eq!(a, b);
        ga.tell(&vec![0.0; 100]).unwrap();
        let c = ga.ask().unwrap();
        let snapshot = ga.clone();
        assert_eq!(ga.ask().unwrap(), c);
        assert_eq!(ga, snapshot, "a repeated ask must not consume randomness");
    }

    #[test]
    fn bad_tell_leaves_state_unchanged() {
        let mut ga = SteadyStateGa::new(GaConfig::default(), 6, 3).unwrap();
        ga.ask().unwrap();
        let snapshot = ga.clone();
        assert_eq!(
            ga.tell(&[1.0; 99]).unwrap_err().to_string(),
            "tell: got 99 fitness values for a batch of 100 genomes"
        );
        let mut f = vec![1.0; 100];
        f[17] = f64::NAN;
        assert_eq!(ga.tell(&f).unwrap_err(), EvoError::NanFitness { index: 17 });
        assert_eq!(ga, snapshot);
        assert!(!ga.is_initialised());
        assert_eq!(ga.generation(), 0);
        f[17] = 0.0;
        let told = ga.tell(&f).unwrap();
        assert_eq!(told.slots, (0..100).collect::<Vec<_>>());
        assert!(told.breeding.is_none());
        assert_eq!(ga.generation(), 0);
        assert!(ga.is_initialised());
    }

    #[test]
    fn genome_len_must_allow_a_cut() {
        let e = SteadyStateGa::new(GaConfig::default(), 1, 0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "genome_len = 1: must be at least 2 (single-point crossover cuts in [1, L-1])"
        );
        let bad = GaConfig {
            tournament: 1,
            ..GaConfig::default()
        };
        assert!(SteadyStateGa::new(bad, 10, 0).is_err());
    }

    #[test]
    fn best_index_ties_to_lowest() {
        let pop: Vec<Individual> = [1.0, 3.0, 3.0, -2.0]
            .iter()
            .map(|&fitness| Individual {
                genome: vec![],
                fitness,
            })
            .collect();
        assert_eq!(best_index(&pop), Some(1));
        assert_eq!(best_index(&[]), None);
    }
}
