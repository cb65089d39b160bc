//! [`EsConfig`], the options shared by the evolution strategies, and the small pieces they
//! have in common (default population size, ranking, the pending batch, seeded streams).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::{EvoError, MAX_POPULATION};

/// Options of the evolution strategies ([`Cmaes`](crate::Cmaes),
/// [`SepCmaes`](crate::SepCmaes), [`Snes`](crate::Snes)), the `[optimizer]` table of a config.
///
/// Deserialises with `deny_unknown_fields`; missing fields take their defaults. Call
/// [`EsConfig::validate`] (done by every strategy's `new`) before use.
///
/// What the strategies do *not* have, by design: **bounds** (the search space is all of ℝⁿ; a
/// fitness that needs bounds must clamp or penalise itself) and **restarts** (one run is one
/// distribution; a converged ES keeps sampling an ever smaller neighbourhood). Neither do they
/// stop by themselves: the caller decides how many generations to run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct EsConfig {
    /// Initial step size σ₀ > 0: every gene of the first batch has standard deviation σ₀
    /// around `x0` (for SNES, the initial per-gene σ vector is σ₀ everywhere; for the CMA
    /// variants C₀ = I and σ = σ₀).
    ///
    /// Default `1/√3 ≈ 0.577`, the standard deviation of U(−1, 1), which is where the
    /// steady-state GA draws its initial genes ([`GaConfig`](crate::GaConfig)'s default
    /// `init_low`/`init_high`): with `x0 = 0` an ES then starts as spread out as the GA.
    pub sigma0: f64,
    /// Samples per generation λ, at least 2; `None` (the default) means the strategy's own
    /// default, `4 + ⌊3 ln n⌋` for all three (n = genes per genome).
    pub popsize: Option<usize>,
    /// Initial mean: every gene of m₀ is `x0`. Default 0 (the centre of the GA's initial
    /// range). A constant, so that benchmark functions can start at (1, …, 1) like pycma's
    /// examples.
    pub x0: f64,
}

impl Default for EsConfig {
    fn default() -> Self {
        EsConfig {
            sigma0: 1.0 / 3f64.sqrt(),
            popsize: None,
            x0: 0.0,
        }
    }
}

/// The largest genome [`SepCmaes`](crate::SepCmaes) and [`Snes`](crate::Snes) accept: a guard
/// against typos (their memory is O(λ n), a few hundred MB at this size and the default λ).
pub const MAX_ES_GENOME_LEN: usize = 1_000_000;

pub(crate) fn invalid(
    field: &'static str,
    value: impl ToString,
    reason: impl Into<String>,
) -> EvoError {
    EvoError::InvalidConfig {
        field,
        value: value.to_string(),
        reason: reason.into(),
    }
}

impl EsConfig {
    /// Checks every field; the error names the field (`optimizer.<name>`), its value and what
    /// is allowed, e.g. `optimizer.sigma0 = -1: must be a finite number > 0` or
    /// `optimizer.popsize = 1: must be at least 2`.
    pub fn validate(&self) -> Result<(), EvoError> {
        if !(self.sigma0.is_finite() && self.sigma0 > 0.0) {
            return Err(invalid(
                "optimizer.sigma0",
                self.sigma0,
                "must be a finite number > 0",
            ));
        }
        match self.popsize {
            Some(p) if p < 2 => {
                return Err(invalid("optimizer.popsize", p, "must be at least 2"));
            }
            Some(p) if p > MAX_POPULATION => {
                return Err(invalid(
                    "optimizer.popsize",
                    p,
                    format!("must be at most {MAX_POPULATION}"),
                ));
            }
            _ => {}
        }
        if !self.x0.is_finite() {
            return Err(invalid("optimizer.x0", self.x0, "must be finite"));
        }
        Ok(())
    }

    /// λ for genomes of `n` genes: `popsize`, or [`default_popsize`]`(n)`.
    pub fn lambda(&self, n: usize) -> usize {
        self.popsize.unwrap_or_else(|| default_popsize(n))
    }
}

/// The default population size of all three strategies, `λ = 4 + ⌊3 ln n⌋` (Hansen's tutorial,
/// Table 1; Schaul et al. 2011 use the same). For n = 10: 10; n = 100: 17; n = 5400: 29.
/// `n = 0` is treated as 1.
pub fn default_popsize(n: usize) -> usize {
    // ln n < 3·10⁻¹⁵·n, so the floor is exact enough for every n that fits in memory.
    4 + (3.0 * (n.max(1) as f64).ln()).floor() as usize
}

/// `E‖N(0, I)‖` in `n` dimensions, Hansen's approximation `√n (1 − 1/(4n) + 1/(21n²))`.
pub(crate) fn chi_n(n: usize) -> f64 {
    let n = n as f64;
    n.sqrt() * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n))
}

/// Checks a genome length for an ES (at least 1 gene, at most `max`).
pub(crate) fn check_genome_len(n: usize, max: usize, why: &str) -> Result<(), EvoError> {
    if n == 0 {
        return Err(invalid("genome_len", n, "must be at least 1"));
    }
    if n > max {
        return Err(invalid(
            "genome_len",
            n,
            format!("must be at most {max} ({why})"),
        ));
    }
    Ok(())
}

/// The batch indices sorted best first for a *maximised* fitness: by fitness descending, ties
/// (including `-0.0 == 0.0`) to the lower index, so the ranking is deterministic. `fitness` must
/// not hold NaN (checked by [`check_fitness`]); ±∞ rank as the extremes.
pub(crate) fn rank_best_first(fitness: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..fitness.len()).collect();
    order.sort_by(|&a, &b| {
        fitness[b]
            .partial_cmp(&fitness[a])
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.cmp(&b))
    });
    order
}

/// The `tell` checks shared by the strategies: a batch is pending, one value per genome, no NaN.
pub(crate) fn check_fitness(pending: Option<&Pending>, fitness: &[f64]) -> Result<(), EvoError> {
    let p = pending.ok_or(EvoError::NotAsked)?;
    if fitness.len() != p.z.len() {
        return Err(EvoError::FitnessCount {
            expected: p.z.len(),
            got: fitness.len(),
        });
    }
    if let Some(index) = fitness.iter().position(|f| f.is_nan()) {
        return Err(EvoError::NanFitness { index });
    }
    Ok(())
}

/// A batch that has been asked for but not yet told, held as its standard-normal draws: the
/// genomes are a deterministic function of them and of the (unchanged) distribution, so they
/// are recomputed, bit for bit, on every `ask` and in `tell`, and a checkpoint stays half the
/// size.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Pending {
    /// The number the batch will have once told.
    pub generation: u64,
    /// `z_k ~ N(0, I)`, one per batch entry, in batch order.
    pub z: Vec<Vec<f64>>,
}

impl Pending {
    /// Draws `lambda` vectors of `n` standard normals from `rng`, vector by vector.
    pub fn draw(rng: &mut ChaCha8Rng, generation: u64, lambda: usize, n: usize) -> Pending {
        let z = (0..lambda)
            .map(|_| {
                (0..n)
                    .map(|_| rng.sample::<f64, _>(StandardNormal))
                    .collect()
            })
            .collect();
        Pending { generation, z }
    }

    /// Invariants of a deserialised pending batch.
    pub fn check(&self, generation: u64, lambda: usize, n: usize) -> Result<(), String> {
        if self.generation != generation {
            return Err(format!(
                "pending batch is generation {}, expected {generation}",
                self.generation
            ));
        }
        if self.z.len() != lambda {
            return Err(format!(
                "pending batch holds {} samples, popsize is {lambda}",
                self.z.len()
            ));
        }
        if self.z.iter().any(|z| z.len() != n) {
            return Err(format!("a pending sample does not have {n} genes"));
        }
        if self.z.iter().flatten().any(|v| !v.is_finite()) {
            return Err("a pending sample is not finite".into());
        }
        Ok(())
    }
}

/// The ChaCha8 stream `id` of `seed`. All streams of one optimiser share the key derived from
/// the seed; one stream per purpose keeps, e.g., the sampling draws unchanged when another
/// purpose is added.
pub(crate) fn stream(seed: u64, id: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(id);
    rng
}

/// Whether `rng` is stream `id` of `seed` (checked on deserialisation).
pub(crate) fn derives_from(rng: &ChaCha8Rng, seed: u64, id: u64) -> bool {
    rng.get_stream() == id && rng.get_seed() == stream(seed, id).get_seed()
}

/// `Err(CorruptState)` unless every value is finite.
pub(crate) fn check_finite(name: &str, v: &[f64]) -> Result<(), String> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(format!("{name}[{i}] = {} is not finite", v[i])),
        None => Ok(()),
    }
}

/// The generation number of an ES state: batches told minus one (0 before the first tell).
pub(crate) fn generation_of(iterations: u64) -> u64 {
    iterations.saturating_sub(1)
}

/// The bookkeeping fields every ES state holds, lent to the shared core ([`EsStrategy`]).
pub(crate) struct Book<'a> {
    /// Batches told.
    pub iterations: u64,
    /// Genes per genome.
    pub genome_len: usize,
    /// The batch asked for and not yet told.
    pub pending: &'a mut Option<Pending>,
    /// The sampling stream.
    pub rng_sample: &'a mut ChaCha8Rng,
}

/// One evolution strategy as the shared core sees it: the state's bookkeeping, how a
/// standard-normal sample becomes a genome, and the update. The core implements
/// [`Optimizer`](crate::Optimizer) for every strategy (an ask draws the pending batch once
/// and recomputes its genomes from it; a tell checks the fitness and updates, leaving the
/// state unchanged on any error) and its checked serde ([`serialize`], [`deserialize`]). A new
/// strategy is one file implementing this; outside the crate it is its
/// [`Optimizer`](crate::Optimizer) surface.
pub(crate) trait EsStrategy: Sized {
    /// The whole serialisable state.
    type State: Serialize + for<'de> Deserialize<'de>;
    /// The config name (`cmaes`, `sep-cmaes`, `snes`).
    const NAME: &'static str;
    /// The state.
    fn state(&self) -> &Self::State;
    /// The state, mutably.
    fn state_mut(&mut self) -> &mut Self::State;
    /// A state's bookkeeping fields.
    fn book(state: &mut Self::State) -> Book<'_>;
    /// Batches told, genes per genome and the pending batch of a state.
    fn counts(state: &Self::State) -> (u64, usize, Option<&Pending>);
    /// Samples per batch.
    fn lambda(&self) -> usize;
    /// The genome of standard-normal sample `z` under the current distribution.
    fn genome(&self, z: &[f64]) -> Vec<f64>;
    /// The state after telling `fitness` for `pending` (an error: a numerical breakdown).
    fn updated(&self, pending: &Pending, fitness: &[f64]) -> Result<Self::State, String>;
    /// The strategy of a deserialised state, its invariants checked and its parameters
    /// recomputed.
    fn from_state(state: Self::State) -> Result<Self, EvoError>;
}

/// The bookkeeping accessors of an [`EsStrategy`] impl, for a strategy struct with fields
/// `state` (whose type has `iterations`, `genome_len`, `pending` and `rng_sample`, as every ES
/// state here does) and `params` (with `lambda`). Written once here rather than in each
/// strategy's file.
macro_rules! es_bookkeeping {
    () => {
        fn state(&self) -> &Self::State {
            &self.state
        }

        fn state_mut(&mut self) -> &mut Self::State {
            &mut self.state
        }

        fn book(s: &mut Self::State) -> $crate::es::Book<'_> {
            $crate::es::Book {
                iterations: s.iterations,
                genome_len: s.genome_len,
                pending: &mut s.pending,
                rng_sample: &mut s.rng_sample,
            }
        }

        fn counts(s: &Self::State) -> (u64, usize, Option<&$crate::es::Pending>) {
            (s.iterations, s.genome_len, s.pending.as_ref())
        }

        fn lambda(&self) -> usize {
            self.params.lambda
        }
    };
}
pub(crate) use es_bookkeeping;

impl<T: EsStrategy> crate::Optimizer for T {
    fn ask(&mut self) -> Result<crate::Batch, EvoError> {
        let lambda = self.lambda();
        let b = T::book(self.state_mut());
        if b.pending.is_none() {
            *b.pending = Some(Pending::draw(
                b.rng_sample,
                b.iterations,
                lambda,
                b.genome_len,
            ));
        }
        let p = T::counts(self.state()).2.ok_or(EvoError::NotAsked)?;
        Ok(crate::Batch {
            generation: p.generation,
            genomes: p.z.iter().map(|z| self.genome(z)).collect(),
        })
    }

    fn tell(&mut self, fitness: &[f64]) -> Result<(), EvoError> {
        let pending = T::counts(self.state()).2;
        check_fitness(pending, fitness)?;
        let pending = pending.ok_or(EvoError::NotAsked)?;
        let next = self
            .updated(pending, fitness)
            .map_err(EvoError::NumericalBreakdown)?;
        *self.state_mut() = next;
        Ok(())
    }

    fn generation(&self) -> u64 {
        generation_of(T::counts(self.state()).0)
    }

    fn evaluations(&self) -> u64 {
        T::counts(self.state()).0 * self.lambda() as u64
    }

    fn is_initialised(&self) -> bool {
        T::counts(self.state()).0 > 0
    }

    fn genome_len(&self) -> usize {
        T::counts(self.state()).1
    }

    fn name(&self) -> &'static str {
        T::NAME
    }
}

/// Serialises a strategy as its state (the parameters are recomputed on the way back).
pub(crate) fn serialize<T: EsStrategy, S: serde::Serializer>(
    t: &T,
    s: S,
) -> Result<S::Ok, S::Error> {
    t.state().serialize(s)
}

/// Deserialises a strategy from its state, refusing a state whose invariants do not hold.
pub(crate) fn deserialize<'de, T: EsStrategy, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<T, D::Error> {
    let state = T::State::deserialize(d)?;
    T::from_state(state).map_err(serde::de::Error::custom)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(cfg: EsConfig) -> String {
        match cfg.validate() {
            Err(e) => e.to_string(),
            Ok(()) => panic!("config {cfg:?} unexpectedly valid"),
        }
    }

    #[test]
    fn default_is_valid_and_documented() {
        let c = EsConfig::default();
        c.validate().unwrap();
        assert_eq!(c.x0, 0.0);
        assert_eq!(c.popsize, None);
        // The sd of U(-1, 1).
        assert!((c.sigma0 - (4.0f64 / 12.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn bad_options_name_the_field() {
        let bad = |f: fn(&mut EsConfig)| {
            let mut c = EsConfig::default();
            f(&mut c);
            msg(c)
        };
        assert_eq!(
            bad(|c| c.sigma0 = -1.0),
            "optimizer.sigma0 = -1: must be a finite number > 0"
        );
        assert_eq!(
            bad(|c| c.sigma0 = 0.0),
            "optimizer.sigma0 = 0: must be a finite number > 0"
        );
        assert_eq!(
            bad(|c| c.sigma0 = f64::NAN),
            "optimizer.sigma0 = NaN: must be a finite number > 0"
        );
        assert_eq!(
            bad(|c| c.sigma0 = f64::INFINITY),
            "optimizer.sigma0 = inf: must be a finite number > 0"
        );
        assert_eq!(
            bad(|c| c.popsize = Some(1)),
            "optimizer.popsize = 1: must be at least 2"
        );
        assert_eq!(
            bad(|c| c.popsize = Some(0)),
            "optimizer.popsize = 0: must be at least 2"
        );
        assert_eq!(
            bad(|c| c.popsize = Some(MAX_POPULATION + 1)),
            "optimizer.popsize = 100001: must be at most 100000"
        );
        assert_eq!(
            bad(|c| c.x0 = f64::NEG_INFINITY),
            "optimizer.x0 = -inf: must be finite"
        );
        EsConfig {
            popsize: Some(2),
            ..EsConfig::default()
        }
        .validate()
        .unwrap();
    }

    #[test]
    fn serde_defaults_and_unknown_fields() {
        let c: EsConfig = serde_json::from_str(r#"{"popsize": 12}"#).unwrap();
        assert_eq!(c.popsize, Some(12));
        assert_eq!(c.sigma0, EsConfig::default().sigma0);
        let e = serde_json::from_str::<EsConfig>(r#"{"sigma": 1}"#).unwrap_err();
        assert!(e.to_string().contains("sigma"), "{e}");
        let c: EsConfig = serde_json::from_str(r#"{"popsize": null, "x0": 1}"#).unwrap();
        assert_eq!((c.popsize, c.x0), (None, 1.0));
    }

    #[test]
    fn default_popsize_by_hand() {
        // 4 + floor(3 ln n): ln 10 = 2.303, ln 100 = 4.605, ln 5400 = 8.594, ln 2 = 0.693.
        assert_eq!(default_popsize(1), 4);
        assert_eq!(default_popsize(2), 6);
        assert_eq!(default_popsize(10), 10);
        assert_eq!(default_popsize(100), 17);
        assert_eq!(default_popsize(5400), 29);
        let c = EsConfig::default();
        assert_eq!(c.lambda(10), 10);
        let c = EsConfig {
            popsize: Some(3),
            ..c
        };
        assert_eq!(c.lambda(10), 3);
    }

    #[test]
    fn chi_n_is_close_to_the_exact_value() {
        // Exact: sqrt(2) Γ((n+1)/2) / Γ(n/2); n = 1: sqrt(2/π), n = 2: sqrt(π/2), n = 10:
        // 3.0843277597998644 (pycma's table).
        assert!((chi_n(1) - (2.0 / std::f64::consts::PI).sqrt()).abs() < 0.02);
        assert!((chi_n(2) - (std::f64::consts::PI / 2.0).sqrt()).abs() < 1e-3);
        assert!((chi_n(10) - 3.0843277597998644).abs() < 5e-4); // the approximation is 4e-4 high
    }

    #[test]
    fn ranking_is_best_first_and_stable() {
        let f = [
            0.5,
            3.0,
            -1.0,
            3.0,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            f64::INFINITY,
        ];
        assert_eq!(rank_best_first(&f), vec![7, 1, 3, 0, 5, 6, 2, 4]);
    }
}
