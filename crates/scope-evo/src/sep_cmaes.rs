//! [`SepCmaes`]: sep-CMA-ES (Ros & Hansen 2008, "A Simple Modification in CMA-ES Achieving
//! Linear Time and Space Complexity"), CMA-ES with a diagonal covariance matrix, O(n) per
//! sample, for genomes of thousands of genes.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::es::{
    self, EsStrategy, MAX_ES_GENOME_LEN, Pending, check_finite, check_genome_len, derives_from,
    es_bookkeeping, generation_of, rank_best_first, stream,
};
use crate::{CmaParams, EsConfig, EvoError};

/// ChaCha stream of the sampling draws (the strategy's only randomness).
const STREAM_SAMPLE: u64 = 1;

/// The whole serialisable state; the parameters are recomputed on deserialisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct State {
    config: EsConfig,
    genome_len: usize,
    seed: u64,
    rng_sample: ChaCha8Rng,
    /// Batches told (the generation counter g of the formulas).
    iterations: u64,
    /// The distribution mean m.
    mean: Vec<f64>,
    /// The step size σ.
    sigma: f64,
    /// The diagonal of C (all > 0): gene i has standard deviation σ √cᵢ.
    cov_diag: Vec<f64>,
    /// The conjugate evolution path p_σ.
    p_sigma: Vec<f64>,
    /// The evolution path p_c.
    p_c: Vec<f64>,
    pending: Option<Pending>,
}

/// sep-CMA-ES (Ros & Hansen 2008): [`Cmaes`](crate::Cmaes) with C restricted to a diagonal
/// `diag(c₁, …, cₙ)`, so that B = I, D = diag(√cᵢ), nothing is ever n×n and a generation costs
/// O(λ n). Maximises fitness (minimises −fitness internally).
///
/// The update is CMA-ES's (see [`Cmaes`](crate::Cmaes)) with B = I, keeping only the diagonal
/// of C's update:
/// - yₖ = √c ⊙ zₖ, xₖ = m + σ yₖ; ⟨y⟩ = Σᵢ≤μ wᵢ yᵢ:λ; m ← m + c_m σ ⟨y⟩
/// - p_σ ← (1 − c_σ) p_σ + √(c_σ (2 − c_σ) μ_eff) Σᵢ≤μ wᵢ zᵢ:λ; σ as in CMA-ES
/// - p_c ← (1 − c_c) p_c + h_σ √(c_c (2 − c_c) μ_eff) ⟨y⟩
/// - cⱼ ← (1 + c₁ δ(h_σ) − c₁ − c_μ Σ w) cⱼ + c₁ p_c,ⱼ² + c_μ Σᵢ≤λ wᵢ° yᵢ:λ,ⱼ²
///
/// with [`CmaParams::separable`]: the tutorial's defaults but c₁ and c_μ multiplied by
/// (n + 2)/3 (Ros & Hansen's rule), and active negative weights wᵢ° = wᵢ n / ‖zᵢ:λ‖² bounded
/// by the positive-definiteness rule (1 − c₁ − c_μ)/(n c_μ), which for a diagonal C keeps
/// every cⱼ > 0. pycma's `CMA_diagonal=True` differs in details (its own separable learning
/// rates, and a multiplicative update of the diagonal); the tests compare the two on the
/// 100-gene ellipsoid.
///
/// Start: m = (x0, …, x0), σ = σ₀, c = 1, p_σ = p_c = 0. No bounds, no restarts
/// ([`EsConfig`]). The state serialises with serde and resumes bit-identically;
/// deserialisation checks sizes, finiteness, σ > 0 and c > 0.
#[derive(Clone, Debug)]
pub struct SepCmaes {
    state: State,
    params: CmaParams,
}

impl PartialEq for SepCmaes {
    fn eq(&self, other: &Self) -> bool {
        self.state == other.state
    }
}

impl SepCmaes {
    /// A new sep-CMA-ES for genomes of `genome_len` genes (at least 1), all of whose randomness
    /// derives from `seed`. Validates `cfg`.
    pub fn new(cfg: &EsConfig, genome_len: usize, seed: u64) -> Result<SepCmaes, EvoError> {
        cfg.validate()?;
        check_genome_len(genome_len, MAX_ES_GENOME_LEN, "a guard against typos")?;
        let n = genome_len;
        Ok(SepCmaes {
            params: CmaParams::separable(n, cfg.lambda(n)),
            state: State {
                config: cfg.clone(),
                genome_len: n,
                seed,
                rng_sample: stream(seed, STREAM_SAMPLE),
                iterations: 0,
                mean: vec![cfg.x0; n],
                sigma: cfg.sigma0,
                cov_diag: vec![1.0; n],
                p_sigma: vec![0.0; n],
                p_c: vec![0.0; n],
                pending: None,
            },
        })
    }

    /// The strategy parameters in use ([`CmaParams::separable`]).
    pub fn params(&self) -> &CmaParams {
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

    /// The distribution mean m.
    pub fn mean(&self) -> &[f64] {
        &self.state.mean
    }

    /// The step size σ.
    pub fn sigma(&self) -> f64 {
        self.state.sigma
    }

    /// The diagonal of C (the sampling variances are σ² cᵢ).
    pub fn cov_diag(&self) -> &[f64] {
        &self.state.cov_diag
    }

    /// The update of `tell` on a copy: the new state, or why it cannot be continued from.
    fn updated(&self, pending: &Pending, fitness: &[f64]) -> Result<State, String> {
        let (s, p) = (&self.state, &self.params);
        let n = s.genome_len;
        let order = rank_best_first(fitness);
        let sd: Vec<f64> = s.cov_diag.iter().map(|c| c.sqrt()).collect();

        let mut z_w = vec![0.0; n];
        for (rank, &k) in order.iter().take(p.mu).enumerate() {
            let w = p.weights[rank];
            for (acc, z) in z_w.iter_mut().zip(&pending.z[k]) {
                *acc += w * z;
            }
        }
        // ⟨y⟩ = √c ⊙ Σ wᵢ zᵢ:λ (exactly what the samples used: yₖ = √c ⊙ zₖ).
        let y_w: Vec<f64> = sd.iter().zip(&z_w).map(|(d, z)| d * z).collect();
        let mean: Vec<f64> = s
            .mean
            .iter()
            .zip(&y_w)
            .map(|(m, y)| m + p.c_m * s.sigma * y)
            .collect();

        let cs = p.c_sigma;
        let ps_coef = (cs * (2.0 - cs) * p.mu_eff).sqrt();
        let p_sigma: Vec<f64> = s
            .p_sigma
            .iter()
            .zip(&z_w)
            .map(|(ps, z)| (1.0 - cs) * ps + ps_coef * z)
            .collect();
        let ps_norm = p_sigma.iter().map(|v| v * v).sum::<f64>().sqrt();
        let sigma = s.sigma * ((cs / p.d_sigma) * (ps_norm / p.chi_n - 1.0)).exp();

        let iterations = s.iterations + 1;
        let h_sigma = p.h_sigma(ps_norm, iterations);
        let cc = p.c_c;
        let pc_coef = if h_sigma {
            (cc * (2.0 - cc) * p.mu_eff).sqrt()
        } else {
            0.0
        };
        let p_c: Vec<f64> = s
            .p_c
            .iter()
            .zip(&y_w)
            .map(|(pc, y)| (1.0 - cc) * pc + pc_coef * y)
            .collect();

        let delta_h = if h_sigma { 0.0 } else { cc * (2.0 - cc) };
        let sum_w: f64 = p.weights.iter().sum();
        let decay = 1.0 + p.c_1 * delta_h - p.c_1 - p.c_mu * sum_w;
        let mut cov_diag: Vec<f64> = s
            .cov_diag
            .iter()
            .zip(&p_c)
            .map(|(c, pc)| decay * c + p.c_1 * pc * pc)
            .collect();
        // Rank-μ term, sample by sample in rank order: yᵢ,ⱼ² = cⱼ zᵢ,ⱼ².
        for (rank, &k) in order.iter().enumerate() {
            let w = p.weights[rank];
            let z = &pending.z[k];
            let w_circ = if w >= 0.0 {
                w
            } else {
                let z2: f64 = z.iter().map(|v| v * v).sum();
                // ‖z‖ = 0 has probability 0; then the term vanishes anyway.
                if z2 > 0.0 { w * n as f64 / z2 } else { 0.0 }
            };
            let coef = p.c_mu * w_circ;
            if coef == 0.0 {
                continue;
            }
            for ((acc, c), z) in cov_diag.iter_mut().zip(&s.cov_diag).zip(z) {
                *acc += coef * c * z * z;
            }
        }

        let g = generation_of(iterations);
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(format!(
                "sep-cmaes: sigma became {sigma} at generation {g} (the search diverged or \
                 collapsed; check the fitness or optimizer.sigma0)"
            ));
        }
        for (name, v) in [
            ("mean", &mean),
            ("p_sigma", &p_sigma),
            ("p_c", &p_c),
            ("cov_diag", &cov_diag),
        ] {
            check_finite(name, v).map_err(|e| format!("sep-cmaes: {e} at generation {g}"))?;
        }
        if let Some(i) = cov_diag.iter().position(|&c| c <= 0.0) {
            return Err(format!(
                "sep-cmaes: cov_diag[{i}] became {} at generation {g}",
                cov_diag[i]
            ));
        }
        Ok(State {
            config: s.config.clone(),
            genome_len: n,
            seed: s.seed,
            rng_sample: s.rng_sample.clone(),
            iterations,
            mean,
            sigma,
            cov_diag,
            p_sigma,
            p_c,
            pending: None,
        })
    }

    /// Checks the invariants of the state (called on deserialisation).
    fn check(state: &State) -> Result<(), EvoError> {
        state.config.validate()?;
        let bad = |m: String| Err(EvoError::CorruptState(format!("sep-cmaes: {m}")));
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
        for (name, v) in [
            ("mean", &state.mean),
            ("cov_diag", &state.cov_diag),
            ("p_sigma", &state.p_sigma),
            ("p_c", &state.p_c),
        ] {
            if v.len() != n {
                return bad(format!("{name} has {} entries, expected {n}", v.len()));
            }
            if let Err(e) = check_finite(name, v) {
                return bad(e);
            }
        }
        if !(state.sigma.is_finite() && state.sigma > 0.0) {
            return bad(format!("sigma = {}: must be finite and > 0", state.sigma));
        }
        if let Some(i) = state.cov_diag.iter().position(|&c| c <= 0.0) {
            return bad(format!(
                "cov_diag[{i}] = {}: must be > 0",
                state.cov_diag[i]
            ));
        }
        if let Some(p) = &state.pending
            && let Err(e) = p.check(state.iterations, state.config.lambda(n), n)
        {
            return bad(e);
        }
        Ok(())
    }
}

impl EsStrategy for SepCmaes {
    type State = State;
    const NAME: &'static str = "sep-cmaes";

    es_bookkeeping!();

    fn genome(&self, z: &[f64]) -> Vec<f64> {
        let s = &self.state;
        s.mean
            .iter()
            .zip(&s.cov_diag)
            .zip(z)
            .map(|((m, c), z)| m + s.sigma * (c.sqrt() * z))
            .collect()
    }

    fn updated(&self, pending: &Pending, fitness: &[f64]) -> Result<State, String> {
        SepCmaes::updated(self, pending, fitness)
    }

    fn from_state(state: State) -> Result<SepCmaes, EvoError> {
        SepCmaes::check(&state)?;
        let n = state.genome_len;
        Ok(SepCmaes {
            params: CmaParams::separable(n, state.config.lambda(n)),
            state,
        })
    }
}

impl Serialize for SepCmaes {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        es::serialize(self, serializer)
    }
}

impl<'de> Deserialize<'de> for SepCmaes {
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
    fn first_batch_and_one_update_by_hand() {
        // Update by hand for n = 2, λ = 4 (μ = 2) with fitness ranking 2, 0, 3, 1.
        let cfg = EsConfig {
            x0: 1.0,
            sigma0: 0.5,
            popsize: Some(4),
        };
        let mut es = SepCmaes::new(&cfg, 2, 9).unwrap();
        let b = es.ask().unwrap();
        let z = es.state.pending.as_ref().unwrap().z.clone();
        for (x, z) in b.genomes.iter().zip(&z) {
            assert_eq!(*x, vec![1.0 + 0.5 * z[0], 1.0 + 0.5 * z[1]]);
        }
        let p = es.params.clone();
        es.tell(&[2.0, 0.0, 3.0, 1.0]).unwrap();
        let order = [2, 0, 3, 1];
        let zw: Vec<f64> = (0..2)
            .map(|j| p.weights[0] * z[order[0]][j] + p.weights[1] * z[order[1]][j])
            .collect();
        for j in 0..2 {
            assert!((es.mean()[j] - (1.0 + 0.5 * zw[j])).abs() < 1e-15);
        }
        let cs = p.c_sigma;
        let ps: Vec<f64> = zw
            .iter()
            .map(|z| (cs * (2.0 - cs) * p.mu_eff).sqrt() * z)
            .collect();
        let norm = (ps[0] * ps[0] + ps[1] * ps[1]).sqrt();
        let sigma = 0.5 * ((cs / p.d_sigma) * (norm / p.chi_n - 1.0)).exp();
        assert!((es.sigma() - sigma).abs() < 1e-15);
        let h = p.h_sigma(norm, 1);
        let cc = p.c_c;
        let pc: Vec<f64> = zw
            .iter()
            .map(|z| {
                if h {
                    (cc * (2.0 - cc) * p.mu_eff).sqrt() * z
                } else {
                    0.0
                }
            })
            .collect();
        let sum_w: f64 = p.weights.iter().sum();
        let decay = 1.0 + p.c_1 * if h { 0.0 } else { cc * (2.0 - cc) } - p.c_1 - p.c_mu * sum_w;
        for j in 0..2 {
            let mut c = decay + p.c_1 * pc[j] * pc[j];
            for (rank, &k) in order.iter().enumerate() {
                let z2 = z[k][0] * z[k][0] + z[k][1] * z[k][1];
                let w = p.weights[rank];
                let w = if w >= 0.0 { w } else { w * 2.0 / z2 };
                c += p.c_mu * w * z[k][j] * z[k][j];
            }
            assert!((es.cov_diag()[j] - c).abs() < 1e-15, "{j}");
        }
    }
}
