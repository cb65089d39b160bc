//! Gait maps after they are built: reading a finished MAP-Elites run ([`GaitMap`]), naming its
//! cells, and recovery after damage by Intelligent Trial and Error over it ([`adapt`],
//! `scope adapt`; the search itself is [`scope_evo::Ite`]).
//!
//! [`adapt`] puts the map's robot in the damaged world (the run's config with `sim.damage`
//! set), then tries elites one trial each as the Gaussian process picks them, and measures
//! three baselines on the same damaged robot:
//! - **(a) the map's best** gait, tried once without adaptation;
//! - **(b) random**: as many elites as ITE tried, drawn uniformly without replacement (seeded);
//! - **(c) from scratch**: the steady-state GA evolving the same input kind on the damaged
//!   robot with `scratch_factor` × ITE's trial budget (`max_trials`) evaluations, into its own
//!   run folder.
//!
//! Every trial is a fresh reset-mode trial of one genome, so its distance is a function of
//! (config, genome) alone: the result does not depend on `jobs`.

use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand::seq::index::sample;
use rand_chacha::ChaCha8Rng;
use scope_evo::{Algorithm, Elite, Ite, IteConfig, IteStop};
use scope_sim::{Damage, DamageKind};
use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::error::EvolveError;
use crate::eval::Evaluator;
use crate::evolve::{self, RunOptions};
use crate::run_folder::{ArchiveFile, BestGenome, files};
use crate::setup::RunSetup;

/// A finished gait map: its `archive.json` and `best.json` (whose config and fitted input
/// state every elite shares).
#[derive(Clone, Debug)]
pub struct GaitMap {
    /// The run folder.
    pub dir: PathBuf,
    /// The archive.
    pub archive: ArchiveFile,
    /// The run's best genome and config.
    pub best: BestGenome,
}

impl GaitMap {
    /// Reads the map of the MAP-Elites run in `dir`.
    pub fn read(dir: &Path) -> Result<GaitMap, EvolveError> {
        let path = dir.join(files::ARCHIVE);
        let text = std::fs::read_to_string(&path).map_err(|source| EvolveError::Io {
            path: format!(
                "{} (a finished gait map has one: optimizer.algorithm = \"map-elites\")",
                path.display()
            ),
            source,
        })?;
        let archive = ArchiveFile::parse(&text).map_err(|why| EvolveError::Checkpoint {
            path: path.display().to_string(),
            why,
        })?;
        if archive.elites.is_empty() {
            return Err(EvolveError::Checkpoint {
                path: path.display().to_string(),
                why: "the archive holds no elite".into(),
            });
        }
        let best = BestGenome::read(&dir.join(files::BEST))?;
        Ok(GaitMap {
            dir: dir.to_path_buf(),
            archive,
            best,
        })
    }

    /// Cells of the map.
    pub fn cells(&self) -> usize {
        self.archive.cells()
    }

    /// The cell named by `spec`: its row-major index (`"4321"`), or one bin per dimension
    /// (`"0,1,4,2,3,0"`, in the order of `archive.legs`); a CVT's cells by index only.
    pub fn cell_index(&self, spec: &str) -> Result<usize, String> {
        let bins = &self.archive.bins;
        let err = |why: String| format!("--cell {spec}: {why}");
        if spec.contains(',') && self.archive.is_cvt() {
            return Err(err(format!(
                "a CVT map has no bins; name a cell by its index, 0..{}",
                self.cells()
            )));
        }
        if spec.contains(',') {
            let parts: Vec<&str> = spec.split(',').map(str::trim).collect();
            if parts.len() != bins.len() {
                return Err(err(format!(
                    "{} bins given, the map has {} dimensions ({})",
                    parts.len(),
                    bins.len(),
                    self.archive.legs.join(", ")
                )));
            }
            let mut cell = 0usize;
            for ((p, &b), leg) in parts.iter().zip(bins).zip(&self.archive.legs) {
                let i: usize = p
                    .parse()
                    .map_err(|_| err(format!("bin `{p}` of {leg} is not a whole number")))?;
                if i >= b {
                    return Err(err(format!("bin {i} of {leg}: allowed 0..{b}")));
                }
                cell = cell * b + i;
            }
            Ok(cell)
        } else {
            let cell: usize = spec.trim().parse().map_err(|_| {
                err("expected a cell index or one bin per dimension, e.g. 0,1,4,2,3,0".into())
            })?;
            if cell >= self.cells() {
                return Err(err(format!("allowed 0..{}", self.cells())));
            }
            Ok(cell)
        }
    }

    /// The elite of `cell`, if the cell is filled.
    pub fn elite(&self, cell: usize) -> Option<&Elite> {
        self.archive.elites.iter().find(|e| e.cell == cell)
    }

    /// `elite` as a genome file: the run's config and input state, the elite's genes.
    pub fn genome_of(&self, elite: &Elite) -> BestGenome {
        BestGenome {
            fitness: elite.fitness,
            genome: elite.genome.clone(),
            ..self.best.clone()
        }
    }

    /// The elite with the highest fitness (the first filled on a tie).
    pub fn best_elite(&self) -> &Elite {
        self.archive
            .elites
            .iter()
            .reduce(|a, b| if b.fitness > a.fitness { b } else { a })
            .expect("GaitMap::read refuses an empty archive")
    }
}

/// A damaged leg from `LEG=KIND` (`RM=missing`, `LA=shortened`, `LA=shortened:0.7`); KIND one
/// of unpowered, locked, missing, shortened (docs/robustness.md).
pub fn parse_damage(spec: &str) -> Result<Damage, String> {
    let err = |why: &str| format!("--damage {spec}: {why}");
    let (leg, rest) = spec
        .split_once('=')
        .ok_or_else(|| err("expected LEG=KIND, e.g. RM=missing"))?;
    let (kind, fraction) = match rest.split_once(':') {
        Some((k, f)) => (
            k,
            Some(
                f.parse::<f64>()
                    .map_err(|_| err("the fraction after `:` must be a number in (0, 1]"))?,
            ),
        ),
        None => (rest, None),
    };
    let kind = match kind {
        "unpowered" => DamageKind::Unpowered,
        "locked" => DamageKind::Locked,
        "missing" => DamageKind::Missing,
        "shortened" => DamageKind::Shortened,
        _ => return Err(err("KIND must be unpowered, locked, missing or shortened")),
    };
    if fraction.is_some() && kind != DamageKind::Shortened {
        return Err(err("only `shortened` takes a fraction"));
    }
    Ok(Damage {
        leg: leg.trim().to_string(),
        kind,
        fraction,
    })
}

/// Settings of [`adapt`].
#[derive(Clone, Debug)]
pub struct AdaptOptions {
    /// The damage (at least one leg).
    pub damage: Vec<Damage>,
    /// The search's settings (κ, α, ρ, noise, the trial budget).
    pub ite: IteConfig,
    /// Seed of the random baseline and of the from-scratch run.
    pub seed: u64,
    /// Evaluations of the from-scratch baseline, as a multiple of `ite.max_trials` (0: skip it).
    pub scratch_factor: u64,
    /// Threads for the baselines' independent trials.
    pub jobs: usize,
}

/// One trial of the search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdaptTrial {
    /// 1-based.
    pub trial: usize,
    /// The elite's cell.
    pub cell: usize,
    /// Its descriptor (duty factors) in the map.
    pub descriptor: Vec<f64>,
    /// Its fitness in the map (undamaged), m.
    pub map_fitness: f64,
    /// The GP's prediction for it when it was chosen, m.
    pub predicted: f64,
    /// The GP's standard deviation for it when it was chosen, m.
    pub predicted_sd: f64,
    /// The distance it walked on the damaged robot, m.
    pub distance: f64,
}

/// A baseline's outcome.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Baseline {
    /// Trials (or evaluations) it used.
    pub trials: u64,
    /// The best distance it found on the damaged robot, m.
    pub best_distance: f64,
    /// The trial (1-based) that first reached it.
    pub trials_to_best: u64,
    /// The cells it tried, in order (empty for the from-scratch run).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cells: Vec<usize>,
    /// Their distances, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub distances: Vec<f64>,
    /// The from-scratch run's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<String>,
}

/// What [`adapt`] found (written as `adapt.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdaptReport {
    /// The map's run folder.
    pub map: String,
    /// Elites in the map.
    pub elites: usize,
    /// The damage.
    pub damage: Vec<Damage>,
    /// The search's settings.
    pub ite: IteConfig,
    /// The seed of the baselines.
    pub seed: u64,
    /// The search's trials, in order.
    pub trials: Vec<AdaptTrial>,
    /// Why it stopped.
    pub stop: IteStop,
    /// The best distance it found, m.
    pub best_distance: f64,
    /// Its cell.
    pub best_cell: usize,
    /// The trial (1-based) that found it.
    pub trials_to_best: usize,
    /// (a) The map's best gait on the damaged robot, one trial.
    pub map_best: Baseline,
    /// (a′) The map's best gait's fitness in the map (undamaged), m.
    pub map_best_undamaged: f64,
    /// (b) As many random elites as the search tried.
    pub random: Baseline,
    /// (c) The GA from scratch on the damaged robot, if run.
    pub scratch: Option<Baseline>,
}

/// The damaged world of `map`'s robot, resolved once: its config with `damage` (a leg the
/// robot does not have is a one-line error).
pub fn damaged_setup(map: &GaitMap, damage: &[Damage]) -> Result<RunSetup, ConfigError> {
    let mut cfg = map.best.config.clone();
    cfg.sim.damage = damage.to_vec();
    RunSetup::resolve(&cfg)
}

/// One trial of `elite` in the world of `setup`: a fresh evaluator with the map's input state.
fn try_elite(map: &GaitMap, setup: &RunSetup, elite: &Elite) -> Result<f64, EvolveError> {
    let g = map.genome_of(elite);
    let policy = g.policy_for(&setup.robot)?;
    let mut ev = Evaluator::from_parts(setup.simulator()?, policy);
    let e = ev.evaluate_batch(std::slice::from_ref(&elite.genome))?;
    Ok(e[0].fitness)
}

/// The best of `distances` and the 1-based trial that first reached it.
fn best_of(distances: &[f64]) -> (f64, u64) {
    let mut best = (f64::NEG_INFINITY, 0);
    for (i, &d) in distances.iter().enumerate() {
        if d > best.0 {
            best = (d, i as u64 + 1);
        }
    }
    best
}

/// Intelligent Trial and Error over `map` on the damaged robot, with the three baselines (see
/// the module docs). `scratch_dir` is the from-scratch run's folder (overwritten);
/// `on_trial` is called after every trial of the search.
pub fn adapt(
    map: &GaitMap,
    opts: &AdaptOptions,
    scratch_dir: &Path,
    on_trial: &mut dyn FnMut(&AdaptTrial),
) -> Result<AdaptReport, EvolveError> {
    if opts.damage.is_empty() {
        return Err(ConfigError::Section(
            "adapt: give at least one damaged leg (--damage LEG=KIND)".into(),
        )
        .into());
    }
    let setup = damaged_setup(map, &opts.damage)?;
    let elites = &map.archive.elites;
    let mut ite = Ite::new(
        elites.iter().map(|e| e.descriptor.clone()).collect(),
        elites.iter().map(|e| e.fitness).collect(),
        opts.ite.clone(),
    )
    .map_err(|e| ConfigError::Section(e.to_string()))?;
    let mut trials = Vec::new();
    while let Some(c) = ite.next() {
        let post = ite.posterior();
        let e = &elites[c];
        let distance = try_elite(map, &setup, e)?;
        ite.tell(c, distance)
            .map_err(|e| ConfigError::Section(e.to_string()))?;
        let t = AdaptTrial {
            trial: trials.len() + 1,
            cell: e.cell,
            descriptor: e.descriptor.clone(),
            map_fitness: e.fitness,
            predicted: post.mean[c],
            predicted_sd: post.sd[c],
            distance,
        };
        on_trial(&t);
        trials.push(t);
    }
    let stop = ite.stopped().unwrap_or(IteStop::MaxTrials);
    let distances: Vec<f64> = trials.iter().map(|t| t.distance).collect();
    let (best_distance, to_best) = best_of(&distances);
    let best_cell = trials[to_best as usize - 1].cell;

    // (a) The map's best, unadapted.
    let top = map.best_elite();
    let d = try_elite(map, &setup, top)?;
    let map_best = Baseline {
        trials: 1,
        best_distance: d,
        trials_to_best: 1,
        cells: vec![top.cell],
        distances: vec![d],
        dir: None,
    };

    // (b) As many random elites, without replacement.
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let picks = sample(&mut rng, elites.len(), trials.len().min(elites.len())).into_vec();
    let rd = crate::pool::map_with(
        opts.jobs,
        &picks,
        || (),
        |_, _, &i| try_elite(map, &setup, &elites[i]),
    )
    .into_iter()
    .collect::<Result<Vec<f64>, _>>()?;
    let (rb, rt) = best_of(&rd);
    let random = Baseline {
        trials: rd.len() as u64,
        best_distance: rb,
        trials_to_best: rt,
        cells: picks.iter().map(|&i| elites[i].cell).collect(),
        distances: rd,
        dir: None,
    };

    // (c) The GA from scratch on the damaged robot.
    let scratch = if opts.scratch_factor > 0 {
        let mut sc = setup.config.clone();
        sc.qd = None;
        sc.optimizer.algorithm = Algorithm::Ssga;
        sc.run.seed = opts.seed;
        sc.run.evaluations = Some(opts.scratch_factor * opts.ite.max_trials as u64);
        let out = evolve::run(
            &sc,
            scratch_dir,
            RunOptions {
                force: true,
                ..RunOptions::default()
            },
        )?;
        let s = out.summary();
        Some(Baseline {
            trials: s.evaluations,
            best_distance: s.best_so_far,
            trials_to_best: 0,
            cells: Vec::new(),
            distances: Vec::new(),
            dir: Some(scratch_dir.display().to_string()),
        })
    } else {
        None
    };

    Ok(AdaptReport {
        map: map.dir.display().to_string(),
        elites: elites.len(),
        damage: opts.damage.clone(),
        ite: opts.ite.clone(),
        seed: opts.seed,
        trials,
        stop,
        best_distance,
        best_cell,
        trials_to_best: to_best as usize,
        map_best,
        map_best_undamaged: top.fitness,
        random,
        scratch,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damage_specs_parse_or_name_what_is_wrong() {
        let d = parse_damage("RM=missing").unwrap();
        assert_eq!(
            (d.leg.as_str(), d.kind, d.fraction),
            ("RM", DamageKind::Missing, None)
        );
        let d = parse_damage("LA=shortened:0.7").unwrap();
        assert_eq!((d.kind, d.fraction), (DamageKind::Shortened, Some(0.7)));
        for (bad, says) in [
            ("RM", "expected LEG=KIND"),
            ("RM=broken", "KIND must be"),
            ("RM=missing:0.5", "only `shortened`"),
            ("RM=shortened:x", "fraction"),
        ] {
            let e = parse_damage(bad).unwrap_err();
            assert!(e.contains(says) && e.starts_with("--damage"), "{e}");
        }
    }

    #[test]
    fn best_of_gives_the_first_trial_that_reached_the_best() {
        assert_eq!(best_of(&[1.0, 3.0, 2.0, 3.0]), (3.0, 2));
    }
}
