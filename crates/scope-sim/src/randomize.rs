//! Randomised worlds (`[sim.randomize]`): ranges instead of values, drawn for every trial.
//!
//! [`Randomize::draw`] turns a config with `randomize` into the plain config of one trial: each
//! range is drawn uniformly, from its own ChaCha8 stream of the trial's seed (so adding a range
//! to the table does not change the draws of the others). The caller picks the trial's seed;
//! the run engine uses (run seed, evaluation index), so a trial's world is a function of where
//! it is in the run, whatever the number of threads, and a resumed run (whose checkpoint holds
//! the evaluation count) draws the same worlds as an uninterrupted one.
//!
//! ```toml
//! [sim.randomize]
//! push_force_n = [0, 200]          # a force push every 5 s from 5 s, random direction
//! friction_scale = [0.5, 1.25]
//! mass_scale = [0.8, 1.2]          # torso mass
//! motor_strength = [0.7, 1.0]
//! terrain_level = [0, 5]           # with terrain_kinds (default: rough and the 4 pyramids)
//! damage_probability = 0.2         # one leg, uniform over the robot's legs
//! damage_kinds = ["missing"]       # default ["missing"]
//! ```
//!
//! A drawn value replaces the field of the same name, so `[sim.randomize]` may not range a
//! field that the config also sets (`friction_scale` in both is an error); drawn damage is
//! added to the config's own `damage`, on a leg that is not damaged already.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::config::{Damage, DamageKind, SimConfig, TrialMode};
use crate::push::{Push, PushDirection};
use crate::terrain::{LEVELLED_KINDS, TERRAIN_LEVELS, Terrain};

/// `[sim.randomize]`: see the module docs. Every field is optional.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Randomize {
    /// A force push of this many newtons, `[min, max]`: 0.2 s long, first at 5 s and every
    /// 5 s, in a random direction (the timing and direction of `sim.push` if it is set, whose
    /// force this then replaces).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub push_force_n: Option<[f64; 2]>,
    /// `sim.friction_scale`, `[min, max]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction_scale: Option<[f64; 2]>,
    /// `sim.mass_scale`, `[min, max]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_scale: Option<[f64; 2]>,
    /// `sim.motor_strength`, `[min, max]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_strength: Option<[f64; 2]>,
    /// A terrain difficulty level, integers `[min, max]` within 0..=9, of a kind drawn
    /// uniformly from `terrain_kinds`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terrain_level: Option<[u32; 2]>,
    /// The kinds `terrain_level` draws from (default all of [`LEVELLED_KINDS`]: rough and the
    /// four pyramids).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub terrain_kinds: Vec<String>,
    /// The chance that one leg (uniform over the robot's legs) is damaged in a trial.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damage_probability: Option<f64>,
    /// The kinds of damage drawn from, uniformly (default `["missing"]`; a `shortened` leg
    /// keeps half its last link).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub damage_kinds: Vec<DamageKind>,
}

/// The draws' streams, one per field (ChaCha8 stream ids).
mod stream {
    pub const PUSH: u64 = 1;
    pub const FRICTION: u64 = 2;
    pub const MASS: u64 = 3;
    pub const MOTOR: u64 = 4;
    pub const TERRAIN: u64 = 5;
    pub const DAMAGE: u64 = 6;
}

const DEFAULT_TERRAIN_KINDS: [&str; 5] = LEVELLED_KINDS;

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

fn uniform(r: &mut ChaCha8Rng, [lo, hi]: [f64; 2]) -> f64 {
    if hi > lo { r.random_range(lo..=hi) } else { lo }
}

impl Randomize {
    /// The terrain kinds drawn from.
    pub fn kinds(&self) -> Vec<String> {
        if self.terrain_kinds.is_empty() {
            DEFAULT_TERRAIN_KINDS.map(String::from).to_vec()
        } else {
            self.terrain_kinds.clone()
        }
    }

    fn damage_kinds(&self) -> Vec<DamageKind> {
        if self.damage_kinds.is_empty() {
            vec![DamageKind::Missing]
        } else {
            self.damage_kinds.clone()
        }
    }

    /// Checks the ranges against each other and against `cfg` (the config they are part of).
    pub fn validate(&self, cfg: &SimConfig) -> Result<(), SimError> {
        if cfg.mode != TrialMode::Reset {
            return Err(SimError::config(
                "randomize",
                "(set)",
                "needs sim.mode = \"reset\": each trial's world is drawn when the robot is placed",
            ));
        }
        let range = |field: &'static str, r: Option<[f64; 2]>, min: f64, set: bool| {
            let Some([lo, hi]) = r else { return Ok(()) };
            if !(lo.is_finite() && hi.is_finite() && lo <= hi && lo >= min) {
                return Err(SimError::config(
                    field,
                    format!("[{lo}, {hi}]"),
                    format!("must be [min, max] with {min} <= min <= max"),
                ));
            }
            if set {
                return Err(SimError::config(
                    field,
                    format!("[{lo}, {hi}]"),
                    "is also set as a value in [sim]: give a value or a range, not both",
                ));
            }
            Ok(())
        };
        range("randomize.push_force_n", self.push_force_n, 0.0, false)?;
        if self.push_force_n.is_some()
            && let Some(p) = &cfg.push
            && p.force_n.is_none()
        {
            return Err(SimError::config(
                "randomize.push_force_n",
                "(set)",
                "ranges a force push, but sim.push is a velocity kick",
            ));
        }
        range(
            "randomize.friction_scale",
            self.friction_scale,
            1e-9,
            cfg.friction_scale.is_some(),
        )?;
        range(
            "randomize.mass_scale",
            self.mass_scale,
            1e-9,
            cfg.mass_scale.is_some(),
        )?;
        range(
            "randomize.motor_strength",
            self.motor_strength,
            0.0,
            cfg.motor_strength.is_some(),
        )?;
        if let Some([lo, hi]) = self.terrain_level {
            if lo > hi || hi >= TERRAIN_LEVELS {
                return Err(SimError::config(
                    "randomize.terrain_level",
                    format!("[{lo}, {hi}]"),
                    format!(
                        "must be [min, max] with 0 <= min <= max <= {}",
                        TERRAIN_LEVELS - 1
                    ),
                ));
            }
            if !cfg.terrain.is_flat() {
                return Err(SimError::config(
                    "randomize.terrain_level",
                    format!("[{lo}, {hi}]"),
                    "ranges the terrain, but sim.terrain is set too: give one",
                ));
            }
        }
        for k in &self.terrain_kinds {
            if !LEVELLED_KINDS.contains(&k.as_str()) {
                return Err(SimError::config(
                    "randomize.terrain_kinds",
                    format!("{k:?}"),
                    format!("allowed are {}", LEVELLED_KINDS.join(", ")),
                ));
            }
        }
        if let Some(p) = self.damage_probability
            && !(0.0..=1.0).contains(&p)
        {
            return Err(SimError::config(
                "randomize.damage_probability",
                p,
                "must be a probability in [0, 1]",
            ));
        }
        Ok(())
    }

    /// The world of one trial: `base` (which holds this table) with every range drawn from
    /// `seed` and `randomize` removed. `legs` are the robot's legs (for drawn damage).
    pub fn draw(&self, base: &SimConfig, legs: &[String], seed: u64) -> SimConfig {
        let mut c = base.clone();
        c.randomize = None;
        if let Some(r) = self.push_force_n {
            let f = uniform(&mut rng(seed, stream::PUSH), r);
            let mut p = base.push.clone().unwrap_or(Push {
                force_n: None,
                velocity_m_s: None,
                duration_s: 0.2,
                first_s: 5.0,
                every_s: Some(5.0),
                direction: PushDirection::default(),
            });
            p.force_n = Some(f);
            c.push = Some(p);
        }
        if let Some(r) = self.friction_scale {
            c.friction_scale = Some(uniform(&mut rng(seed, stream::FRICTION), r));
        }
        if let Some(r) = self.mass_scale {
            c.mass_scale = Some(uniform(&mut rng(seed, stream::MASS), r));
        }
        if let Some(r) = self.motor_strength {
            c.motor_strength = Some(uniform(&mut rng(seed, stream::MOTOR), r));
        }
        if let Some([lo, hi]) = self.terrain_level {
            let mut g = rng(seed, stream::TERRAIN);
            let kinds = self.kinds();
            let kind = &kinds[g.random_range(0..kinds.len())];
            let level = g.random_range(lo..=hi);
            // Validated kinds and levels: at_level cannot fail here.
            c.terrain = Terrain::at_level(kind, level).unwrap_or_default();
        }
        if let Some(p) = self.damage_probability {
            let mut g = rng(seed, stream::DAMAGE);
            let free: Vec<&String> = legs
                .iter()
                .filter(|l| !base.damage.iter().any(|d| &d.leg == *l))
                .collect();
            if g.random_bool(p) && !free.is_empty() {
                let leg = free[g.random_range(0..free.len())].clone();
                let kinds = self.damage_kinds();
                let kind = kinds[g.random_range(0..kinds.len())];
                c.damage.push(Damage {
                    leg,
                    kind,
                    fraction: None,
                });
            }
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn legs() -> Vec<String> {
        ["RP", "RM", "RA", "LP", "LM", "LA"]
            .map(String::from)
            .to_vec()
    }

    fn base(r: Randomize) -> SimConfig {
        SimConfig {
            mode: TrialMode::Reset,
            randomize: Some(r),
            ..SimConfig::default()
        }
    }

    #[test]
    fn draws_stay_in_their_ranges_and_depend_only_on_the_seed() {
        let r = Randomize {
            push_force_n: Some([50.0, 200.0]),
            friction_scale: Some([0.5, 1.25]),
            terrain_level: Some([1, 5]),
            damage_probability: Some(0.5),
            ..Randomize::default()
        };
        let b = base(r.clone());
        b.validate().unwrap();
        let mut damaged = 0;
        let mut kinds = std::collections::BTreeSet::new();
        for seed in 0..200 {
            let c = r.draw(&b, &legs(), seed);
            c.validate().unwrap();
            assert!(c.randomize.is_none());
            let f = c.push.as_ref().unwrap().force_n.unwrap();
            assert!((50.0..=200.0).contains(&f));
            assert!((0.5..=1.25).contains(&c.friction_scale.unwrap()));
            assert!(!c.terrain.is_flat());
            kinds.insert(c.terrain.name());
            damaged += c.damage.len();
            assert_eq!(c, r.draw(&b, &legs(), seed));
        }
        // rough, pyramid, pyramid-steps (the pyramids up and down share a name).
        assert_eq!(kinds.len(), 3, "{kinds:?}");
        // p = 0.5 over 200 trials: 100 ± 4.5σ.
        assert!((55..=145).contains(&damaged), "{damaged}");
        assert_ne!(r.draw(&b, &legs(), 1), r.draw(&b, &legs(), 2));
    }

    #[test]
    fn adding_a_range_leaves_the_other_draws_alone() {
        let one = Randomize {
            friction_scale: Some([0.5, 1.25]),
            ..Randomize::default()
        };
        let two = Randomize {
            mass_scale: Some([0.8, 1.2]),
            ..one.clone()
        };
        for seed in [3, 99] {
            assert_eq!(
                one.draw(&base(one.clone()), &legs(), seed).friction_scale,
                two.draw(&base(two.clone()), &legs(), seed).friction_scale
            );
        }
    }

    #[test]
    fn bad_ranges_are_named() {
        let msg = |r: Randomize, mut c: SimConfig| {
            c.randomize = Some(r);
            c.validate().unwrap_err().to_string()
        };
        let reset = SimConfig {
            mode: TrialMode::Reset,
            ..SimConfig::default()
        };
        let m = msg(
            Randomize {
                friction_scale: Some([1.2, 0.5]),
                ..Randomize::default()
            },
            reset.clone(),
        );
        assert!(
            m.contains("sim.randomize.friction_scale = [1.2, 0.5]"),
            "{m}"
        );
        let m = msg(
            Randomize {
                friction_scale: Some([0.5, 1.0]),
                ..Randomize::default()
            },
            SimConfig {
                friction_scale: Some(2.0),
                ..reset.clone()
            },
        );
        assert!(m.contains("not both"), "{m}");
        let m = msg(
            Randomize {
                terrain_level: Some([0, 10]),
                ..Randomize::default()
            },
            reset.clone(),
        );
        assert!(m.contains("sim.randomize.terrain_level"), "{m}");
        let m = msg(Randomize::default(), SimConfig::default());
        assert!(m.contains("sim.mode = \"reset\""), "{m}");
        let m = msg(
            Randomize {
                damage_probability: Some(1.5),
                ..Randomize::default()
            },
            reset,
        );
        assert!(m.contains("sim.randomize.damage_probability = 1.5"), "{m}");
    }
}
