//! Seeded, resumable optimisers for neuroevolution, behind one ask/tell trait: the
//! steady-state GA of the SCOPE study (reference sheet §5) and three evolution strategies.
//!
//! | [`Algorithm`] | type | options | cost per sample | for |
//! |---|---|---|---|---|
//! | `ssga` | [`SteadyStateGa`] | [`GaConfig`] | O(n) | the paper's protocol |
//! | `cmaes` | [`Cmaes`] | [`EsConfig`] | O(n²) (+ O(n³) every few generations) | up to a few hundred genes |
//! | `sep-cmaes` | [`SepCmaes`] | [`EsConfig`] | O(n) | thousands of genes (the 5400-gene raw genome) |
//! | `snes` | [`Snes`] | [`EsConfig`] | O(n) | thousands of genes |
//! | quality diversity (`map-elites`: `scope optimize`, or a run with a `[qd]` table) | [`MapElites`] | [`MapElitesConfig`] | O(n) + an archive insertion | a map of diverse elites (quality diversity); needs a behaviour descriptor per evaluation |
//! | recovery after damage (`scope adapt`) | [`Ite`] | [`IteConfig`] | O(t²·N) per trial over N elites | Intelligent Trial and Error over a finished map (a Gaussian process, Matérn 5/2, UCB) |
//!
//! Every optimiser implements [`Optimizer`]: it proposes genomes ([`Optimizer::ask`]), the
//! caller evaluates them and reports the fitnesses ([`Optimizer::tell`]; **higher is better**
//! everywhere, the strategies minimise −fitness internally). Batch 0 is the GA's initial
//! population or an ES's first λ samples, and [`Optimizer::generation`] is the number of the last
//! batch told, so `while !opt.is_initialised() || opt.generation() < G { ask; evaluate; tell }`
//! runs batches 0..=G for any of them ([`run_optimizer`]). The optimisers own no loop, no threads
//! and no I/O, so the caller (the `scope` crate) adds progress, logging and checkpointing around
//! them. Every random draw comes from a ChaCha8 stream derived from the seed, one stream per
//! purpose, and each state is plain serde data: serialise between any two calls, deserialise
//! later, and the run continues bit-identically ([`AnyOptimizer`] holds whichever one a run
//! uses). The GA's operators are exposed as pure functions in [`ops`]; [`benchmark`] has
//! pycma's test functions and [`minimize`], which the tests use to compare the strategies with
//! pycma and evosax.
//!
//! # Example: an evolution strategy through the trait
//!
//! ```
//! use scope_evo::{Algorithm, AnyOptimizer, EsConfig, GaConfig, Optimizer};
//!
//! // Maximise −Σ(x − 2)² over 12 genes with sep-CMA-ES, starting at the mean 0 with σ0 = 0.58
//! // (the spread of the GA's initial genes, U(−1, 1)): the `scope` run loop's settings.
//! let fitness = |g: &[f64]| -g.iter().map(|x| (x - 2.0) * (x - 2.0)).sum::<f64>();
//! let es = EsConfig { sigma0: 0.58, x0: 0.0, popsize: None };
//! let mut opt = AnyOptimizer::new(Algorithm::SepCmaes, &GaConfig::default(), &es, 12, 42)?;
//! let mut best = f64::NEG_INFINITY;
//! while !opt.is_initialised() || opt.generation() < 400 {
//!     let batch = opt.ask()?;
//!     let f: Vec<f64> = batch.genomes.iter().map(|g| fitness(g)).collect();
//!     best = f.iter().copied().fold(best, f64::max);
//!     opt.tell(&f)?;
//!     if opt.generation() == 200 {
//!         // A checkpoint: serialise, restore, carry on (bit-identically).
//!         let text = serde_json::to_string(&opt).unwrap();
//!         opt = serde_json::from_str(&text).unwrap();
//!     }
//! }
//! assert_eq!(opt.name(), "sep-cmaes");
//! assert_eq!(opt.evaluations(), 401 * 11); // λ = 4 + ⌊3 ln 12⌋ = 11
//! assert!(best > -1e-8, "{best}"); // the optimum is 0, at x = (2, …, 2)
//! # Ok::<(), scope_evo::EvoError>(())
//! ```
//!
//! # Example: the steady-state GA by hand
//!
//! ```
//! use scope_evo::{GaConfig, SteadyStateGa, run_sync};
//!
//! let sphere = |g: &[f64]| -g.iter().map(|x| x * x).sum::<f64>();
//! let cfg = GaConfig { mutation_rate: 0.05, mutation_sigma: 0.1, ..GaConfig::default() };
//! let mut ga = SteadyStateGa::new(cfg, 8, 42)?;
//!
//! // By hand: evaluate the initial population, then one generation.
//! let batch = ga.ask()?;
//! assert_eq!((batch.generation, batch.genomes.len()), (0, 100));
//! let f: Vec<f64> = batch.genomes.iter().map(|g| sphere(g)).collect();
//! ga.tell(&f)?;
//! let initial_mean = ga.mean_fitness().unwrap();
//! let children = ga.ask()?;
//! assert_eq!((children.generation, children.genomes.len()), (1, 2));
//! let f: Vec<f64> = children.genomes.iter().map(|g| sphere(g)).collect();
//! ga.tell(&f)?;
//! assert_eq!(ga.generation(), 1);
//!
//! // Or let `run_sync` loop until generation 2000.
//! run_sync(&mut ga, 2000, sphere)?;
//! assert_eq!(ga.evaluations(), 100 + 2 * 2000);
//! assert!(ga.mean_fitness().unwrap() > 0.1 * initial_mean); // closer to the optimum 0
//! # Ok::<(), scope_evo::EvoError>(())
//! ```

mod any;
pub mod benchmark;
mod cmaes;
mod config;
mod error;
mod es;
mod ga;
mod ite;
mod map_elites;
pub mod ops;
mod optimizer;
mod sep_cmaes;
mod snes;

pub use any::{Algorithm, AnyOptimizer};
pub use benchmark::{Function, MinimizeResult, minimize};
pub use cmaes::{CmaParams, Cmaes, MAX_CMAES_GENOME_LEN, MAX_CONDITION};
pub use config::{GaConfig, MAX_POPULATION, MIN_TOURNAMENT, Replacement};
pub use error::EvoError;
pub use es::{EsConfig, MAX_ES_GENOME_LEN, default_popsize};
pub use ga::{Batch, Breeding, Individual, SteadyStateGa, Told};
pub use ite::{Ite, IteConfig, IteStop, Posterior, matern52};
pub use map_elites::{
    Archive, CvtConfig, Elite, Emitter, Insert, MAX_CELLS, MAX_CVT_SAMPLES, MapElites,
    MapElitesConfig, QdStats, planar_arm, planar_arm_batch,
};
pub use ops::Mutation;
pub use optimizer::{Evaluation, Optimizer, run_optimizer};
pub use sep_cmaes::SepCmaes;
pub use snes::{Snes, SnesParams};

/// Runs `ga` synchronously until [`SteadyStateGa::generation`] reaches `generations` (a total,
/// not an increment, so it also finishes a resumed run), evaluating the initial population first
/// if needed and each batch entry in order with `f` (higher is better).
///
/// A convenience for tests and small problems; a real experiment owns its own loop.
/// Fails if `f` returns NaN (see [`SteadyStateGa::tell`]); the batch then stays pending.
pub fn run_sync<F: FnMut(&[f64]) -> f64>(
    ga: &mut SteadyStateGa,
    generations: u64,
    mut f: F,
) -> Result<(), EvoError> {
    while !ga.is_initialised() || ga.generation() < generations {
        let batch = ga.ask()?;
        let fitness: Vec<f64> = batch.genomes.iter().map(|g| f(g)).collect();
        ga.tell(&fitness)?;
    }
    Ok(())
}
