//! [`Optimizer`]: the one ask/tell surface every strategy of this crate implements.

use crate::{Batch, EvoError, SteadyStateGa};

/// One evaluation as an optimiser is told it: the fitness and, for optimisers that keep an
/// archive of behaviours (quality diversity: MAP-Elites), the behaviour descriptor the trial
/// measured (a duty factor per leg, an end-effector position).
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// The fitness (higher is better; not NaN).
    pub fitness: f64,
    /// The behaviour descriptor, if one was measured.
    pub descriptor: Option<Vec<f64>>,
}

/// An ask/tell optimiser that **maximises** fitness (higher is better), whatever it does
/// internally (the evolution strategies minimise `−fitness`).
///
/// # Generations
/// Batches are numbered like the steady-state GA's. The first batch is generation 0 (the GA's
/// initial population; an ES's first λ samples). [`is_initialised`](Self::is_initialised)
/// becomes true once batch 0 is told, and [`generation`](Self::generation) is then the number of
/// the last batch told: 0 after batch 0, `g` after batch `g`. So the loop
///
/// ```text
/// while !opt.is_initialised() || opt.generation() < G {
///     let batch = opt.ask()?;            // batch.generation is the number it will get
///     let f = evaluate(&batch.genomes);  // in batch order
///     opt.tell(&f)?;
/// }
/// ```
///
/// evaluates batches `0..=G` and, being written against totals rather than increments, also
/// finishes a resumed run ([`run_optimizer`] is that loop).
///
/// # Contract
/// - [`ask`](Self::ask) twice without [`tell`](Self::tell) returns the same pending batch and
///   consumes no randomness.
/// - A rejected `tell` (no batch pending, wrong number of values, NaN) leaves the state
///   unchanged, with the batch still pending.
/// - The implementors are plain, serde-serialisable data: serialised between any two calls and
///   deserialised (JSON with `serde_json`'s `float_roundtrip`), a run continues bit-identically.
///   Their deserialisation checks the state's invariants and fails on a corrupt one.
/// - Everything is deterministic given the seed: no threads, no hash-map iteration, every
///   random draw from a seeded ChaCha8 stream.
///
/// # Example
///
/// ```
/// use scope_evo::{EsConfig, Optimizer, Snes, run_optimizer};
///
/// // Maximise −Σx² (the sphere, minimised at the origin) in 5 dimensions from x0 = 1.
/// let sphere = |g: &[f64]| -g.iter().map(|x| x * x).sum::<f64>();
/// let cfg = EsConfig { x0: 1.0, sigma0: 0.5, ..EsConfig::default() };
/// let mut opt = Snes::new(&cfg, 5, 7)?;
/// assert_eq!(opt.name(), "snes");
/// let batch = opt.ask()?;
/// assert_eq!((batch.generation, batch.genomes.len()), (0, 8)); // λ = 4 + ⌊3 ln 5⌋
/// assert_eq!(opt.ask()?, batch); // still pending: the same batch
/// let f: Vec<f64> = batch.genomes.iter().map(|g| sphere(g)).collect();
/// opt.tell(&f)?;
/// assert!(opt.is_initialised() && opt.generation() == 0);
///
/// run_optimizer(&mut opt, 300, sphere)?;
/// assert_eq!((opt.generation(), opt.evaluations()), (300, 301 * 8));
/// assert!(sphere(opt.mean()) > -1e-6);
/// # Ok::<(), scope_evo::EvoError>(())
/// ```
pub trait Optimizer {
    /// The next batch to evaluate; if one is pending (asked, not told), that batch again.
    fn ask(&mut self) -> Result<Batch, EvoError>;

    /// Reports the fitness of each genome of the pending batch, in batch order (higher is
    /// better). NaN is rejected (map simulation faults to a number first); on any error the
    /// state is unchanged and the batch stays pending.
    fn tell(&mut self, fitness: &[f64]) -> Result<(), EvoError>;

    /// Reports the pending batch's evaluations with everything they measured, in batch order.
    /// An optimiser that needs descriptors ([`descriptor_dims`](Self::descriptor_dims) > 0)
    /// refuses evaluations without them; the others use the fitness alone (the default).
    fn tell_evaluations(&mut self, evals: &[Evaluation]) -> Result<(), EvoError> {
        let fitness: Vec<f64> = evals.iter().map(|e| e.fitness).collect();
        self.tell(&fitness)
    }

    /// Dimensions of the behaviour descriptor this optimiser needs with every evaluation (0:
    /// none, the fitness is enough).
    fn descriptor_dims(&self) -> usize {
        0
    }

    /// The number of the last batch told (0 before and after batch 0; see
    /// [`is_initialised`](Self::is_initialised)).
    fn generation(&self) -> u64;

    /// Fitness evaluations told so far.
    fn evaluations(&self) -> u64;

    /// Whether batch 0 has been told.
    fn is_initialised(&self) -> bool;

    /// Genes per genome.
    fn genome_len(&self) -> usize;

    /// The strategy's config name: `ssga`, `cmaes`, `sep-cmaes` or `snes` (see
    /// [`Algorithm`](crate::Algorithm)).
    fn name(&self) -> &'static str;
}

impl Optimizer for SteadyStateGa {
    fn ask(&mut self) -> Result<Batch, EvoError> {
        SteadyStateGa::ask(self)
    }

    /// The inherent [`SteadyStateGa::tell`], with its [`Told`](crate::Told) report dropped.
    fn tell(&mut self, fitness: &[f64]) -> Result<(), EvoError> {
        SteadyStateGa::tell(self, fitness).map(|_| ())
    }

    fn generation(&self) -> u64 {
        SteadyStateGa::generation(self)
    }

    fn evaluations(&self) -> u64 {
        SteadyStateGa::evaluations(self)
    }

    fn is_initialised(&self) -> bool {
        SteadyStateGa::is_initialised(self)
    }

    fn genome_len(&self) -> usize {
        SteadyStateGa::genome_len(self)
    }

    fn name(&self) -> &'static str {
        "ssga"
    }
}

/// Runs `opt` until [`Optimizer::generation`] reaches `generations` (a total, not an increment,
/// so it also finishes a resumed run), telling batch 0 first if needed and evaluating each
/// batch entry in order with `f` (higher is better). The trait-generic twin of
/// [`run_sync`](crate::run_sync).
///
/// A convenience for tests and small problems; a real experiment owns its own loop. Fails if
/// `f` returns NaN (see [`Optimizer::tell`]); the batch then stays pending.
pub fn run_optimizer<O, F>(opt: &mut O, generations: u64, mut f: F) -> Result<(), EvoError>
where
    O: Optimizer + ?Sized,
    F: FnMut(&[f64]) -> f64,
{
    while !opt.is_initialised() || opt.generation() < generations {
        let batch = opt.ask()?;
        let fitness: Vec<f64> = batch.genomes.iter().map(|g| f(g)).collect();
        opt.tell(&fitness)?;
    }
    Ok(())
}
