//! [`Cmaes`]: the CMA-ES of Hansen's tutorial (arXiv:1604.00772), with active (negative)
//! weights, ask/tell shaped; and [`CmaParams`], its default strategy parameters (also used, with
//! larger learning rates, by [`SepCmaes`](crate::SepCmaes)).

use nalgebra::{DMatrix, SymmetricEigen};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::es::{
    self, EsStrategy, Pending, check_finite, check_genome_len, chi_n, derives_from, es_bookkeeping,
    generation_of, rank_best_first, stream,
};
use crate::{EsConfig, EvoError};

/// ChaCha stream of the sampling draws (the strategy's only randomness).
const STREAM_SAMPLE: u64 = 1;

/// The largest genome full CMA-ES accepts. It keeps three n×n matrices (C, B and the
/// eigendecomposition's work copy) and re-decomposes C every few generations in O(n³): at
/// n = 2000 that is 100 MB and seconds per decomposition; beyond, use
/// [`SepCmaes`](crate::SepCmaes) or [`Snes`](crate::Snes), which are O(n) per sample.
pub const MAX_CMAES_GENOME_LEN: usize = 2000;

/// Largest condition number (ratio of the largest to the smallest eigenvalue) C may reach. Past
/// it, C is regularised by adding the multiple of I that brings the ratio back to exactly this
/// value (the tutorial's suggestion, appendix B.2), so that the smallest axis never drowns in
/// rounding error.
pub const MAX_CONDITION: f64 = 1e14;

/// The default strategy parameters of CMA-ES for `n` genes and `λ` samples, exactly the
/// formulas of Hansen's tutorial (arXiv:1604.00772), Table 1, with α_cov = 2 and c_m = 1:
///
/// - μ = ⌊λ/2⌋; raw weights w′ᵢ = ln((λ+1)/2) − ln i, i = 1..λ (w′ᵢ > 0 exactly for i ≤ μ)
/// - μ_eff = (Σᵢ≤μ w′ᵢ)² / Σᵢ≤μ w′ᵢ², μ⁻_eff the same over i > μ
/// - c_σ = (μ_eff + 2) / (n + μ_eff + 5), d_σ = 1 + 2 max(0, √((μ_eff − 1)/(n + 1)) − 1) + c_σ
/// - c_c = (4 + μ_eff/n) / (n + 4 + 2μ_eff/n)
/// - c₁ = 2 / ((n + 1.3)² + μ_eff),
///   c_μ = min(1 − c₁, 2 (μ_eff − 2 + 1/μ_eff) / ((n + 2)² + μ_eff))
/// - positive weights wᵢ = w′ᵢ / Σ_{w′>0} w′ (they sum to 1); negative ("active") weights
///   wᵢ = α⁻ w′ᵢ / Σ_{w′<0} |w′| with α⁻ = min(1 + c₁/c_μ, 1 + 2μ⁻_eff/(μ_eff + 2),
///   (1 − c₁ − c_μ)/(n c_μ)), so they sum to −α⁻: no net decay of C (first term), a learning
///   rate respecting μ⁻_eff (second) and C staying positive definite (third).
///
/// These match pycma 4.x (`cma.CMAEvolutionStrategy`, defaults) except for two small details
/// of pycma's own: its c_σ has `+ 3` where the tutorial has `+ 5`, and its c_μ numerator is
/// `μ_eff − 2 + 1/μ_eff + 1/4`.
///
/// [`CmaParams::separable`] multiplies c₁ and c_μ by (n + 2)/3 for the diagonal sep-CMA-ES.
#[derive(Clone, Debug, PartialEq)]
pub struct CmaParams {
    /// Genes per genome.
    pub n: usize,
    /// Samples per generation λ.
    pub lambda: usize,
    /// Parents μ = ⌊λ/2⌋ (the samples with positive weight).
    pub mu: usize,
    /// Recombination weights w₁ ≥ … ≥ w_λ, for the samples ranked best first: μ positive ones
    /// summing to 1, then zero or negative ones summing to −α⁻.
    pub weights: Vec<f64>,
    /// Variance-effective selection mass of the positive weights, μ_eff ∈ [1, μ].
    pub mu_eff: f64,
    /// The same for the negative weights, μ⁻_eff.
    pub mu_eff_minus: f64,
    /// Learning rate of the mean, c_m = 1.
    pub c_m: f64,
    /// Learning rate of the step-size path p_σ.
    pub c_sigma: f64,
    /// Damping of the step-size update.
    pub d_sigma: f64,
    /// Learning rate of the covariance path p_c.
    pub c_c: f64,
    /// Learning rate of the rank-one update of C.
    pub c_1: f64,
    /// Learning rate of the rank-μ update of C.
    pub c_mu: f64,
    /// E‖N(0, I)‖ ≈ √n (1 − 1/(4n) + 1/(21n²)).
    pub chi_n: f64,
}

impl CmaParams {
    /// The tutorial's defaults for full CMA-ES. `n ≥ 1`, `lambda ≥ 2`.
    pub fn new(n: usize, lambda: usize) -> CmaParams {
        CmaParams::build(n, lambda, 1.0)
    }

    /// The defaults of sep-CMA-ES (Ros & Hansen 2008): as [`CmaParams::new`], but c₁ and c_μ
    /// multiplied by (n + 2)/3, since a diagonal C has n instead of n(n+1)/2 free parameters to
    /// learn (c_μ capped again at 1 − c₁). The negative weights use these learning rates.
    pub fn separable(n: usize, lambda: usize) -> CmaParams {
        CmaParams::build(n, lambda, (n as f64 + 2.0) / 3.0)
    }

    fn build(n: usize, lambda: usize, lr_factor: f64) -> CmaParams {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=lambda)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let (pos, neg) = raw.split_at(mu);
        let sum_pos: f64 = pos.iter().sum();
        let sum_neg_abs: f64 = neg.iter().map(|w| w.abs()).sum();
        let mu_eff = sum_pos * sum_pos / pos.iter().map(|w| w * w).sum::<f64>();
        let sq_neg: f64 = neg.iter().map(|w| w * w).sum();
        let mu_eff_minus = if sq_neg > 0.0 {
            sum_neg_abs * sum_neg_abs / sq_neg
        } else {
            0.0
        };

        let alpha_cov = 2.0;
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1_full = alpha_cov / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu_full = (1.0 - c_1_full).min(
            alpha_cov * (mu_eff - 2.0 + 1.0 / mu_eff)
                / ((nf + 2.0).powi(2) + alpha_cov * mu_eff / 2.0),
        );
        let c_1 = (c_1_full * lr_factor).min(1.0);
        let c_mu = (c_mu_full * lr_factor).min(1.0 - c_1).max(0.0);

        // α⁻: with c_μ = 0 (μ_eff = 1) the negative weights have no effect; only the μ⁻_eff
        // bound is then finite.
        let alpha_mu_eff = 1.0 + 2.0 * mu_eff_minus / (mu_eff + 2.0);
        let alpha_minus = if c_mu > 0.0 {
            let alpha_mu = 1.0 + c_1 / c_mu;
            let alpha_posdef = (1.0 - c_1 - c_mu) / (nf * c_mu);
            alpha_mu.min(alpha_mu_eff).min(alpha_posdef)
        } else {
            alpha_mu_eff
        };
        let weights = raw
            .iter()
            .map(|&w| {
                if w >= 0.0 {
                    w / sum_pos
                } else {
                    alpha_minus * w / sum_neg_abs
                }
            })
            .collect();
        CmaParams {
            n,
            lambda,
            mu,
            weights,
            mu_eff,
            mu_eff_minus,
            c_m: 1.0,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n: chi_n(n),
        }
    }

    /// Generations between two eigendecompositions of C (fractional; ≤ 1 means every
    /// generation): `1 / (10 n (c₁ + c_μ))`, as in pycma, which keeps the O(n³) decomposition
    /// at O(n²) per generation while C changes little in between.
    pub fn eigen_gap(&self) -> f64 {
        1.0 / (10.0 * self.n as f64 * (self.c_1 + self.c_mu))
    }

    /// The stall indicator h_σ of generation `g` (counting from 1 for the first update):
    /// `‖p_σ‖ / √(1 − (1 − c_σ)^(2g)) < (1.4 + 2/(n + 1)) E‖N(0, I)‖`. It stops the rank-one
    /// update while p_σ is long (σ is being increased fast), which would otherwise make C grow
    /// along the mean's path.
    pub fn h_sigma(&self, p_sigma_norm: f64, g: u64) -> bool {
        let correction = (1.0 - (1.0 - self.c_sigma).powf(2.0 * g as f64)).sqrt();
        p_sigma_norm / correction < (1.4 + 2.0 / (self.n as f64 + 1.0)) * self.chi_n
    }
}

/// The whole serialisable state. The strategy parameters are not part of it: they are a function
/// of (`genome_len`, λ) and are recomputed on deserialisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct State {
    config: EsConfig,
    genome_len: usize,
    seed: u64,
    rng_sample: ChaCha8Rng,
    /// Batches told (the tutorial's generation counter g).
    iterations: u64,
    /// The distribution mean m.
    mean: Vec<f64>,
    /// The step size σ.
    sigma: f64,
    /// C, row-major n×n, exactly symmetric.
    cov: Vec<f64>,
    /// B: the eigenvectors of C at the last decomposition, row-major n×n, eigenvector j in
    /// column j.
    basis: Vec<f64>,
    /// D: the square roots of the eigenvalues of C at the last decomposition (all > 0).
    axes: Vec<f64>,
    /// `iterations` at the last decomposition (0: the initial C = I).
    eigen_iteration: u64,
    /// The conjugate evolution path p_σ.
    p_sigma: Vec<f64>,
    /// The evolution path p_c.
    p_c: Vec<f64>,
    pending: Option<Pending>,
}

/// CMA-ES (Hansen's tutorial, arXiv:1604.00772, with the tutorial's defaults, see
/// [`CmaParams`]), ask/tell shaped, maximising fitness (it minimises −fitness internally).
///
/// Each generation g:
/// 1. `ask` draws λ samples zₖ ~ N(0, I) and returns xₖ = m + σ yₖ with yₖ = B D zₖ, where
///    C = B D² Bᵀ is the covariance matrix's eigendecomposition (`nalgebra`'s
///    `SymmetricEigen`).
/// 2. `tell` ranks the samples by fitness (best first; ties to the lower index) and with the
///    weights of [`CmaParams`] computes ⟨y⟩ = Σᵢ≤μ wᵢ yᵢ:λ and
///    - m ← m + c_m σ ⟨y⟩
///    - p_σ ← (1 − c_σ) p_σ + √(c_σ (2 − c_σ) μ_eff) C^(−1/2) ⟨y⟩, where C^(−1/2) ⟨y⟩ =
///      B Σᵢ≤μ wᵢ zᵢ:λ
///    - σ ← σ exp((c_σ/d_σ)(‖p_σ‖ / E‖N(0, I)‖ − 1)) (cumulative step-size adaptation)
///    - p_c ← (1 − c_c) p_c + h_σ √(c_c (2 − c_c) μ_eff) ⟨y⟩ (h_σ: [`CmaParams::h_sigma`])
///    - C ← (1 + c₁ δ(h_σ) − c₁ − c_μ Σⱼ wⱼ) C + c₁ p_c p_cᵀ + c_μ Σᵢ≤λ wᵢ° yᵢ:λ yᵢ:λᵀ, with
///      δ(h_σ) = (1 − h_σ) c_c (2 − c_c), wᵢ° = wᵢ for wᵢ ≥ 0 and wᵢ n / ‖zᵢ:λ‖² for the
///      negative weights (active CMA, as pycma by default);
///    - every [`CmaParams::eigen_gap`] generations, C is decomposed again (lazily, as pycma).
///
/// Start: m = (x0, …, x0), σ = σ₀, C = I, p_σ = p_c = 0 ([`EsConfig`]). No bounds, no
/// restarts, no stopping rule ([`EsConfig`]); C's condition is capped at [`MAX_CONDITION`].
/// Genomes of up to [`MAX_CMAES_GENOME_LEN`] genes (a few hundred is the intended size).
///
/// The state (rng, m, σ, C, B, D, both paths, counters, the pending batch) serialises with
/// serde; a deserialised `Cmaes` continues bit-identically, and deserialisation checks the
/// invariants (sizes, finiteness, σ > 0, D > 0, C symmetric, the rng derived from the seed).
#[derive(Clone, Debug)]
pub struct Cmaes {
    state: State,
    params: CmaParams,
}

impl PartialEq for Cmaes {
    fn eq(&self, other: &Self) -> bool {
        // The parameters are a function of the state.
        self.state == other.state
    }
}

impl Cmaes {
    /// A new CMA-ES for genomes of `genome_len` genes (1..=[`MAX_CMAES_GENOME_LEN`]), all of
    /// whose randomness derives from `seed`. Validates `cfg`.
    pub fn new(cfg: &EsConfig, genome_len: usize, seed: u64) -> Result<Cmaes, EvoError> {
        cfg.validate()?;
        check_genome_len(genome_len, MAX_CMAES_GENOME_LEN, CMAES_LEN_REASON)?;
        let n = genome_len;
        let mut identity = vec![0.0; n * n];
        for i in 0..n {
            identity[i * n + i] = 1.0;
        }
        let state = State {
            config: cfg.clone(),
            genome_len: n,
            seed,
            rng_sample: stream(seed, STREAM_SAMPLE),
            iterations: 0,
            mean: vec![cfg.x0; n],
            sigma: cfg.sigma0,
            cov: identity.clone(),
            basis: identity,
            axes: vec![1.0; n],
            eigen_iteration: 0,
            p_sigma: vec![0.0; n],
            p_c: vec![0.0; n],
            pending: None,
        };
        Ok(Cmaes {
            params: CmaParams::new(n, cfg.lambda(n)),
            state,
        })
    }

    /// The strategy parameters in use.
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

    /// The distribution mean m (the ES's current estimate of the optimum).
    pub fn mean(&self) -> &[f64] {
        &self.state.mean
    }

    /// The step size σ.
    pub fn sigma(&self) -> f64 {
        self.state.sigma
    }

    /// The covariance matrix C, row-major n×n (the sampling covariance is σ² C).
    pub fn covariance(&self) -> &[f64] {
        &self.state.cov
    }

    /// yₖ = B D zₖ.
    fn y_of(&self, z: &[f64]) -> Vec<f64> {
        let (n, b, d) = (self.state.genome_len, &self.state.basis, &self.state.axes);
        let dz: Vec<f64> = d.iter().zip(z).map(|(d, z)| d * z).collect();
        (0..n)
            .map(|i| {
                b[i * n..(i + 1) * n]
                    .iter()
                    .zip(&dz)
                    .map(|(b, v)| b * v)
                    .sum()
            })
            .collect()
    }

    /// The update of `tell` on a copy: the new state, or why it cannot be continued from.
    fn updated(&self, pending: &Pending, fitness: &[f64]) -> Result<State, String> {
        let (s, p) = (&self.state, &self.params);
        let n = s.genome_len;
        let order = rank_best_first(fitness);
        let ys: Vec<Vec<f64>> = pending.z.iter().map(|z| self.y_of(z)).collect();

        // Weighted means of the μ best: ⟨y⟩ and Σ wᵢ zᵢ:λ.
        let mut y_w = vec![0.0; n];
        let mut z_w = vec![0.0; n];
        for (rank, &k) in order.iter().take(p.mu).enumerate() {
            let w = p.weights[rank];
            for i in 0..n {
                y_w[i] += w * ys[k][i];
                z_w[i] += w * pending.z[k][i];
            }
        }
        let mean: Vec<f64> = s
            .mean
            .iter()
            .zip(&y_w)
            .map(|(m, y)| m + p.c_m * s.sigma * y)
            .collect();

        // C^(-1/2) ⟨y⟩ = B D⁻¹ Bᵀ B D ⟨z⟩ = B ⟨z⟩.
        let bz: Vec<f64> = (0..n)
            .map(|i| {
                s.basis[i * n..(i + 1) * n]
                    .iter()
                    .zip(&z_w)
                    .map(|(b, z)| b * z)
                    .sum()
            })
            .collect();
        let cs = p.c_sigma;
        let ps_coef = (cs * (2.0 - cs) * p.mu_eff).sqrt();
        let p_sigma: Vec<f64> = s
            .p_sigma
            .iter()
            .zip(&bz)
            .map(|(ps, v)| (1.0 - cs) * ps + ps_coef * v)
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

        // Rank-μ coefficients c_μ wᵢ°, in rank order; the negative weights are rescaled by
        // n / ‖z‖², the sample's squared Mahalanobis length, so that a long bad step cannot
        // remove more variance than a typical one (keeps C positive definite).
        let coefs: Vec<(usize, f64)> = order
            .iter()
            .enumerate()
            .map(|(rank, &k)| {
                let w = p.weights[rank];
                let w_circ = if w >= 0.0 {
                    w
                } else {
                    let z2: f64 = pending.z[k].iter().map(|v| v * v).sum();
                    // ‖z‖ = 0 has probability 0; then y = 0 and the term vanishes anyway.
                    if z2 > 0.0 { w * n as f64 / z2 } else { 0.0 }
                };
                (k, p.c_mu * w_circ)
            })
            .filter(|&(_, c)| c != 0.0)
            .collect();
        let delta_h = if h_sigma { 0.0 } else { cc * (2.0 - cc) };
        let sum_w: f64 = p.weights.iter().sum();
        let decay = 1.0 + p.c_1 * delta_h - p.c_1 - p.c_mu * sum_w;
        let mut cov = vec![0.0; n * n];
        for a in 0..n {
            for b in a..n {
                let mut v = decay * s.cov[a * n + b] + p.c_1 * p_c[a] * p_c[b];
                for &(k, c) in &coefs {
                    v += c * ys[k][a] * ys[k][b];
                }
                // Only the upper triangle is computed; mirroring keeps C exactly symmetric.
                cov[a * n + b] = v;
                cov[b * n + a] = v;
            }
        }

        let g = generation_of(iterations);
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(format!(
                "cmaes: sigma became {sigma} at generation {g} (the search diverged or \
                 collapsed; check the fitness or optimizer.sigma0)"
            ));
        }
        for (name, v) in [
            ("mean", &mean),
            ("p_sigma", &p_sigma),
            ("p_c", &p_c),
            ("covariance", &cov),
        ] {
            check_finite(name, v).map_err(|e| format!("cmaes: {e} at generation {g}"))?;
        }

        let (basis, axes, eigen_iteration) =
            if (iterations - s.eigen_iteration) as f64 >= p.eigen_gap() {
                let (b, d) =
                    decompose(&mut cov, n).map_err(|e| format!("cmaes: {e} at generation {g}"))?;
                (b, d, iterations)
            } else {
                (s.basis.clone(), s.axes.clone(), s.eigen_iteration)
            };

        Ok(State {
            config: s.config.clone(),
            genome_len: n,
            seed: s.seed,
            rng_sample: s.rng_sample.clone(),
            iterations,
            mean,
            sigma,
            cov,
            basis,
            axes,
            eigen_iteration,
            p_sigma,
            p_c,
            pending: None,
        })
    }

    /// Checks the invariants of the state (called on deserialisation).
    fn check(state: &State) -> Result<(), EvoError> {
        state.config.validate()?;
        let bad = |m: String| Err(EvoError::CorruptState(format!("cmaes: {m}")));
        let n = state.genome_len;
        if !(1..=MAX_CMAES_GENOME_LEN).contains(&n) {
            return bad(format!(
                "genome_len = {n}: must be between 1 and {MAX_CMAES_GENOME_LEN}"
            ));
        }
        if !derives_from(&state.rng_sample, state.seed, STREAM_SAMPLE) {
            return bad(format!(
                "rng_sample does not derive from seed {}",
                state.seed
            ));
        }
        for (name, v, len) in [
            ("mean", &state.mean, n),
            ("cov", &state.cov, n * n),
            ("basis", &state.basis, n * n),
            ("axes", &state.axes, n),
            ("p_sigma", &state.p_sigma, n),
            ("p_c", &state.p_c, n),
        ] {
            if v.len() != len {
                return bad(format!("{name} has {} entries, expected {len}", v.len()));
            }
            if let Err(e) = check_finite(name, v) {
                return bad(e);
            }
        }
        if !(state.sigma.is_finite() && state.sigma > 0.0) {
            return bad(format!("sigma = {}: must be finite and > 0", state.sigma));
        }
        if let Some(i) = state.axes.iter().position(|&d| d <= 0.0) {
            return bad(format!("axes[{i}] = {}: must be > 0", state.axes[i]));
        }
        for a in 0..n {
            for b in a + 1..n {
                if state.cov[a * n + b] != state.cov[b * n + a] {
                    return bad(format!("cov is not symmetric at ({a}, {b})"));
                }
            }
        }
        if state.eigen_iteration > state.iterations {
            return bad(format!(
                "eigen_iteration {} is after iteration {}",
                state.eigen_iteration, state.iterations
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

const CMAES_LEN_REASON: &str =
    "full CMA-ES keeps n×n matrices and decomposes them in O(n³); use sep-cmaes or snes";

/// Eigendecomposition of the symmetric `cov` (row-major n×n): returns B (row-major, eigenvector
/// j in column j) and D (square roots of the eigenvalues). If C's condition number exceeds
/// [`MAX_CONDITION`] (or an eigenvalue came out ≤ 0 through rounding), adds δ I to `cov` with
/// δ = (λ_max − MAX_CONDITION λ_min) / (MAX_CONDITION − 1), which leaves B unchanged and makes
/// the condition exactly MAX_CONDITION.
fn decompose(cov: &mut [f64], n: usize) -> Result<(Vec<f64>, Vec<f64>), String> {
    let m = DMatrix::from_row_slice(n, n, cov);
    // `try_new` with a bound on the QR sweeps instead of `new`, which loops until convergence
    // (the input is finite, so this bound is generous: typically two or three sweeps per
    // eigenvalue).
    let eig = SymmetricEigen::try_new(m, f64::EPSILON, 1000 + 100 * n)
        .ok_or_else(|| "the eigendecomposition of C did not converge".to_string())?;
    let mut values: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    if !(max.is_finite() && max > 0.0 && min.is_finite()) {
        return Err(format!(
            "C lost positive definiteness (eigenvalues in [{min}, {max}])"
        ));
    }
    if min < max / MAX_CONDITION {
        let delta = (max - MAX_CONDITION * min) / (MAX_CONDITION - 1.0);
        for i in 0..n {
            cov[i * n + i] += delta;
        }
        for v in &mut values {
            *v += delta;
        }
    }
    let axes: Vec<f64> = values.iter().map(|v| v.sqrt()).collect();
    if let Some(i) = axes.iter().position(|d| !(d.is_finite() && *d > 0.0)) {
        return Err(format!("axis {i} of C is {}", axes[i]));
    }
    let mut basis = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            basis[i * n + j] = eig.eigenvectors[(i, j)];
        }
    }
    check_finite("basis", &basis)?;
    Ok((basis, axes))
}

impl EsStrategy for Cmaes {
    type State = State;
    const NAME: &'static str = "cmaes";

    es_bookkeeping!();

    fn genome(&self, z: &[f64]) -> Vec<f64> {
        let y = self.y_of(z);
        let (m, sigma) = (&self.state.mean, self.state.sigma);
        m.iter().zip(&y).map(|(m, y)| m + sigma * y).collect()
    }

    fn updated(&self, pending: &Pending, fitness: &[f64]) -> Result<State, String> {
        Cmaes::updated(self, pending, fitness)
    }

    fn from_state(state: State) -> Result<Cmaes, EvoError> {
        Cmaes::check(&state)?;
        let n = state.genome_len;
        Ok(Cmaes {
            params: CmaParams::new(n, state.config.lambda(n)),
            state,
        })
    }
}

impl Serialize for Cmaes {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        es::serialize(self, serializer)
    }
}

impl<'de> Deserialize<'de> for Cmaes {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        es::deserialize(deserializer)
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // hand computations read best with indices
mod tests {
    use super::*;
    use crate::Optimizer;

    fn close(a: f64, b: f64, what: &str) {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
            "{what}: {a} vs {b}"
        );
    }

    /// n = 10, λ = 10, μ = 5, by hand from the tutorial's formulas (independently of
    /// `CmaParams::build`, with the numbers worked out in Python's float64).
    #[test]
    fn parameters_for_n10_by_hand() {
        let p = CmaParams::new(10, 10);
        assert_eq!((p.lambda, p.mu), (10, 5));
        // w'_i = ln(5.5) - ln(i).
        let raw: Vec<f64> = (1..=10).map(|i| 5.5f64.ln() - (i as f64).ln()).collect();
        let sp: f64 = raw[..5].iter().sum();
        for i in 0..5 {
            close(p.weights[i], raw[i] / sp, "positive weight");
        }
        close(
            p.weights[..5].iter().sum::<f64>(),
            1.0,
            "positive weights sum",
        );
        close(p.mu_eff, 3.1672992814107026, "mu_eff");
        close(p.mu_eff_minus, 3.989115019106924, "mu_eff_minus");
        close(p.c_sigma, 0.2844285879463675, "c_sigma"); // (mu_eff + 2) / (n + mu_eff + 5)
        close(p.d_sigma, 1.2844285879463675, "d_sigma"); // sqrt(2.167/11) - 1 < 0: 1 + c_sigma
        close(p.c_c, 0.29499038303562225, "c_c");
        close(p.c_1, 0.015283824524751714, "c_1"); // 2 / (11.3² + mu_eff)
        close(p.c_mu, 0.02015428276120838, "c_mu"); // 2 (mu_eff - 2 + 1/mu_eff) / (144 + mu_eff)
        // alpha_mu = 1 + c1/cmu = 1.758, alpha_mueff = 1 + 2*3.989/5.167 = 2.544,
        // alpha_posdef = (1 - c1 - cmu)/(10 cmu) = 4.786: the first one wins, so
        // c1 + cmu * sum(w) = 0 (no net decay of C).
        let neg: f64 = p.weights[5..].iter().sum();
        close(neg, -(1.0 + p.c_1 / p.c_mu), "negative weights sum");
        assert!((p.c_1 + p.c_mu * p.weights.iter().sum::<f64>()).abs() < 1e-15);
        let sn: f64 = raw[5..].iter().map(|w| w.abs()).sum();
        for i in 5..10 {
            close(p.weights[i], -neg * raw[i] / sn, "negative weight");
        }
        close(
            p.chi_n,
            10f64.sqrt() * (1.0 - 1.0 / 40.0 + 1.0 / 2100.0),
            "chi_n",
        );
        assert!(p.eigen_gap() < 1.0); // n = 10: decomposed every generation
    }

    #[test]
    fn weights_are_sorted_and_positive_ones_sum_to_one() {
        for (n, lambda) in [
            (1, 2),
            (1, 4),
            (2, 3),
            (5, 8),
            (10, 11),
            (100, 17),
            (300, 100),
        ] {
            for p in [CmaParams::new(n, lambda), CmaParams::separable(n, lambda)] {
                assert_eq!(p.weights.len(), lambda);
                assert_eq!(p.mu, lambda / 2);
                assert!(p.weights.windows(2).all(|w| w[0] >= w[1]), "{p:?}");
                assert!(p.weights[..p.mu].iter().all(|&w| w > 0.0));
                assert!(p.weights[p.mu..].iter().all(|&w| w <= 0.0));
                let sum: f64 = p.weights[..p.mu].iter().sum();
                assert!((sum - 1.0).abs() < 1e-14, "{sum}");
                assert!((1.0..=p.mu as f64 + 1e-12).contains(&p.mu_eff));
                for c in [p.c_sigma, p.c_c, p.c_1] {
                    assert!(c > 0.0 && c < 1.0, "{p:?}");
                }
                assert!(p.c_mu >= 0.0 && p.c_1 + p.c_mu <= 1.0, "{p:?}");
                // Positive definiteness bound on the negative weights.
                let neg: f64 = -p.weights[p.mu..].iter().sum::<f64>();
                assert!(
                    p.c_mu * neg * n as f64 <= 1.0 - p.c_1 - p.c_mu + 1e-12,
                    "{p:?}"
                );
            }
        }
        // λ odd: the middle weight is exactly 0.
        assert_eq!(CmaParams::new(10, 11).weights[5], 0.0);
    }

    #[test]
    fn separable_rates_are_scaled() {
        let (f, s) = (CmaParams::new(100, 17), CmaParams::separable(100, 17));
        close(s.c_1, f.c_1 * 34.0, "c_1 sep");
        close(s.c_mu, f.c_mu * 34.0, "c_mu sep");
        assert_eq!((s.c_sigma, s.d_sigma, s.c_c), (f.c_sigma, f.d_sigma, f.c_c));
        assert_eq!(s.weights[..s.mu], f.weights[..f.mu]);
    }

    #[test]
    fn first_batch_is_x0_plus_sigma0_z() {
        let cfg = EsConfig {
            x0: 1.0,
            sigma0: 0.5,
            ..EsConfig::default()
        };
        let mut es = Cmaes::new(&cfg, 4, 3).unwrap();
        let b = es.ask().unwrap();
        let z = es.state.pending.as_ref().unwrap().z.clone();
        for (x, z) in b.genomes.iter().zip(&z) {
            for (x, z) in x.iter().zip(z) {
                assert_eq!(*x, 1.0 + 0.5 * z);
            }
        }
    }

    #[test]
    fn regularisation_caps_the_condition() {
        let mut cov = vec![1.0, 0.0, 0.0, 1e-20];
        let (_, d) = decompose(&mut cov, 2).unwrap();
        let (max, min) = (d[0].max(d[1]).powi(2), d[0].min(d[1]).powi(2));
        assert!(
            (max / min / MAX_CONDITION - 1.0).abs() < 1e-6,
            "{max} {min}"
        );
        assert!(cov[3] > 1e-15);
        let mut bad = vec![-1.0, 0.0, 0.0, -2.0];
        assert!(decompose(&mut bad, 2).is_err());
    }

    #[test]
    fn genome_len_limits() {
        let c = EsConfig::default();
        assert_eq!(
            Cmaes::new(&c, 0, 0).unwrap_err().to_string(),
            "genome_len = 0: must be at least 1"
        );
        assert!(
            Cmaes::new(&c, 5400, 0)
                .unwrap_err()
                .to_string()
                .starts_with("genome_len = 5400: must be at most 2000 (full CMA-ES")
        );
        Cmaes::new(&c, 1, 0).unwrap();
    }
}
