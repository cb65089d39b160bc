//! A config resolved once into what a run needs (ripgrep's `LowArgs` → `HiArgs`): the robot's
//! layout, the effective config with what was chosen at run time, the input dimensions, the
//! policy's size and the generations an evaluation budget takes. Everything downstream (the
//! run loop, the evaluator, experiments, the CLI's tables) takes a [`RunSetup`] and never asks
//! the config the same question again.
//!
//! [`Config::validate`] checks each field on its own; [`RunSetup::resolve`] adds every check
//! that needs the robot (a block larger than the history, a genome too short for the GA's
//! crossover) by building the policy once.

use scope_sim::{RobotLayout, Simulator};
use serde::{Deserialize, Serialize};

use crate::config::{Config, ConfigError, Method};
use crate::inputs::{self, Dims};
use crate::policy::{Policy, PolicySize};

/// What a run chose at its start from the config and the robot, recorded in `inputs.json`,
/// checkpoints and `best.json` so that resumes and replays use the same choice.
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq)]
pub struct Choices {
    /// With `compression.energy`: the k2 chosen at the first control cycle, and the retained
    /// energy ratio ρ it reaches there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_k2: Option<(usize, f64)>,
}

/// A config resolved for its robot: built once by [`RunSetup::resolve`].
#[derive(Clone, Debug)]
pub struct RunSetup {
    /// The config as given; its [`Config::hash`] identifies the run.
    pub config: Config,
    /// The config the run uses: the given one with the run-time choices filled in (the
    /// energy-chosen k2, with k1 = every leg) and `run.generations` set from an evaluation
    /// budget (`run.evaluations` then cleared).
    pub effective: Config,
    /// What was chosen at run time.
    pub choices: Choices,
    /// The robot, loaded once.
    pub robot: RobotLayout,
    /// The shape of the pose history X.
    pub dims: Dims,
    /// Features, genes, active genes and gait parameters of the policy.
    pub size: PolicySize,
    /// The seed of the trials' sensor-noise and condition streams: the run's seed, unless
    /// [`RunSetup::with_stream_seed`] chose another.
    pub stream_seed: u64,
}

impl RunSetup {
    /// Resolves `cfg`, choosing what it leaves to run time (probing the robot's first control
    /// cycle for `compression.energy`).
    pub fn resolve(cfg: &Config) -> Result<RunSetup, ConfigError> {
        RunSetup::resolve_with(cfg, Choices::default())
    }

    /// Resolves `cfg` with the run-time choices a run already made (a resume, a replay):
    /// a recorded choice is used as it is, a missing one is made now.
    pub fn resolve_with(cfg: &Config, mut choices: Choices) -> Result<RunSetup, ConfigError> {
        cfg.validate()?;
        let robot = RobotLayout::load(&cfg.sim).map_err(|e| ConfigError::Section(e.to_string()))?;
        let mut eff = cfg.clone();
        if let Some(threshold) = cfg.compression.energy {
            let (k2, _rho) = match choices.energy_k2 {
                Some(c) => c,
                None => {
                    let c = energy_k2(cfg, threshold)?;
                    choices.energy_k2 = Some(c);
                    c
                }
            };
            eff.compression.k2 = k2;
            eff.compression.k1 = robot.legs.len();
            eff.compression.energy = None;
        }
        let size = Policy::new(&eff, &robot)?.size();
        if size.genes < 2 && cfg.optimizer.algorithm == scope_evo::Algorithm::Ssga {
            return Err(ConfigError::Invalid {
                field: "run.method".into(),
                value: cfg.run.method.to_string(),
                allowed:
                    "gives a genome of fewer than 2 genes, which the GA's crossover cannot cut"
                        .into(),
            });
        }
        if let Some(qd) = &cfg.qd {
            // The archive's size is known only with the robot: bins^legs cells, or a CVT over
            // [0, 1]^legs (whose k-means runs only when the run starts, not here).
            let legs = robot.legs.len();
            qd.map_elites(legs)
                .validate()
                .map_err(|e| match qd.archive {
                    crate::config::QdArchive::Grid => ConfigError::Invalid {
                        field: "qd.bins".into(),
                        value: qd.bins.to_string(),
                        allowed: format!(
                            "gives a grid of {}^{legs} cells for this robot's {legs} legs: {e}",
                            qd.bins
                        ),
                    },
                    crate::config::QdArchive::Cvt => ConfigError::Invalid {
                        field: "qd".into(),
                        value: "archive = \"cvt\"".into(),
                        allowed: e.to_string(),
                    },
                })?;
        }
        if let Some(budget) = cfg.run.evaluations {
            let (first, per) = batch_sizes(cfg, size.genes);
            eff.run.generations = generations_for_budget(budget, first, per);
            eff.run.evaluations = None;
        }
        Ok(RunSetup {
            dims: Dims::of(&eff, &robot),
            config: cfg.clone(),
            effective: eff,
            choices,
            robot,
            size,
            stream_seed: cfg.run.seed,
        })
    }

    /// This setup with its trials' sensor noise and conditions (random pushes) drawn from
    /// `seed`'s streams instead of the run seed's; nothing else changes (the config and its
    /// hash, the run-time choices, any fitted or drawn state of the inputs). For fresh noise
    /// on the same policy: with seed s, a reset-mode trial equals that of a setup resolved
    /// with `run.seed = s` whenever the inputs draw nothing from the run seed.
    pub fn with_stream_seed(&self, seed: u64) -> RunSetup {
        RunSetup {
            stream_seed: seed,
            ..self.clone()
        }
    }

    /// The input kind and policy.
    pub fn method(&self) -> Method {
        self.config.run.method
    }

    /// Generations the run takes after its first batch.
    pub fn generations(&self) -> u64 {
        self.effective.run.generations
    }

    /// Evaluations a whole run does: the first batch plus every later one (population + 2 per
    /// generation for the GA, λ per generation for an ES).
    pub fn evaluations(&self) -> u64 {
        let (first, per) = batch_sizes(&self.config, self.size.genes);
        first + per * self.generations()
    }

    /// MAP-Elites' options for this robot, if the run is a gait map.
    pub fn map_elites(&self) -> Option<scope_evo::MapElitesConfig> {
        self.config
            .qd
            .as_ref()
            .map(|q| q.map_elites(self.robot.legs.len()))
    }

    /// A fresh policy of this setup (no genome loaded, no fitted state).
    pub fn policy(&self) -> Result<Policy, ConfigError> {
        Policy::new(&self.effective, &self.robot)
    }

    /// A fresh simulator of this setup, its sensor noise and conditions (random pushes) seeded
    /// from [`RunSetup::stream_seed`] (the run's seed), each from its own stream.
    pub fn simulator(&self) -> Result<Simulator, ConfigError> {
        let mut sim = Simulator::new(&self.config.sim)
            .map_err(|e| ConfigError::Section(format!("simulator: {e}")))?;
        self.seed_streams(&mut sim);
        Ok(sim)
    }

    /// Seeds a simulator's sensor-noise and condition streams as [`RunSetup::simulator`] does.
    pub fn seed_streams(&self, sim: &mut Simulator) {
        sim.seed_sensor_noise(inputs::sub_seed(
            self.stream_seed,
            inputs::seeds::SENSOR_NOISE,
        ));
        sim.seed_conditions(inputs::sub_seed(
            self.stream_seed,
            inputs::seeds::CONDITIONS,
        ));
    }
}

/// The first batch's size and every later one's for a genome of `genes` genes: the GA's
/// population then 2 children, an ES's λ each time, MAP-Elites' `qd.batch` each time.
pub fn batch_sizes(cfg: &Config, genes: usize) -> (u64, u64) {
    match cfg.optimizer.algorithm {
        scope_evo::Algorithm::Ssga => (cfg.ga.population as u64, 2),
        scope_evo::Algorithm::MapElites => {
            let b = cfg.qd.as_ref().map_or(1, |q| q.batch) as u64;
            (b, b)
        }
        _ => {
            let l = cfg.optimizer.es().lambda(genes) as u64;
            (l, l)
        }
    }
}

/// Generations after the first batch that an evaluation budget of `evaluations` takes, for an
/// optimiser whose first batch has `first` genomes and whose later ones `per`: the smallest G
/// with `first + G·per >= evaluations`.
pub fn generations_for_budget(evaluations: u64, first: u64, per: u64) -> u64 {
    evaluations.saturating_sub(first).div_ceil(per.max(1))
}

/// The k2 that `compression.energy = threshold` chooses: the smallest k2 whose block (every
/// row, k1 = legs) keeps at least `threshold` of the energy of the pose history the run's first
/// control cycle sees, `ρ(legs, k2) ≥ threshold` (reference sheet §1), with that ρ. That history
/// does not depend on any genome (the first cycle's read step holds the keyframe), so a probe
/// simulator of the same config finds it exactly. [`RunSetup::resolve`] calls it once and
/// records the choice.
pub fn energy_k2(cfg: &Config, threshold: f64) -> Result<(usize, f64), ConfigError> {
    struct Capture(Option<Vec<f64>>);
    impl scope_sim::Controller for Capture {
        fn gait_params(&mut self, h: &scope_sim::PoseHistory, out: &mut [f64]) {
            self.0.get_or_insert_with(|| h.as_slice().to_vec());
            out.fill(0.0);
        }
    }
    let sim_err = |e: scope_sim::SimError| ConfigError::Section(e.to_string());
    let probe_cfg = scope_sim::SimConfig {
        trial_steps: cfg.sim.read_steps,
        ..cfg.sim.clone()
    };
    let mut sim = scope_sim::Simulator::new(&probe_cfg).map_err(sim_err)?;
    sim.seed_sensor_noise(inputs::sub_seed(cfg.run.seed, inputs::seeds::SENSOR_NOISE));
    sim.seed_conditions(inputs::sub_seed(cfg.run.seed, inputs::seeds::CONDITIONS));
    let dims = Dims::of(cfg, sim.robot());
    let mut cap = Capture(None);
    sim.run_trial(&mut cap);
    let x = cap
        .0
        .ok_or_else(|| ConfigError::Section("compression.energy: the probe saw no frame".into()))?;
    let mut xl = vec![0.0; dims.len()];
    dims.permute(cfg.compression.layout, &x, &mut xl);
    let coeffs = scope_dct::dct2(&xl, dims.rows, dims.cols())
        .map_err(|e| ConfigError::Section(format!("compression.energy: {e}")))?;
    scope_dct::smallest_k2_for_ratio(&coeffs, dims.rows, dims.cols(), dims.rows, threshold)
        .map_err(|e| ConfigError::Section(format!("compression.energy = {threshold}: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_config_resolves_to_its_sizes() {
        let s = RunSetup::resolve(&Config::default()).unwrap();
        assert_eq!(
            (s.size.inputs, s.size.genes, s.size.gait_params),
            (54, 108, 54)
        );
        assert_eq!((s.dims.rows, s.dims.frame_cols, s.dims.frames), (6, 9, 50));
        assert_eq!(s.generations(), 5000);
        assert_eq!(s.evaluations(), 100 + 2 * 5000);
        assert_eq!(s.choices, Choices::default());
    }

    #[test]
    fn a_budget_becomes_generations_for_each_optimiser() {
        let mut c = Config::default();
        c.run.evaluations = Some(4100);
        let s = RunSetup::resolve(&c).unwrap();
        // 100 + 2·2000 = 4100.
        assert_eq!((s.generations(), s.evaluations()), (2000, 4100));
        assert_eq!(s.effective.run.evaluations, None);
        c.optimizer.algorithm = scope_evo::Algorithm::Snes;
        let s = RunSetup::resolve(&c).unwrap();
        // λ(108) = 4 + ⌊3 ln 108⌋ = 18: ⌈(4100 − 18) / 18⌉ = 227 generations after the first.
        let l = c.optimizer.es().lambda(108) as u64;
        assert_eq!(l, 18);
        assert_eq!(s.generations(), (4100 - l).div_ceil(l));
        assert!(s.evaluations() >= 4100 && s.evaluations() - 4100 < l);
    }

    #[test]
    fn robot_checks_name_the_field() {
        let mut c = Config::default();
        c.compression.k2 = 451;
        // Each field is fine on its own; only the robot (9 values x 50 frames) rules it out.
        assert!(c.validate().is_ok());
        let msg = RunSetup::resolve(&c).unwrap_err().to_string();
        assert!(
            msg.contains("compression.k2 = 451") && msg.contains("450"),
            "{msg}"
        );
    }

    #[test]
    fn an_energy_threshold_is_chosen_once_and_recorded() {
        let mut c = Config::default();
        c.compression.energy = Some(0.9);
        let s = RunSetup::resolve(&c).unwrap();
        let (k2, rho) = s.choices.energy_k2.unwrap();
        assert!(rho >= 0.9, "{rho}");
        assert_eq!(
            (s.effective.compression.k1, s.effective.compression.k2),
            (6, k2)
        );
        assert_eq!(s.size.inputs, 6 * k2);
        // A recorded choice is used as it is, even one the probe would not make.
        let forced = Choices {
            energy_k2: Some((3, 0.5)),
        };
        let s = RunSetup::resolve_with(&c, forced.clone()).unwrap();
        assert_eq!((s.effective.compression.k2, s.choices), (3, forced));
    }
}
