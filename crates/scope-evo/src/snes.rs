//! [`Snes`]: separable natural evolution strategies (Schaul, Glasmachers & Schmidhuber 2011,
//! "High dimensions and heavy tails for natural evolution strategies"), O(n) per sample.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::es::{
    self, EsStrategy, MAX_ES_GENOME_LEN, Pending, check_finite, check_genome_len, derives_from,
    es_bookkeeping, generation_of, rank_best_first, stream,
};
use crate::{EsConfig, EvoError};

/// ChaCha stream of the sampling draws (the strategy's only randomness).
const STREAM_SAMPLE: u64 = 1;

/// The default learning rates and utilities of SNES for `n` genes and `λ` samples (Schaul et
/// al. 2011, with their defaults):
///
/// - η_μ = 1 (mean), η_σ = (3 + ln n) / (5 √n) (the per-gene standard deviations)
/// - utilities for the samples ranked best first, k = 1..λ:
///   u_k = max(0, ln(λ/2 + 1) − ln k) / Σⱼ max(0, ln(λ/2 + 1) − ln j) − 1/λ (they sum to 0)
#[derive(Clone, Debug, PartialEq)]
pub struct SnesParams {
    /// Genes per genome.
    pub n: usize,
    /// Samples per generation λ.
    pub lambda: usize,
    /// Learning rate of the mean, η_μ.
    pub eta_mean: f64,
    /// Learning rate of the standard deviations, η_σ.
    pub eta_sigma: f64,
    /// The utilities u₁ ≥ … ≥ u_λ, for the samples ranked best first.
    pub utilities: Vec<f64>,
}

impl SnesParams {
    /// The paper's defaults. `n ≥ 1`, `lambda ≥ 2`.
    pub fn new(n: usize, lambda: usize) -> SnesParams {
        let nf = n as f64;
        let lf = lambda as f64;
        let raw: Vec<f64> = (1..=lambda)
            .map(|k| ((lf / 2.0 + 1.0).ln() - (k as f64).ln()).max(0.0))
            .collect();
        // raw[0] = ln(λ/2 + 1) > 0, so the sum is positive.
        let sum: f64 = raw.iter().sum();
        SnesParams {
            n,
            lambda,
            eta_mean: 1.0,
            eta_sigma: (3.0 + nf.ln()) / (5.0 * nf.sqrt()),
            utilities: raw.iter().map(|u| u / sum - 1.0 / lf).collect(),
        }
    }
}

/// The whole serialisable state; the parameters are recomputed on deserialisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct State {
    config: EsConfig,
    genome_len: usize,
    seed: u64,
    rng_sample: ChaCha8Rng,
    /// Batches told.
    iterations: u64,
    /// The distribution mean μ.
    mean: Vec<f64>,
    /// The per-gene standard deviations σ (all > 0).
    sigma: Vec<f64>,
    pending: Option<Pending>,
}

/// SNES (Schaul, Glasmachers & Schmidhuber 2011, Algorithm 1 with the paper's defaults, see
/// [`SnesParams`]), ask/tell shaped, maximising fitness.
///
/// Each generation: `ask` draws sₖ ~ N(0, I) and returns zₖ = μ + σ ⊙ sₖ; `tell` ranks the
/// samples best first (ties to the lower index), gives the k-th the utility u_k and follows
/// the natural gradient
/// - ∇_μ = Σₖ u_k sₖ, ∇_σ = Σₖ u_k (sₖ² − 1) (elementwise)
/// - μ ← μ + η_μ σ ⊙ ∇_μ, σ ← σ ⊙ exp(η_σ/2 · ∇_σ).
///
/// Start: μ = (x0, …, x0), σ = (σ₀, …, σ₀) ([`EsConfig`]). No bounds, no restarts. The state
/// serialises with serde and resumes bit-identically; deserialisation checks sizes,
/// finiteness and σ > 0.
#[derive(Clone, Debug)]
pub struct Snes {
    state: State,
    params: SnesParams,
}

impl PartialEq for Snes {
    fn eq(&self, other: &Self) -> bool {
        self.state == other.state
    }
}

impl Snes {
    /// A new SNES for genomes of `genome_len` genes (at least 1), all of whose randomness
    /// derives from `seed`. Validates `cfg`.
    pub fn new(cfg: &EsConfig, genome_len: usize, seed: u64) -> Result<Snes, EvoError> {
        cfg.validate()?;
        check_genome_len(genome_len, MAX_ES_GENOME_LEN, "a guard against typos")?;
        let n = genome_len;
        Ok(Snes {
            params: SnesParams::new(n, cfg.lambda(n)),
            state: State {
                config: cfg.clone(),
                genome_len: n,
                seed,
                rng_sample: stream(seed, STREAM_SAMPLE),
                iterations: 0,
                mean: vec![cfg.x0; n],
                sigma: vec![cfg.sigma0; n],
                pending: None,
            },
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &SnesParams {
        &self.params
    }

    /// The options it was created with.
    pub fn config(&self) -> &EsConfig {
        &self.state.config
    }

    /// The seed all random streams derive from.
    pub fn seed(&self) -> u64 {
        self.state.seed
    }

    /// The distribution mean μ.
    pub fn mean(&self) -> &[f64] {
        &self.state.mean
    }

    /// The per-gene standard deviations σ.
    pub fn sigma(&self) -> &[f64] {
        &self.state.sigma
    }

    /// The update of `tell` on a copy: the new state, or why it cannot be continued from.
    fn updated(&self, pending: &Pending, fitness: &[f64]) -> Result<State, String> {
        let (s, p) = (&self.state, &self.params);
        let n = s.genome_len;
        let order = rank_best_first(fitness);
        let mut grad_mean = vec![0.0; n];
        let mut grad_sigma = vec![0.0; n];
        for (rank, &k) in order.iter().enumerate() {
            let u = p.utilities[rank];
            if u == 0.0 {
                continue;
            }
            for ((gm, gs), sk) in grad_mean.iter_mut().zip(&mut grad_sigma).zip(&pending.z[k]) {
                *gm += u * sk;
                *gs += u * (sk * sk - 1.0);
            }
        }
        let mean: Vec<f64> = s
            .mean
            .iter()
            .zip(&s.sigma)
            .zip(&grad_mean)
            .map(|((m, sd), g)| m + p.eta_mean * sd * g)
            .collect();
        let sigma: Vec<f64> = s
            .sigma
            .iter()
            .zip(&grad_sigma)
            .map(|(sd, g)| sd * (p.eta_sigma / 2.0 * g).exp())
            .collect();
        let g = generation_of(s.iterations + 1);
        check_finite("mean", &mean).map_err(|e| format!("snes: {e} at generation {g}"))?;
        if let Some(i) = sigma.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(format!(
                "snes: sigma[{i}] became {} at generation {g} (the search diverged or \
                 collapsed; check the fitness or optimizer.sigma0)",
                sigma[i]
            ));
        }
        Ok(State {
            config: s.config.clone(),
            genome_len: n,
            seed: s.seed,
            rng_sample: s.rng_sample.clone(),
            iterations: s.iterations + 1,
            mean,
            sigma,
            pending: None,
        })
    }

    /// Checks the invariants of the state (called on deserialisation).
    fn check(state: &State) -> Result<(), EvoError> {
        state.config.validate()?;
        let bad = |m: String| Err(EvoError::CorruptState(format!("snes: {m}")));
        let n = state.genome_len;
        if !(1..=MAX_ES_GENOME_LEN).contains(&n) {
            return bad(format!(
                "genome_len = {n}: must be between 1 and {MAX_ES_GENOME_LEN}"
            ));
        }
        if !derives_from(&state.rng_sample, state.seed, STREAM_SAMPLE) {
            return bad(format!(
                "rng_sample does not derive from seed {}",
                state.seed
            ));
        }
        for (name, v) in [("mean", &state.mean), ("sigma", &state.sigma)] {
            if v.len() != n {
                return bad(format!("{name} has {} entries, expected {n}", v.len()));
            }
            if let Err(e) = check_finite(name, v) {
                return bad(e);
            }
        }
        if let Some(i) = state.sigma.iter().position(|&v| v <= 0.0) {
            return bad(format!("sigma[{i}] = {}: must be > 0", state.sigma[i]));
        }
        if let Some(p) = &state.pending
            && let Err(e) = p.check(state.iterations, state.config.lambda(n), n)
        {
            return bad(e);
        }
        Ok(())
    }
}

impl EsStrategy for Snes {
    type State = State;
    const NAME: &'static str = "snes";

    es_bookkeeping!();

    fn genome(&self, z: &[f64]) -> Vec<f64> {
        let s = &self.state;
        s.mean
            .iter()
            .zip(&s.sigma)
            .zip(z)
            .map(|((m, sd), z)| m + sd * z)
            .collect()
    }

    fn updated(&self, pending: &Pending, fitness: &[f64]) -> Result<State, String> {
        Snes::updated(self, pending, fitness)
    }

    fn from_state(state: State) -> Result<Snes, EvoError> {
        Snes::check(&state)?;
        let n = state.genome_len;
        Ok(Snes {
            params: SnesParams::new(n, state.config.lambda(n)),
            state,
        })
    }
}

impl Serialize for Snes {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        es::serialize(self, serializer)
    }
}

impl<'de> Deserialize<'de> for Snes {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        es::deserialize(deserializer)
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // hand computations read best with indices
mod tests {
    use super::*;
    use crate::Optimizer;

    #[test]
    fn parameters_by_hand() {
        // n = 10, λ = 10: η_σ = (3 + ln 10)/(5 √10) = 0.33536; ln(6) - ln k > 0 for k <= 5.
        let p = SnesParams::new(10, 10);
        assert!((p.eta_sigma - (3.0 + 10f64.ln()) / (5.0 * 10f64.sqrt())).abs() < 1e-15);
        assert!((p.eta_sigma - 0.3353649276143388).abs() < 1e-15);
        assert_eq!(p.eta_mean, 1.0);
        let raw: Vec<f64> = (1..=5).map(|k| 6f64.ln() - (k as f64).ln()).collect();
        let sum: f64 = raw.iter().sum();
        for k in 0..5 {
            assert!((p.utilities[k] - (raw[k] / sum - 0.1)).abs() < 1e-15);
        }
        for k in 5..10 {
            assert_eq!(p.utilities[k], -0.1);
        }
        assert!(p.utilities.iter().sum::<f64>().abs() < 1e-15);
        assert!(p.utilities.windows(2).all(|w| w[0] >= w[1]));
    }

    #[test]
    fn one_update_by_hand() {
        let cfg = EsConfig {
            x0: 1.0,
            sigma0: 0.5,
            popsize: Some(3),
        };
        let mut es = Snes::new(&cfg, 2, 4).unwrap();
        es.ask().unwrap();
        let s = es.state.pending.as_ref().unwrap().z.clone();
        let p = es.params.clone();
        es.tell(&[0.0, 5.0, -1.0]).unwrap(); // ranking 1, 0, 2
        let order = [1, 0, 2];
        for j in 0..2 {
            let gm: f64 = (0..3).map(|r| p.utilities[r] * s[order[r]][j]).sum();
            let gs: f64 = (0..3)
                .map(|r| p.utilities[r] * (s[order[r]][j].powi(2) - 1.0))
                .sum();
            assert!((es.mean()[j] - (1.0 + 0.5 * gm)).abs() < 1e-15);
            assert!((es.sigma()[j] - 0.5 * (p.eta_sigma / 2.0 * gs).exp()).abs() < 1e-15);
        }
    }
}
