//! Benchmark functions (minimised, exactly as pycma's `cma.ff` defines them) and
//! [`minimize`], which runs any [`Algorithm`] on one of them and counts evaluations to a target.
//!
//! ```
//! use scope_evo::{Algorithm, Function, minimize};
//!
//! // CMA-ES on the 10-gene ellipsoid from x0 = (1, …, 1), σ0 = 0.5, to f <= 1e-8.
//! let r = minimize(Algorithm::Cmaes, Function::Ellipsoid, 10, 1, 1.0, 0.5, 1e-8, 20_000, None)?;
//! assert!(r.reached && r.best_f <= 1e-8);
//! let hit = r.evaluations_to_target.unwrap();
//! // It stopped at the end of the generation (λ = 10) of the first hit.
//! assert!(hit <= r.evaluations && r.evaluations < hit + 10 && r.evaluations % 10 == 0);
//! # Ok::<(), scope_evo::EvoError>(())
//! ```

use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::{Algorithm, es::invalid};
use crate::{AnyOptimizer, EsConfig, EvoError, GaConfig, Optimizer};

/// A test function to minimise, as pycma 4.x defines it in `cma.ff` (`cma.fitness_functions`).
/// x = (x₁, …, xₙ).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Function {
    /// `sphere`: Σ xᵢ² (`cma.ff.sphere`). Minimum 0 at 0.
    Sphere,
    /// `ellipsoid` (alias `elli`): Σ 10^(6(i−1)/(n−1)) xᵢ², condition 10⁶ (`cma.ff.elli`); xᵢ²
    /// for n = 1. Minimum 0 at 0.
    Ellipsoid,
    /// `cigar`: x₁² + 10⁶ Σᵢ≥₂ xᵢ² (`cma.ff.cigar`): one long axis. Minimum 0 at 0.
    Cigar,
    /// `discus` (alias `tablet`): 10⁶ x₁² + Σᵢ≥₂ xᵢ², one short axis. pycma has no function
    /// called discus; this is its `cma.ff.tablet`. Minimum 0 at 0.
    Discus,
    /// `rosenbrock` (alias `rosen`): Σᵢ<ₙ 100 (xᵢ² − xᵢ₊₁)² + (1 − xᵢ)² (`cma.ff.rosen`; 0 for
    /// n = 1). Minimum 0 at (1, …, 1).
    Rosenbrock,
    /// `rastrigin`: 10 n + Σ (xᵢ² − 10 cos 2πxᵢ) (`cma.ff.rastrigin`), highly multimodal.
    /// Minimum 0 at 0.
    Rastrigin,
}

impl Function {
    /// All of them, in declaration order.
    pub const ALL: [Function; 6] = [
        Function::Sphere,
        Function::Ellipsoid,
        Function::Cigar,
        Function::Discus,
        Function::Rosenbrock,
        Function::Rastrigin,
    ];

    /// The name: `sphere`, `ellipsoid`, `cigar`, `discus`, `rosenbrock` or `rastrigin`.
    pub fn name(self) -> &'static str {
        match self {
            Function::Sphere => "sphere",
            Function::Ellipsoid => "ellipsoid",
            Function::Cigar => "cigar",
            Function::Discus => "discus",
            Function::Rosenbrock => "rosenbrock",
            Function::Rastrigin => "rastrigin",
        }
    }

    /// The function called `name`: a [`Function::name`], or pycma's name (`elli`, `tablet`,
    /// `rosen`). The error names the field `function` and lists the names.
    pub fn parse(name: &str) -> Result<Function, EvoError> {
        let alias = match name {
            "elli" => Some(Function::Ellipsoid),
            "tablet" => Some(Function::Discus),
            "rosen" => Some(Function::Rosenbrock),
            _ => None,
        };
        alias
            .or_else(|| Function::ALL.into_iter().find(|f| f.name() == name))
            .ok_or_else(|| {
                invalid(
                    "function",
                    format!("{name:?}"),
                    "must be one of sphere, ellipsoid, cigar, discus, rosenbrock, rastrigin",
                )
            })
    }

    /// f(x). Any length, including 0 (an empty sum: 0, or 10·0 for rastrigin).
    pub fn eval(self, x: &[f64]) -> f64 {
        let n = x.len();
        let sq = |v: &[f64]| v.iter().map(|v| v * v).sum::<f64>();
        match self {
            Function::Sphere => sq(x),
            Function::Ellipsoid if n <= 1 => sq(x),
            Function::Ellipsoid => x
                .iter()
                .enumerate()
                .map(|(i, v)| 10f64.powf(6.0 * i as f64 / (n - 1) as f64) * v * v)
                .sum(),
            Function::Cigar if n == 0 => 0.0,
            Function::Cigar => x[0] * x[0] + 1e6 * sq(&x[1..]),
            Function::Discus if n == 0 => 0.0,
            Function::Discus => 1e6 * x[0] * x[0] + sq(&x[1..]),
            Function::Rosenbrock => x
                .windows(2)
                .map(|w| 100.0 * (w[0] * w[0] - w[1]).powi(2) + (1.0 - w[0]).powi(2))
                .sum(),
            Function::Rastrigin => {
                10.0 * n as f64
                    + x.iter()
                        .map(|v| v * v - 10.0 * (2.0 * PI * v).cos())
                        .sum::<f64>()
            }
        }
    }
}

impl fmt::Display for Function {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Function {
    type Err = EvoError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Function::parse(s)
    }
}

/// What [`minimize`] found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MinimizeResult {
    /// Function evaluations made (at most `max_evals`).
    pub evaluations: u64,
    /// The 1-based index of the first evaluation with f ≤ target, if any.
    pub evaluations_to_target: Option<u64>,
    /// The smallest f seen.
    pub best_f: f64,
    /// Whether f ≤ target was reached.
    pub reached: bool,
}

/// Minimises `function` in `dim` dimensions with `algorithm` (seeded with `seed`) until an
/// evaluation reaches f ≤ `target` or `max_evals` evaluations are spent.
///
/// Evaluations are counted one at a time in batch order, so `evaluations_to_target` is the
/// index of the first evaluation with f ≤ target; the run then stops at the end of that
/// generation (the batch is still told), or, out of budget, in the middle of a batch (the
/// partial batch is not told).
///
/// - The evolution strategies start at mean (x0, …, x0) with step size σ0 and `popsize` λ
///   (`None`: their default 4 + ⌊3 ln n⌋); see [`EsConfig`].
/// - The steady-state GA uses [`GaConfig`]'s defaults except: initial genes uniform in
///   [x0 − √3 σ0, x0 + √3 σ0] (so their standard deviation is σ0, like an ES's first batch),
///   mutation σ = σ0, mutation rate 1/dim (one mutated gene per child on average: the
///   paper's 0.003 is meant for 5400 genes), population `popsize` (`None`: 100, at least 4)
///   and tournament min(5, population).
///
/// The optimisers maximise, so they are told −f; a NaN f (which only overflowing inputs
/// produce) is told as −∞, the worst fitness.
///
/// Errors, as one-line [`EvoError::InvalidConfig`]: `dim` 0, `popsize` < 2, `sigma0` not
/// finite or ≤ 0, `x0` not finite, `target` NaN, `max_evals` 0, and whatever the optimiser
/// rejects (e.g. the GA's `genome_len = 1`).
#[allow(clippy::too_many_arguments)] // the `scope optimize` CLI's flags, one to one
pub fn minimize(
    algorithm: Algorithm,
    function: Function,
    dim: usize,
    seed: u64,
    x0: f64,
    sigma0: f64,
    target: f64,
    max_evals: u64,
    popsize: Option<usize>,
) -> Result<MinimizeResult, EvoError> {
    if dim == 0 {
        return Err(invalid("dim", dim, "must be at least 1"));
    }
    if let Some(p) = popsize
        && p < 2
    {
        return Err(invalid("popsize", p, "must be at least 2"));
    }
    if !(sigma0.is_finite() && sigma0 > 0.0) {
        return Err(invalid("sigma0", sigma0, "must be a finite number > 0"));
    }
    if !x0.is_finite() {
        return Err(invalid("x0", x0, "must be finite"));
    }
    if target.is_nan() {
        return Err(invalid("target", target, "must be a number"));
    }
    if max_evals == 0 {
        return Err(invalid("max_evals", max_evals, "must be at least 1"));
    }
    let es = EsConfig {
        sigma0,
        popsize,
        x0,
    };
    let population = popsize.unwrap_or(GaConfig::default().population);
    let half_width = 3f64.sqrt() * sigma0;
    let ga = GaConfig {
        population,
        init_low: x0 - half_width,
        init_high: x0 + half_width,
        tournament: population.min(GaConfig::default().tournament),
        mutation_rate: 1.0 / dim as f64,
        mutation_sigma: sigma0,
        ..GaConfig::default()
    };
    let mut opt = AnyOptimizer::new(algorithm, &ga, &es, dim, seed)?;

    let mut evaluations = 0u64;
    let mut evaluations_to_target = None;
    let mut best_f = f64::INFINITY;
    loop {
        let batch = opt.ask()?;
        let mut fitness = Vec::with_capacity(batch.genomes.len());
        for genome in &batch.genomes {
            if evaluations == max_evals {
                break;
            }
            let f = function.eval(genome);
            evaluations += 1;
            // `<` is false for NaN, so best_f stays a number if any f was.
            if f < best_f {
                best_f = f;
            }
            if f <= target && evaluations_to_target.is_none() {
                evaluations_to_target = Some(evaluations);
            }
            fitness.push(if f.is_nan() { f64::NEG_INFINITY } else { -f });
        }
        if fitness.len() < batch.genomes.len() {
            break; // out of budget mid-batch
        }
        opt.tell(&fitness)?;
        if evaluations_to_target.is_some() || evaluations == max_evals {
            break;
        }
    }
    Ok(MinimizeResult {
        evaluations,
        evaluations_to_target,
        best_f,
        reached: evaluations_to_target.is_some(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn functions_by_hand() {
        let x = [1.0, -2.0, 0.5];
        assert_eq!(Function::Sphere.eval(&x), 5.25);
        // 10^0·1 + 10^3·4 + 10^6·0.25
        assert_eq!(Function::Ellipsoid.eval(&x), 1.0 + 4000.0 + 250_000.0);
        assert_eq!(Function::Ellipsoid.eval(&[3.0]), 9.0);
        assert_eq!(Function::Cigar.eval(&x), 1.0 + 1e6 * 4.25);
        assert_eq!(Function::Discus.eval(&x), 1e6 + 4.25);
        // 100 (1 + 2)² + 0 + 100 (4 − 0.5)² + 9
        assert_eq!(Function::Rosenbrock.eval(&x), 900.0 + 1225.0 + 9.0);
        assert_eq!(Function::Rosenbrock.eval(&[1.0; 7]), 0.0);
        assert_eq!(Function::Rastrigin.eval(&[0.0; 4]), 0.0);
        // cos(2π·0.5) = −1, cos(2π) = 1: 30 + (1 − 10) + (4 − 10) + (0.25 + 10)
        let r = Function::Rastrigin.eval(&x);
        assert!((r - (30.0 - 9.0 - 6.0 + 10.25)).abs() < 1e-12, "{r}");
        for f in Function::ALL {
            assert_eq!(f.eval(&[]), 0.0, "{f}");
        }
    }

    #[test]
    fn names_and_pycma_aliases() {
        for f in Function::ALL {
            assert_eq!(Function::parse(f.name()).unwrap(), f);
            assert_eq!(f.to_string().parse::<Function>().unwrap(), f);
        }
        assert_eq!(Function::parse("elli").unwrap(), Function::Ellipsoid);
        assert_eq!(Function::parse("tablet").unwrap(), Function::Discus);
        assert_eq!(Function::parse("rosen").unwrap(), Function::Rosenbrock);
        assert!(
            Function::parse("ackley")
                .unwrap_err()
                .to_string()
                .starts_with("function = \"ackley\": must be one of sphere")
        );
    }

    #[test]
    fn bad_arguments_are_one_line_errors() {
        use Algorithm::Cmaes;
        use Function::Sphere;
        let e = |r: Result<MinimizeResult, EvoError>| r.unwrap_err().to_string();
        assert_eq!(
            e(minimize(Cmaes, Sphere, 0, 1, 1.0, 0.5, 1e-8, 100, None)),
            "dim = 0: must be at least 1"
        );
        assert_eq!(
            e(minimize(Cmaes, Sphere, 3, 1, 1.0, 0.5, 1e-8, 100, Some(1))),
            "popsize = 1: must be at least 2"
        );
        assert_eq!(
            e(minimize(Cmaes, Sphere, 3, 1, 1.0, 0.0, 1e-8, 100, None)),
            "sigma0 = 0: must be a finite number > 0"
        );
        assert_eq!(
            e(minimize(
                Cmaes,
                Sphere,
                3,
                1,
                1.0,
                f64::NAN,
                1e-8,
                100,
                None
            )),
            "sigma0 = NaN: must be a finite number > 0"
        );
        assert_eq!(
            e(minimize(Cmaes, Sphere, 3, 1, 1.0, 0.5, 1e-8, 0, None)),
            "max_evals = 0: must be at least 1"
        );
        assert_eq!(
            e(minimize(
                Algorithm::Ssga,
                Sphere,
                3,
                1,
                1.0,
                0.5,
                1e-8,
                100,
                Some(3)
            )),
            "ga.population = 3: must be between 4 and 100000"
        );
        for msg in [
            e(minimize(Cmaes, Sphere, 0, 1, 1.0, 0.5, 1e-8, 100, None)),
            e(minimize(
                Algorithm::Ssga,
                Sphere,
                1,
                1,
                1.0,
                0.5,
                1e-8,
                100,
                None,
            )),
        ] {
            assert!(!msg.contains('\n'), "{msg}");
        }
    }

    #[test]
    fn budget_and_counting() {
        // Out of budget mid-batch: exactly max_evals evaluations.
        let r = minimize(
            Algorithm::Snes,
            Function::Rastrigin,
            10,
            3,
            3.0,
            0.5,
            -1.0,
            95,
            None,
        )
        .unwrap();
        assert_eq!(
            (r.evaluations, r.reached, r.evaluations_to_target),
            (95, false, None)
        );
        assert!(r.best_f.is_finite() && r.best_f > 0.0);
        // A target the first evaluation already meets: hit at 1, stop after batch 0.
        for a in Algorithm::FITNESS_ONLY {
            let r = minimize(a, Function::Sphere, 4, 3, 0.0, 0.5, 100.0, 10_000, None).unwrap();
            assert_eq!(r.evaluations_to_target, Some(1), "{a}");
            let batch0 = if a == Algorithm::Ssga { 100 } else { 8 };
            assert_eq!(r.evaluations, batch0, "{a}");
        }
    }

    #[test]
    fn every_algorithm_makes_progress_on_the_sphere() {
        for a in Algorithm::FITNESS_ONLY {
            let r = minimize(a, Function::Sphere, 5, 11, 1.0, 0.5, 1e-3, 20_000, None).unwrap();
            assert!(r.reached, "{a}: {r:?}");
        }
    }
}
