//! Intelligent Trial and Error (Cully, Clune, Tarapore & Mouret, Nature 2015): recovery after
//! damage by trying a few elites of a behaviour map, chosen by a Gaussian process whose prior
//! mean is the map.
//!
//! The candidates are the map's elites, each a point `x_i` (its behaviour descriptor) with a
//! prior performance `P(x_i)` (its fitness in the map). After `t` trials with observed
//! performances `y_1..y_t` at the tried points `X_t`, the posterior over every candidate is
//!
//! ```text
//! μ_t(x)  = P(x) + k(x)ᵀ (K + σ²_n I)⁻¹ (y − P(X_t))
//! σ²_t(x) = k(x, x) − k(x)ᵀ (K + σ²_n I)⁻¹ k(x)
//! k(x, x') = (1 + √5 r/ρ + 5 r²/(3ρ²)) · exp(−√5 r/ρ),  r = ‖x − x'‖   (Matérn 5/2)
//! ```
//!
//! with `K_ij = k(x_i, x_j)` over the tried points, solved by a Cholesky factorisation
//! (nalgebra). The next trial is the untried candidate with the highest upper confidence bound
//! `μ_t(x) + κ σ_t(x)`; the search stops once the best observed performance reaches `α` times
//! the best predicted, `max_y ≥ α · max_x μ_t(x)`, or after `max_trials` trials.
//!
//! Performances are divided by the map's best prior (so the map runs up to 1, the scale of
//! Cully's speeds in m/s) before the GP sees them; the kernel's signal variance is 1, so `κ`
//! and `σ²_n` are in units of the map's best. The defaults are the paper's: ρ = 0.4, κ = 0.05,
//! α = 0.9, σ²_n = 0.001. Trials here are deterministic, so a tried candidate is never chosen
//! again (a second trial would tell nothing new).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::EvoError;

/// Settings of [`Ite`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IteConfig {
    /// Matérn-5/2 length scale ρ over descriptors (0.4).
    pub length_scale: f64,
    /// Exploration weight κ of the upper confidence bound `μ + κσ` (0.05).
    pub kappa: f64,
    /// Stop once a trial reaches this fraction of the best predicted performance (0.9).
    pub alpha: f64,
    /// Observation noise variance σ²_n, in units of the map's best squared (0.001).
    pub noise: f64,
    /// The most trials (20).
    pub max_trials: usize,
}

impl Default for IteConfig {
    fn default() -> Self {
        IteConfig {
            length_scale: 0.4,
            kappa: 0.05,
            alpha: 0.9,
            noise: 0.001,
            max_trials: 20,
        }
    }
}

impl IteConfig {
    fn validate(&self) -> Result<(), EvoError> {
        let bad = |field: &'static str, value: f64, allowed: &str| {
            Err(EvoError::InvalidConfig {
                field,
                value: value.to_string(),
                reason: format!("must be {allowed}"),
            })
        };
        if !(self.length_scale.is_finite() && self.length_scale > 0.0) {
            return bad("length_scale", self.length_scale, "finite and > 0");
        }
        if !(self.kappa.is_finite() && self.kappa >= 0.0) {
            return bad("kappa", self.kappa, "finite and ≥ 0");
        }
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return bad("alpha", self.alpha, "in (0, 1]");
        }
        if !(self.noise.is_finite() && self.noise > 0.0) {
            return bad("noise", self.noise, "finite and > 0");
        }
        if self.max_trials == 0 {
            return bad("max_trials", 0.0, "at least 1");
        }
        Ok(())
    }
}

/// Why the search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IteStop {
    /// A trial reached `α` times the best predicted performance.
    Reached,
    /// `max_trials` trials were run.
    MaxTrials,
    /// Every candidate was tried.
    Exhausted,
}

/// The Matérn-5/2 kernel with unit variance at distance `r`, length scale `rho`.
pub fn matern52(r: f64, rho: f64) -> f64 {
    let s = 5f64.sqrt() * r / rho;
    (1.0 + s + s * s / 3.0) * (-s).exp()
}

/// One Intelligent Trial and Error search over a fixed set of candidates.
#[derive(Clone, Debug)]
pub struct Ite {
    cfg: IteConfig,
    points: Vec<Vec<f64>>,
    /// Priors divided by `scale`.
    prior: Vec<f64>,
    scale: f64,
    /// (candidate, observed performance ÷ scale), in trial order.
    tried: Vec<(usize, f64)>,
    /// The scaled posterior (mean, sd) after the last tell: computed once per trial, read by
    /// `stopped`, `next` and `posterior`.
    post: (Vec<f64>, Vec<f64>),
}

/// The posterior at every candidate, in the map's units.
#[derive(Clone, Debug, PartialEq)]
pub struct Posterior {
    /// `μ_t(x_i)`.
    pub mean: Vec<f64>,
    /// `σ_t(x_i)`.
    pub sd: Vec<f64>,
}

impl Ite {
    /// A search over `points` (descriptors, all of one length) with prior performances
    /// `prior` (the map's fitnesses, best > 0).
    pub fn new(points: Vec<Vec<f64>>, prior: Vec<f64>, cfg: IteConfig) -> Result<Ite, EvoError> {
        cfg.validate()?;
        if points.is_empty() || points.len() != prior.len() {
            return Err(EvoError::InvalidConfig {
                field: "ite.points",
                value: format!("{} points and {} priors", points.len(), prior.len()),
                reason: "need as many of each, at least one".into(),
            });
        }
        let d = points[0].len();
        if let Some(i) = points
            .iter()
            .position(|p| p.len() != d || p.iter().any(|v| !v.is_finite()))
        {
            return Err(EvoError::InvalidConfig {
                field: "ite.points",
                value: format!("point {i} ({} values)", points[i].len()),
                reason: format!("every point needs {d} finite values"),
            });
        }
        if let Some(i) = prior.iter().position(|v| !v.is_finite()) {
            return Err(EvoError::InvalidConfig {
                field: "ite.prior",
                value: format!("prior {i} = {}", prior[i]),
                reason: "must be finite".into(),
            });
        }
        let scale = prior.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if scale <= 0.0 {
            return Err(EvoError::InvalidConfig {
                field: "ite.prior",
                value: format!("best prior {scale}"),
                reason: "must be > 0 (performances are scaled by it)".into(),
            });
        }
        let prior: Vec<f64> = prior.iter().map(|p| p / scale).collect();
        let post = (prior.clone(), vec![1.0; prior.len()]);
        Ok(Ite {
            prior,
            cfg,
            points,
            scale,
            tried: Vec::new(),
            post,
        })
    }

    /// The settings.
    pub fn config(&self) -> &IteConfig {
        &self.cfg
    }

    /// The trials told so far: (candidate, observed performance), in order.
    pub fn trials(&self) -> Vec<(usize, f64)> {
        self.tried
            .iter()
            .map(|&(i, y)| (i, y * self.scale))
            .collect()
    }

    /// The best trial so far: (candidate, observed performance).
    pub fn best(&self) -> Option<(usize, f64)> {
        self.tried
            .iter()
            .copied()
            .reduce(|a, b| if b.1 > a.1 { b } else { a })
            .map(|(i, y)| (i, y * self.scale))
    }

    fn dist(&self, a: usize, b: usize) -> f64 {
        let (x, y) = (&self.points[a], &self.points[b]);
        x.iter()
            .zip(y)
            .map(|(p, q)| (p - q) * (p - q))
            .sum::<f64>()
            .sqrt()
    }

    /// The posterior mean and standard deviation at every candidate (the map's units).
    pub fn posterior(&self) -> Posterior {
        let (mean, sd) = &self.post;
        Posterior {
            mean: mean.iter().map(|m| m * self.scale).collect(),
            sd: sd.iter().map(|s| s * self.scale).collect(),
        }
    }

    fn posterior_scaled(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.points.len();
        let t = self.tried.len();
        if t == 0 {
            return (self.prior.clone(), vec![1.0; n]);
        }
        let rho = self.cfg.length_scale;
        let k = DMatrix::from_fn(t, t, |i, j| {
            let base = matern52(self.dist(self.tried[i].0, self.tried[j].0), rho);
            if i == j { base + self.cfg.noise } else { base }
        });
        // K + σ²I is symmetric positive definite for σ² > 0 (a Matérn Gram matrix is PSD).
        let chol = k
            .cholesky()
            .expect("a Matérn Gram matrix plus noise on the diagonal is positive definite");
        let resid = DVector::from_iterator(t, self.tried.iter().map(|&(i, y)| y - self.prior[i]));
        let w = chol.solve(&resid);
        let l = chol.l();
        let mut mean = Vec::with_capacity(n);
        let mut sd = Vec::with_capacity(n);
        for c in 0..n {
            let ks = DVector::from_iterator(
                t,
                self.tried
                    .iter()
                    .map(|&(i, _)| matern52(self.dist(c, i), rho)),
            );
            mean.push(self.prior[c] + ks.dot(&w));
            let v = l
                .solve_lower_triangular(&ks)
                .expect("the Cholesky factor has a positive diagonal");
            sd.push((1.0 - v.norm_squared()).max(0.0).sqrt());
        }
        (mean, sd)
    }

    /// Why the search is over, or `None` while it goes on.
    pub fn stopped(&self) -> Option<IteStop> {
        if let Some((_, best)) = self.best() {
            let top = self
                .post
                .0
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            if best / self.scale >= self.cfg.alpha * top {
                return Some(IteStop::Reached);
            }
        }
        if self.tried.len() >= self.cfg.max_trials {
            return Some(IteStop::MaxTrials);
        }
        if self.tried.len() >= self.points.len() {
            return Some(IteStop::Exhausted);
        }
        None
    }

    /// The next candidate to try: the untried one with the highest `μ + κσ` (the lowest index
    /// on a tie), or `None` once [`Ite::stopped`].
    pub fn next(&self) -> Option<usize> {
        if self.stopped().is_some() {
            return None;
        }
        let (mean, sd) = &self.post;
        let mut best: Option<(usize, f64)> = None;
        for c in 0..self.points.len() {
            if self.tried.iter().any(|&(i, _)| i == c) {
                continue;
            }
            let ucb = mean[c] + self.cfg.kappa * sd[c];
            if best.is_none_or(|(_, b)| ucb > b) {
                best = Some((c, ucb));
            }
        }
        best.map(|(c, _)| c)
    }

    /// Records the performance observed when candidate `index` was tried.
    pub fn tell(&mut self, index: usize, performance: f64) -> Result<(), EvoError> {
        if index >= self.points.len() {
            return Err(EvoError::InvalidConfig {
                field: "ite.candidate",
                value: index.to_string(),
                reason: format!("there are {} candidates", self.points.len()),
            });
        }
        if !performance.is_finite() {
            return Err(EvoError::InvalidConfig {
                field: "ite.performance",
                value: format!("{performance} (candidate {index})"),
                reason: "must be finite".into(),
            });
        }
        self.tried.push((index, performance / self.scale));
        self.post = self.posterior_scaled();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The posterior by the textbook formula with an explicit inverse (no Cholesky).
    fn naive(ite: &Ite, c: usize) -> (f64, f64) {
        let t = ite.tried.len();
        let rho = ite.cfg.length_scale;
        let k = DMatrix::from_fn(t, t, |i, j| {
            matern52(ite.dist(ite.tried[i].0, ite.tried[j].0), rho)
                + if i == j { ite.cfg.noise } else { 0.0 }
        });
        let inv = k.try_inverse().unwrap();
        let ks = DVector::from_fn(t, |i, _| matern52(ite.dist(c, ite.tried[i].0), rho));
        let r = DVector::from_fn(t, |i, _| ite.tried[i].1 - ite.prior[ite.tried[i].0]);
        let m = ite.prior[c] + (ks.transpose() * &inv * r)[0];
        let v = 1.0 - (ks.transpose() * &inv * &ks)[0];
        (m * ite.scale, v.max(0.0).sqrt() * ite.scale)
    }

    fn line(n: usize) -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| vec![i as f64 / (n - 1) as f64, 0.5])
            .collect()
    }

    #[test]
    fn matern_is_one_at_zero_and_decays() {
        assert_eq!(matern52(0.0, 0.4), 1.0);
        // (1 + √5 + 5/3) e^{−√5} at r = ρ.
        let s5 = 5f64.sqrt();
        assert!((matern52(0.4, 0.4) - (1.0 + s5 + 5.0 / 3.0) * (-s5).exp()).abs() < 1e-15);
        assert!(matern52(0.1, 0.4) > matern52(0.2, 0.4));
    }

    #[test]
    fn the_posterior_matches_the_textbook_formula_and_interpolates() {
        let prior: Vec<f64> = (0..11).map(|i| 2.0 + (i as f64 * 0.7).sin()).collect();
        let mut ite = Ite::new(line(11), prior.clone(), IteConfig::default()).unwrap();
        // Before any trial the posterior is the prior with the kernel's unit variance.
        let p0 = ite.posterior();
        assert_eq!(p0.mean, prior);
        assert!(p0.sd.iter().all(|s| (s - ite.scale).abs() < 1e-12));
        ite.tell(3, 0.5).unwrap();
        ite.tell(8, 1.0).unwrap();
        let p = ite.posterior();
        for c in 0..11 {
            let (m, s) = naive(&ite, c);
            assert!((p.mean[c] - m).abs() < 1e-10, "{c}: {} vs {m}", p.mean[c]);
            assert!((p.sd[c] - s).abs() < 1e-8, "{c}: {} vs {s}", p.sd[c]);
        }
        // Near-interpolation at a tried point (noise 0.001 of the scale).
        assert!((p.mean[3] - 0.5).abs() < 0.05, "{}", p.mean[3]);
        assert!(p.sd[3] < 0.05 * ite.scale);
    }

    #[test]
    fn it_moves_away_from_a_broken_region_and_stops_at_ninety_percent() {
        // The map says the right end is best; the damage breaks the right half.
        let n = 41;
        let pts = line(n);
        let prior: Vec<f64> = pts.iter().map(|p| 1.0 + p[0]).collect();
        let truth = |i: usize| {
            if pts[i][0] > 0.5 {
                0.1
            } else {
                1.0 + pts[i][0]
            }
        };
        let mut ite = Ite::new(pts.clone(), prior, IteConfig::default()).unwrap();
        assert_eq!(ite.next(), Some(n - 1), "first the map's best");
        while let Some(c) = ite.next() {
            ite.tell(c, truth(c)).unwrap();
        }
        let (best, y) = ite.best().unwrap();
        assert_eq!(ite.stopped(), Some(IteStop::Reached));
        assert!(pts[best][0] <= 0.5, "found a working gait: {best}");
        assert!(y >= 0.9 * ite.posterior().mean.iter().copied().fold(0.0, f64::max));
        assert!(ite.trials().len() < 20, "{} trials", ite.trials().len());
    }

    #[test]
    fn bad_settings_are_one_line_errors_naming_the_field() {
        let e = Ite::new(
            line(3),
            vec![1.0; 3],
            IteConfig {
                length_scale: 0.0,
                ..IteConfig::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("length_scale = 0"), "{e}");
        let e = Ite::new(line(3), vec![-1.0; 3], IteConfig::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("best prior"), "{e}");
        assert!(Ite::new(line(3), vec![1.0; 2], IteConfig::default()).is_err());
    }
}
