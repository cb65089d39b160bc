//! [`GaConfig`]: every number of the steady-state GA, with the paper's values as defaults.

use serde::{Deserialize, Serialize};

use crate::EvoError;

/// The smallest tournament: two parents plus two *different* individuals for the children to
/// replace, so parents always survive their own generation.
pub const MIN_TOURNAMENT: usize = 4;

/// The largest population accepted (a guard against typos that would allocate gigabytes).
pub const MAX_POPULATION: usize = 100_000;

/// What happens when the two children of a generation come back from evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Replacement {
    /// The paper's rule: child A replaces the worst of the tournament and child B the second
    /// worst, always, even if the child is worse.
    #[default]
    Always,
    /// A child replaces its target only if it is strictly fitter (ties keep the incumbent).
    IfBetter,
}

/// Configuration of [`SteadyStateGa`](crate::SteadyStateGa). `Default` is the paper's protocol
/// (reference sheet §5).
///
/// Deserialises with `deny_unknown_fields`; missing fields take their defaults. Call
/// [`GaConfig::validate`] (done by `SteadyStateGa::new`) before use.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GaConfig {
    /// Number of individuals, `MIN_TOURNAMENT..=MAX_POPULATION`. Paper: 100.
    pub population: usize,
    /// Lower bound of the initial genes (uniform in `[init_low, init_high]`). Paper: −1.
    pub init_low: f64,
    /// Upper bound of the initial genes. Paper: 1.
    pub init_high: f64,
    /// Distinct individuals drawn per tournament, `MIN_TOURNAMENT..=population`. Paper: 5.
    pub tournament: usize,
    /// Per-gene mutation probability, in `[0, 1]`. Paper: 0.003.
    pub mutation_rate: f64,
    /// Standard deviation σ of the Gaussian added to a mutated gene, `>= 0`. Paper: 0.5.
    pub mutation_sigma: f64,
    /// Replacement rule for the children. Paper: [`Replacement::Always`].
    pub replacement: Replacement,
    /// Never replace the population's current best individual. Paper: `false`.
    ///
    /// With the tournament rule (children replace the two worst of a tournament of at least
    /// [`MIN_TOURNAMENT`]) the population's best always ranks first in any tournament it is drawn
    /// into, so it is never a target and the paper's scheme is *already* elitist: this flag is an
    /// enforced guarantee rather than a change of behaviour, kept so that future replacement
    /// rules honour it too.
    pub elitism: bool,
}

impl Default for GaConfig {
    fn default() -> Self {
        GaConfig {
            population: 100,
            init_low: -1.0,
            init_high: 1.0,
            tournament: 5,
            mutation_rate: 0.003,
            mutation_sigma: 0.5,
            replacement: Replacement::Always,
            elitism: false,
        }
    }
}

fn invalid(field: &'static str, value: impl ToString, reason: impl Into<String>) -> EvoError {
    EvoError::InvalidConfig {
        field,
        value: value.to_string(),
        reason: reason.into(),
    }
}

impl GaConfig {
    /// Checks every field; the error names the field (`ga.<name>`), its value and the allowed
    /// range, e.g. `ga.tournament = 120: must be between 4 and ga.population (100)`.
    pub fn validate(&self) -> Result<(), EvoError> {
        if !(MIN_TOURNAMENT..=MAX_POPULATION).contains(&self.population) {
            return Err(invalid(
                "ga.population",
                self.population,
                format!("must be between {MIN_TOURNAMENT} and {MAX_POPULATION}"),
            ));
        }
        if !self.init_low.is_finite() {
            return Err(invalid("ga.init_low", self.init_low, "must be finite"));
        }
        if !self.init_high.is_finite() {
            return Err(invalid("ga.init_high", self.init_high, "must be finite"));
        }
        if self.init_low >= self.init_high {
            return Err(invalid(
                "ga.init_low",
                self.init_low,
                format!("must be less than ga.init_high ({})", self.init_high),
            ));
        }
        if !(self.init_high - self.init_low).is_finite() {
            return Err(invalid(
                "ga.init_high",
                self.init_high,
                format!(
                    "ga.init_high - ga.init_low must be finite (ga.init_low = {})",
                    self.init_low
                ),
            ));
        }
        if !(MIN_TOURNAMENT..=self.population).contains(&self.tournament) {
            return Err(invalid(
                "ga.tournament",
                self.tournament,
                format!(
                    "must be between {MIN_TOURNAMENT} and ga.population ({}) \
                     (two parents plus the two individuals the children replace)",
                    self.population
                ),
            ));
        }
        // `contains` is false for NaN, so NaN is rejected here too.
        if !(0.0..=1.0).contains(&self.mutation_rate) {
            return Err(invalid(
                "ga.mutation_rate",
                self.mutation_rate,
                "must be between 0 and 1",
            ));
        }
        if !(self.mutation_sigma.is_finite() && self.mutation_sigma >= 0.0) {
            return Err(invalid(
                "ga.mutation_sigma",
                self.mutation_sigma,
                "must be finite and >= 0",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(cfg: GaConfig) -> String {
        match cfg.validate() {
            Err(e) => e.to_string(),
            Ok(()) => panic!("config {cfg:?} unexpectedly valid"),
        }
    }

    #[test]
    fn default_is_the_paper_and_valid() {
        let c = GaConfig::default();
        assert_eq!(c.population, 100);
        assert_eq!((c.init_low, c.init_high), (-1.0, 1.0));
        assert_eq!(c.tournament, 5);
        assert_eq!(c.mutation_rate, 0.003);
        assert_eq!(c.mutation_sigma, 0.5);
        assert_eq!(c.replacement, Replacement::Always);
        assert!(!c.elitism);
        c.validate().unwrap();
    }

    #[test]
    fn population_out_of_range() {
        let c = GaConfig {
            population: 0,
            ..GaConfig::default()
        };
        assert_eq!(msg(c), "ga.population = 0: must be between 4 and 100000");
        let c = GaConfig {
            population: 3,
            tournament: 3,
            ..GaConfig::default()
        };
        assert_eq!(msg(c), "ga.population = 3: must be between 4 and 100000");
    }

    #[test]
    fn negative_population_is_rejected_by_deserialisation() {
        let e = serde_json::from_str::<GaConfig>(r#"{"population": -5}"#).unwrap_err();
        assert!(e.to_string().contains("-5"), "{e}");
    }

    #[test]
    fn unknown_field_is_rejected() {
        let e = serde_json::from_str::<GaConfig>(r#"{"populaton": 50}"#).unwrap_err();
        assert!(e.to_string().contains("populaton"), "{e}");
    }

    #[test]
    fn missing_fields_take_defaults() {
        let c: GaConfig =
            serde_json::from_str(r#"{"tournament": 7, "replacement": "if_better"}"#).unwrap();
        assert_eq!(c.tournament, 7);
        assert_eq!(c.replacement, Replacement::IfBetter);
        assert_eq!(c.population, 100);
    }

    #[test]
    fn tournament_out_of_range() {
        let c = GaConfig {
            tournament: 120,
            ..GaConfig::default()
        };
        assert_eq!(
            msg(c),
            "ga.tournament = 120: must be between 4 and ga.population (100) \
             (two parents plus the two individuals the children replace)"
        );
        let c = GaConfig {
            tournament: 3,
            ..GaConfig::default()
        };
        assert!(msg(c).starts_with("ga.tournament = 3: must be between 4"));
        // The bounds themselves are allowed.
        for t in [4, 100] {
            GaConfig {
                tournament: t,
                ..GaConfig::default()
            }
            .validate()
            .unwrap();
        }
    }

    #[test]
    fn mutation_rate_out_of_range() {
        for (r, shown) in [(-0.1, "-0.1"), (1.5, "1.5"), (f64::NAN, "NaN")] {
            let c = GaConfig {
                mutation_rate: r,
                ..GaConfig::default()
            };
            assert_eq!(
                msg(c),
                format!("ga.mutation_rate = {shown}: must be between 0 and 1")
            );
        }
        for r in [0.0, 1.0] {
            GaConfig {
                mutation_rate: r,
                ..GaConfig::default()
            }
            .validate()
            .unwrap();
        }
    }

    #[test]
    fn mutation_sigma_invalid() {
        for (s, shown) in [(f64::NAN, "NaN"), (-0.5, "-0.5"), (f64::INFINITY, "inf")] {
            let c = GaConfig {
                mutation_sigma: s,
                ..GaConfig::default()
            };
            assert_eq!(
                msg(c),
                format!("ga.mutation_sigma = {shown}: must be finite and >= 0")
            );
        }
    }

    #[test]
    fn init_range_invalid() {
        let c = GaConfig {
            init_low: 1.0,
            init_high: 1.0,
            ..GaConfig::default()
        };
        assert_eq!(
            msg(c),
            "ga.init_low = 1: must be less than ga.init_high (1)"
        );
        let c = GaConfig {
            init_low: 2.0,
            ..GaConfig::default()
        };
        assert_eq!(
            msg(c),
            "ga.init_low = 2: must be less than ga.init_high (1)"
        );
        let c = GaConfig {
            init_high: f64::NAN,
            ..GaConfig::default()
        };
        assert_eq!(msg(c), "ga.init_high = NaN: must be finite");
        let c = GaConfig {
            init_low: -f64::MAX,
            init_high: f64::MAX,
            ..GaConfig::default()
        };
        assert!(msg(c).starts_with("ga.init_high = "));
    }
}
