//! [`Algorithm`] (an optimiser picked by name) and [`AnyOptimizer`] (whichever one it is, as
//! one serialisable value, so a checkpoint holds it).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::{
    Batch, Cmaes, EsConfig, EvoError, GaConfig, MapElites, MapElitesConfig, Optimizer, SepCmaes,
    Snes, SteadyStateGa,
};

/// The optimisers of this crate, by their config names (serde: kebab-case).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// `ssga`: the steady-state GA of the SCOPE study ([`SteadyStateGa`], options [`GaConfig`]).
    Ssga,
    /// `cmaes`: full-covariance CMA-ES ([`Cmaes`], options [`EsConfig`]); a few hundred genes.
    Cmaes,
    /// `sep-cmaes`: diagonal CMA-ES ([`SepCmaes`], options [`EsConfig`]); O(n) per sample.
    SepCmaes,
    /// `snes`: separable NES ([`Snes`], options [`EsConfig`]); O(n) per sample.
    Snes,
    /// `map-elites`: quality diversity over a grid of behaviour descriptors ([`MapElites`],
    /// options [`MapElitesConfig`], built by [`AnyOptimizer::map_elites`]); needs a descriptor
    /// with every evaluation.
    MapElites,
}

impl Algorithm {
    /// The optimisers that need only a fitness per evaluation, those [`AnyOptimizer::new`]
    /// builds from the GA and ES options: `ssga`, `cmaes`, `sep-cmaes`, `snes`.
    pub const FITNESS_ONLY: [Algorithm; 4] = [
        Algorithm::Ssga,
        Algorithm::Cmaes,
        Algorithm::SepCmaes,
        Algorithm::Snes,
    ];

    /// Every name a config may give: [`Algorithm::FITNESS_ONLY`], then `map-elites`.
    pub const ALL: [Algorithm; 5] = [
        Algorithm::Ssga,
        Algorithm::Cmaes,
        Algorithm::SepCmaes,
        Algorithm::Snes,
        Algorithm::MapElites,
    ];

    /// The config name: `ssga`, `cmaes`, `sep-cmaes`, `snes` or `map-elites`.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Ssga => "ssga",
            Algorithm::Cmaes => "cmaes",
            Algorithm::SepCmaes => "sep-cmaes",
            Algorithm::Snes => "snes",
            Algorithm::MapElites => "map-elites",
        }
    }

    /// Whether it keeps an archive of behaviours (and so needs a descriptor per evaluation).
    pub fn is_quality_diversity(self) -> bool {
        self == Algorithm::MapElites
    }

    /// The algorithm called `name` (exactly one of [`Algorithm::name`]'s values); the error
    /// names the field `optimizer.algorithm` and lists the allowed names.
    pub fn parse(name: &str) -> Result<Algorithm, EvoError> {
        Algorithm::ALL
            .into_iter()
            .find(|a| a.name() == name)
            .ok_or_else(|| EvoError::InvalidConfig {
                field: "optimizer.algorithm",
                value: format!("{name:?}"),
                reason: "must be one of ssga, cmaes, sep-cmaes, snes, map-elites".into(),
            })
    }
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Algorithm {
    type Err = EvoError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Algorithm::parse(s)
    }
}

/// Whichever optimiser a run uses, as one value: it implements [`Optimizer`] by delegation, and
/// serialises (externally tagged by the [`Algorithm`] name, e.g. `{"cmaes": {…}}`) so that a
/// checkpoint holds whichever it is and resumes it bit-identically.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[allow(clippy::large_enum_variant)] // one per run; boxing would only add indirection
pub enum AnyOptimizer {
    /// The steady-state GA.
    Ssga(SteadyStateGa),
    /// CMA-ES.
    Cmaes(Cmaes),
    /// sep-CMA-ES.
    SepCmaes(SepCmaes),
    /// SNES.
    Snes(Snes),
    /// MAP-Elites.
    MapElites(MapElites),
}

impl AnyOptimizer {
    /// A new optimiser of kind `algorithm` for genomes of `genome_len` genes, seeded with
    /// `seed`: the GA reads `ga` (and ignores `es`), the evolution strategies read `es` (and
    /// ignore `ga`). Validates the options it reads. `map-elites` is built by
    /// [`AnyOptimizer::map_elites`] (its options are its own): here it is an error.
    pub fn new(
        algorithm: Algorithm,
        ga: &GaConfig,
        es: &EsConfig,
        genome_len: usize,
        seed: u64,
    ) -> Result<AnyOptimizer, EvoError> {
        Ok(match algorithm {
            Algorithm::Ssga => {
                AnyOptimizer::Ssga(SteadyStateGa::new(ga.clone(), genome_len, seed)?)
            }
            Algorithm::Cmaes => AnyOptimizer::Cmaes(Cmaes::new(es, genome_len, seed)?),
            Algorithm::SepCmaes => AnyOptimizer::SepCmaes(SepCmaes::new(es, genome_len, seed)?),
            Algorithm::Snes => AnyOptimizer::Snes(Snes::new(es, genome_len, seed)?),
            Algorithm::MapElites => {
                return Err(EvoError::InvalidConfig {
                    field: "optimizer.algorithm",
                    value: "\"map-elites\"".into(),
                    reason: "needs its archive and emitter options (a [qd] table)".into(),
                });
            }
        })
    }

    /// A MAP-Elites run of `config` for genomes of `genome_len` genes, seeded with `seed`.
    pub fn map_elites(
        config: MapElitesConfig,
        genome_len: usize,
        seed: u64,
    ) -> Result<AnyOptimizer, EvoError> {
        Ok(AnyOptimizer::MapElites(MapElites::new(
            config, genome_len, seed,
        )?))
    }

    /// The MAP-Elites state, if that is what it is (its archive and QD metrics).
    pub fn as_map_elites(&self) -> Option<&MapElites> {
        match self {
            AnyOptimizer::MapElites(m) => Some(m),
            _ => None,
        }
    }

    /// Which kind it is.
    pub fn algorithm(&self) -> Algorithm {
        match self {
            AnyOptimizer::Ssga(_) => Algorithm::Ssga,
            AnyOptimizer::Cmaes(_) => Algorithm::Cmaes,
            AnyOptimizer::SepCmaes(_) => Algorithm::SepCmaes,
            AnyOptimizer::Snes(_) => Algorithm::Snes,
            AnyOptimizer::MapElites(_) => Algorithm::MapElites,
        }
    }

    /// The optimiser behind the trait, for calls that don't care which it is.
    pub fn as_dyn(&self) -> &dyn Optimizer {
        match self {
            AnyOptimizer::Ssga(o) => o,
            AnyOptimizer::Cmaes(o) => o,
            AnyOptimizer::SepCmaes(o) => o,
            AnyOptimizer::Snes(o) => o,
            AnyOptimizer::MapElites(o) => o,
        }
    }

    /// Mutable [`as_dyn`](Self::as_dyn).
    pub fn as_dyn_mut(&mut self) -> &mut dyn Optimizer {
        match self {
            AnyOptimizer::Ssga(o) => o,
            AnyOptimizer::Cmaes(o) => o,
            AnyOptimizer::SepCmaes(o) => o,
            AnyOptimizer::Snes(o) => o,
            AnyOptimizer::MapElites(o) => o,
        }
    }
}

impl Optimizer for AnyOptimizer {
    fn ask(&mut self) -> Result<Batch, EvoError> {
        self.as_dyn_mut().ask()
    }

    fn tell(&mut self, fitness: &[f64]) -> Result<(), EvoError> {
        self.as_dyn_mut().tell(fitness)
    }

    fn tell_evaluations(&mut self, evals: &[crate::Evaluation]) -> Result<(), EvoError> {
        self.as_dyn_mut().tell_evaluations(evals)
    }

    fn descriptor_dims(&self) -> usize {
        self.as_dyn().descriptor_dims()
    }

    fn generation(&self) -> u64 {
        self.as_dyn().generation()
    }

    fn evaluations(&self) -> u64 {
        self.as_dyn().evaluations()
    }

    fn is_initialised(&self) -> bool {
        self.as_dyn().is_initialised()
    }

    fn genome_len(&self) -> usize {
        self.as_dyn().genome_len()
    }

    fn name(&self) -> &'static str {
        self.as_dyn().name()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for a in Algorithm::ALL {
            assert_eq!(Algorithm::parse(a.name()).unwrap(), a);
            assert_eq!(a.to_string().parse::<Algorithm>().unwrap(), a);
            let json = serde_json::to_string(&a).unwrap();
            assert_eq!(json, format!("\"{}\"", a.name()));
            assert_eq!(serde_json::from_str::<Algorithm>(&json).unwrap(), a);
        }
        assert_eq!(
            Algorithm::parse("cma-es").unwrap_err().to_string(),
            "optimizer.algorithm = \"cma-es\": must be one of ssga, cmaes, sep-cmaes, snes, map-elites"
        );
    }

    #[test]
    fn new_builds_the_named_kind() {
        let (ga, es) = (GaConfig::default(), EsConfig::default());
        for a in Algorithm::FITNESS_ONLY {
            let opt = AnyOptimizer::new(a, &ga, &es, 12, 1).unwrap();
            assert_eq!(opt.algorithm(), a);
            assert_eq!(opt.name(), a.name());
            assert_eq!(opt.genome_len(), 12);
            assert!(!opt.is_initialised());
        }
        let bad = EsConfig {
            sigma0: -1.0,
            ..EsConfig::default()
        };
        assert!(AnyOptimizer::new(Algorithm::MapElites, &ga, &es, 12, 1).is_err());
        // The GA ignores the ES options; the ESs reject them.
        AnyOptimizer::new(Algorithm::Ssga, &ga, &bad, 12, 1).unwrap();
        let e = AnyOptimizer::new(Algorithm::Snes, &ga, &bad, 12, 1).unwrap_err();
        assert_eq!(
            e.to_string(),
            "optimizer.sigma0 = -1: must be a finite number > 0"
        );
    }
}
