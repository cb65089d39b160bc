//! The one door to the robot: genomes in, fitness and trial records out.
//!
//! [`Evaluator`] is one simulator and one policy, evaluating a batch **in order**: in
//! continuous mode each trial starts where the last one left the robot, and fitted encoders
//! (PCA) fit on a batch's histories, so order is part of the result. [`par_evaluate`] is the
//! parallel form for independent trials (reset mode, a test suite): each item gets a fresh
//! evaluator of the same setup, so its result is a function of (setup, genome) alone and does
//! not depend on `jobs`.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use scope_sim::{Simulator, TrialResult};

use crate::config::ConfigError;
use crate::policy::Policy;
use crate::setup::RunSetup;

/// One evaluated genome: the fitness the optimiser is told and the trial it came from.
#[derive(Clone, Debug)]
pub struct Eval {
    /// The trial's distance (m), or 0 when the simulator faulted ([`fitness`]).
    pub fitness: f64,
    /// Everything the trial measured (distance, clamps, tip-over, fault, heights).
    pub trial: TrialResult,
}

/// Fitness of a trial for the optimiser: its distance, or 0 when the simulator faulted or the
/// distance is not finite.
pub fn fitness(r: &TrialResult) -> f64 {
    if r.fault.is_some() || !r.distance_m.is_finite() {
        0.0
    } else {
        r.distance_m
    }
}

/// What a long evaluation reports and obeys between trials: the trials finished so far, and
/// a stop flag that the caller sets (the Python layer on Ctrl-C, so that `KeyboardInterrupt`
/// comes within a trial rather than at the end of the batch). Watching changes no result.
#[derive(Debug, Default)]
pub struct Watch {
    /// Trials finished.
    pub done: AtomicUsize,
    /// Set to stop before the next trial.
    pub stop: AtomicBool,
}

impl Watch {
    fn stopped(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    fn finished_one(&self) {
        self.done.fetch_add(1, Ordering::SeqCst);
    }
}

/// A simulator and a policy: evaluates genomes one trial each, in order.
pub struct Evaluator {
    sim: Simulator,
    policy: Policy,
}

impl Evaluator {
    /// A fresh evaluator of `setup`: a new simulator (sensor noise seeded from the run's seed)
    /// and a new policy.
    pub fn new(setup: &RunSetup) -> Result<Evaluator, ConfigError> {
        Ok(Evaluator {
            sim: setup.simulator()?,
            policy: setup.policy()?,
        })
    }

    /// An evaluator of a simulator and a policy already set up (a resumed run's, restored from
    /// its checkpoint).
    pub fn from_parts(sim: Simulator, policy: Policy) -> Evaluator {
        Evaluator { sim, policy }
    }

    /// Runs one trial of each genome, in order, and then tells the encoder the batch ended (PCA
    /// fits after its first batch). Errors only for a genome of the wrong length.
    pub fn evaluate_batch(&mut self, genomes: &[Vec<f64>]) -> Result<Vec<Eval>, ConfigError> {
        self.evaluate_batch_watched(genomes, &Watch::default())
            .map(Option::unwrap_or_default)
    }

    /// [`Evaluator::evaluate_batch`], counting each finished trial in `watch` and checking its
    /// stop flag before each trial: `None` if it stopped. A stopped batch leaves the robot where
    /// its last trial did and does not end the batch for the encoder (PCA does not fit), so the
    /// evaluator is then not where an uninterrupted one would be.
    pub fn evaluate_batch_watched(
        &mut self,
        genomes: &[Vec<f64>],
        watch: &Watch,
    ) -> Result<Option<Vec<Eval>>, ConfigError> {
        let mut out = Vec::with_capacity(genomes.len());
        for g in genomes {
            if watch.stopped() {
                return Ok(None);
            }
            self.policy.set_genome(g)?;
            let trial = self.sim.run_trial(&mut self.policy);
            out.push(Eval {
                fitness: fitness(&trial),
                trial,
            });
            watch.finished_one();
        }
        self.policy.end_batch()?;
        Ok(Some(out))
    }

    /// The simulator (for snapshots).
    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// The simulator and the policy, for reuse.
    pub fn into_parts(self) -> (Simulator, Policy) {
        (self.sim, self.policy)
    }

    /// The policy (for its sizes and fitted state).
    pub fn policy(&self) -> &Policy {
        &self.policy
    }
}

/// One trial of each genome, each as a fresh evaluator of `setup` would run it (a fresh policy;
/// the simulator of its worker, whose streams are seeded again as a fresh one's are), on at
/// most `jobs` threads, in genome order. For independent trials (reset mode): the result for a
/// genome is the same whatever `jobs` is and whichever genomes come before it.
///
/// A reset-mode trial starts from the keyframe with an empty history, so reusing a worker's
/// simulator gives a fresh one's trial once its sensor-noise and condition streams are seeded
/// again (tested), without compiling the model for every genome (about 1 ms, 5% of a trial).
pub fn par_evaluate(
    setup: &RunSetup,
    jobs: usize,
    genomes: &[Vec<f64>],
) -> Result<Vec<Eval>, ConfigError> {
    par_evaluate_watched(setup, jobs, genomes, &Watch::default()).map(Option::unwrap_or_default)
}

/// [`par_evaluate`], counting each finished trial in `watch` and checking its stop flag before
/// each trial: `None` if it stopped.
pub fn par_evaluate_watched(
    setup: &RunSetup,
    jobs: usize,
    genomes: &[Vec<f64>],
    watch: &Watch,
) -> Result<Option<Vec<Eval>>, ConfigError> {
    let reuse = setup.config.sim.mode == scope_sim::TrialMode::Reset;
    let one = |worker: &mut Option<Simulator>, g: &Vec<f64>| -> Result<Eval, ConfigError> {
        let sim = match worker.take().filter(|_| reuse) {
            Some(mut sim) => {
                setup.seed_streams(&mut sim);
                sim
            }
            None => setup.simulator()?,
        };
        let mut ev = Evaluator::from_parts(sim, setup.policy()?);
        let mut e = ev.evaluate_batch(std::slice::from_ref(g))?;
        *worker = Some(ev.into_parts().0);
        e.pop()
            .ok_or_else(|| ConfigError::Section("evaluation: no trial ran".into()))
    };
    let results = crate::pool::map_with(
        jobs,
        genomes,
        || None::<Simulator>,
        |worker, _, g| {
            if watch.stopped() {
                return None;
            }
            let r = one(worker, g);
            watch.finished_one();
            Some(r)
        },
    );
    let mut out = Vec::with_capacity(results.len());
    for r in results {
        match r {
            Some(e) => out.push(e?),
            None => return Ok(None),
        }
    }
    Ok(Some(out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn genomes(n: usize, len: usize) -> Vec<Vec<f64>> {
        (0..n)
            .map(|k| {
                (0..len)
                    .map(|i| ((i * 7 + k * 13) as f64 * 0.61).sin())
                    .collect()
            })
            .collect()
    }

    fn config(mode: scope_sim::TrialMode) -> Config {
        let mut c = Config::default();
        c.sim.mode = mode;
        // Short trials: this tests the bookkeeping, not the gait.
        c.sim.trial_steps = 60;
        c
    }

    fn setup(mode: scope_sim::TrialMode) -> RunSetup {
        RunSetup::resolve(&config(mode)).unwrap()
    }

    #[test]
    fn parallel_evaluation_is_independent_of_jobs_and_order() {
        let s = setup(scope_sim::TrialMode::Reset);
        let g = genomes(5, s.size.genes);
        let one = par_evaluate(&s, 1, &g).unwrap();
        let two = par_evaluate(&s, 2, &g).unwrap();
        let f = |e: &[Eval]| e.iter().map(|x| x.fitness.to_bits()).collect::<Vec<_>>();
        assert_eq!(f(&one), f(&two));
        // Genome 3 alone gives what it gave among the others.
        let alone = par_evaluate(&s, 2, &g[3..4]).unwrap();
        assert_eq!(alone[0].fitness.to_bits(), one[3].fitness.to_bits());
        // A fresh evaluator's first trial is the same trial.
        let mut ev = Evaluator::new(&s).unwrap();
        let first = ev.evaluate_batch(&g[3..4]).unwrap();
        assert_eq!(first[0].fitness.to_bits(), one[3].fitness.to_bits());
        assert!(one.iter().any(|e| e.fitness != one[0].fitness));
    }

    #[test]
    fn a_stream_seed_draws_the_noise_of_that_run_seed_and_changes_nothing_else() {
        let mut c = config(scope_sim::TrialMode::Reset);
        c.sim.sensor_noise_rad = 0.05;
        let s = RunSetup::resolve(&c).unwrap();
        let g = genomes(3, s.size.genes);
        let f = |e: &[Eval]| e.iter().map(|x| x.fitness.to_bits()).collect::<Vec<_>>();
        let base = f(&par_evaluate(&s, 2, &g).unwrap());
        let other = s.with_stream_seed(c.run.seed + 1);
        assert_eq!(other.config.hash(), s.config.hash());
        let fresh = f(&par_evaluate(&other, 2, &g).unwrap());
        assert_ne!(fresh, base, "another stream seed must draw other noise");
        let mut c1 = c.clone();
        c1.run.seed += 1;
        let resolved = f(&par_evaluate(&RunSetup::resolve(&c1).unwrap(), 1, &g).unwrap());
        assert_eq!(fresh, resolved);
        // The run's own seed is the default stream seed.
        let same = f(&par_evaluate(&s.with_stream_seed(c.run.seed), 1, &g).unwrap());
        assert_eq!(same, base);
    }

    #[test]
    fn a_watch_counts_trials_changes_nothing_and_stops_before_the_next_trial() {
        let f = |e: &[Eval]| e.iter().map(|x| x.fitness.to_bits()).collect::<Vec<_>>();
        for mode in [
            scope_sim::TrialMode::Reset,
            scope_sim::TrialMode::Continuous,
        ] {
            let s = setup(mode);
            let g = genomes(4, s.size.genes);
            let w = Watch::default();
            let watched = par_evaluate_watched(&s, 2, &g, &w).unwrap().unwrap();
            assert_eq!(w.done.load(Ordering::SeqCst), 4);
            assert_eq!(f(&watched), f(&par_evaluate(&s, 2, &g).unwrap()));
            let w = Watch::default();
            let a = Evaluator::new(&s)
                .unwrap()
                .evaluate_batch_watched(&g, &w)
                .unwrap()
                .unwrap();
            assert_eq!(w.done.load(Ordering::SeqCst), 4);
            let b = Evaluator::new(&s).unwrap().evaluate_batch(&g).unwrap();
            assert_eq!(f(&a), f(&b));
            // Stopped: no trial runs.
            let w = Watch::default();
            w.stop.store(true, Ordering::SeqCst);
            assert!(par_evaluate_watched(&s, 2, &g, &w).unwrap().is_none());
            let mut ev = Evaluator::new(&s).unwrap();
            assert!(ev.evaluate_batch_watched(&g, &w).unwrap().is_none());
            assert_eq!(w.done.load(Ordering::SeqCst), 0);
        }
    }

    #[test]
    fn a_reused_simulator_gives_each_genome_a_fresh_ones_trial_in_a_noisy_random_world() {
        let mut c = Config::default();
        c.sim.mode = scope_sim::TrialMode::Reset;
        c.sim.trial_steps = 120;
        c.sim.sensor_noise_rad = 0.05;
        c.sim.push = Some(scope_sim::Push {
            force_n: Some(400.0),
            velocity_m_s: None,
            duration_s: 0.2,
            first_s: 0.5,
            every_s: Some(1.0),
            direction: scope_sim::PushDirection::default(),
        });
        c.sim.randomize = Some(scope_sim::Randomize {
            friction_scale: Some([0.3, 1.0]),
            terrain_level: Some([0, 4]),
            damage_probability: Some(0.5),
            ..Default::default()
        });
        let s = RunSetup::resolve(&c).unwrap();
        let g = genomes(5, s.size.genes);
        // One worker: genomes 1..5 run on the simulator genome 0 left behind.
        let reused = par_evaluate(&s, 1, &g).unwrap();
        for (k, gk) in g.iter().enumerate() {
            let fresh = Evaluator::new(&s)
                .unwrap()
                .evaluate_batch(std::slice::from_ref(gk))
                .unwrap();
            assert_eq!(
                fresh[0].fitness.to_bits(),
                reused[k].fitness.to_bits(),
                "genome {k}"
            );
            assert_eq!(fresh[0].trial, reused[k].trial, "genome {k}");
        }
    }

    #[test]
    fn in_order_evaluation_carries_the_robot_from_trial_to_trial() {
        let s = setup(scope_sim::TrialMode::Continuous);
        let g = genomes(3, s.size.genes);
        let mut ev = Evaluator::new(&s).unwrap();
        let batch = ev.evaluate_batch(&g).unwrap();
        // The same evaluations one by one on one evaluator are the same trials...
        let mut ev2 = Evaluator::new(&s).unwrap();
        for (k, gk) in g.iter().enumerate() {
            let e = ev2.evaluate_batch(std::slice::from_ref(gk)).unwrap();
            assert_eq!(e[0].fitness.to_bits(), batch[k].fitness.to_bits());
        }
        // ...but genome 2 on a fresh robot is not (continuous mode: it starts elsewhere).
        let fresh = par_evaluate(&s, 1, &g[2..3]).unwrap();
        assert_ne!(fresh[0].trial.distance_m, batch[2].trial.distance_m);
    }

    #[test]
    fn a_genome_of_the_wrong_length_is_an_error() {
        let s = setup(scope_sim::TrialMode::Reset);
        let err = par_evaluate(&s, 2, &[vec![0.0; 3]])
            .unwrap_err()
            .to_string();
        assert!(err.contains("3 genes") && err.contains("108"), "{err}");
    }
}
