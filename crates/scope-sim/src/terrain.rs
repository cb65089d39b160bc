//! The ground under the robot ([`Terrain`]): flat (the paper's), rough (a seeded periodic
//! heightfield), a slope or steps. Each kind replaces the model's geom named `ground` (its
//! contact and friction attributes are kept) when the model loads.
//!
//! In continuous mode the robot walks kilometres over a run, so every kind is periodic and the
//! robot is moved back by whole periods between trials ([`Terrain::recentre`]): it never meets
//! an edge and the ground under it never changes when it is moved. Flat ground keeps the
//! paper's rule (back to the origin beyond `recentre_distance_m`).
//!
//! | kind | surface height z(x, y) | period | moved back by |
//! |---|---|---|---|
//! | `flat` | 0 | – | (x, y) to 0 beyond `recentre_distance_m` |
//! | `rough` | a sum of 12 seeded sinusoids with integer wave numbers over P = 20 m, dominant wavelength `wavelength_m`, scaled so max\|z\| = `amplitude_m` | 20 m in x and y | whole periods in x and y, beyond half a period |
//! | `slope` | x·tan θ (uphill along +x; an inclined plane) | any | x beyond 20 m (z by −x·tan θ), y beyond 20 m |
//! | `steps` | h·⌊x/d + ½⌋ (up along +x, risers at x = (k + ½)·d, the robot starts mid-tread) | d | whole steps in x beyond 20 m (z by the steps' height), y beyond 20 m |
//! | `pyramid` | tan θ·max(0, r − c), r = max(\|x\|, \|y\|): a square valley (θ > 0, uphill in every direction) or peak (θ < 0) around a flat platform of half-size c | – | not moved (reset mode only) |
//! | `pyramid-steps` | h·⌈(r − c)/d⌉ for r > c, else 0: square rings of steps up (h > 0) or down (h < 0) from the platform | – | not moved (reset mode only) |
//!
//! The pyramids are legged_gym's "pyramid sloped" and "pyramid stairs" terrains: a gait meets
//! the same climb (or descent) whichever way it walks, so "uphill" does not depend on the
//! direction a genome happens to walk in, as it does on the one-way `slope` and `steps`.
//!
//! **Contact with rough ground.** By default (`contact = "planes"`) the rough surface is not a
//! heightfield: before every physics substep each foot (and the torso) gets its own plane (the top face of a
//! 6 m × 6 m box), the
//! surface's exact tangent plane at the point below it (height and gradient of the sinusoids,
//! analytic), on a mocap body that only that geom collides with. A sphere on a smooth surface
//! touches it where the surface's tangent plane does, so this is the same surface, without the
//! heightfield's interpolation between grid points, at the cost of a plane contact per foot
//! instead of MuJoCo's convex test against every heightfield prism under it (docs/robustness.md
//! has the measured cost and the comparison). Only the feet and the torso touch the ground on
//! rough terrain (as on every terrain for the built-in robots). `contact = "heightfield"` is the
//! first representation (a MuJoCo heightfield of grid spacing ≤ wavelength/8), kept for
//! comparison and for results computed with it.
//!
//! The terrain is a pure function of its parameters (the rough surface of its seed), so it is
//! part of the config and its hash, and the same config gives the same trials.

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::SimError;

/// The period of the rough surface, and the distance beyond which a slope or steps are moved
/// back, in metres.
pub const TERRAIN_PERIOD_M: f64 = 20.0;

/// Half the side of the rough heightfield, the steps' extent along x and the half-width of a
/// step across, in metres: 2.5 periods, so a robot moved back within half a period has two
/// periods (40 m) before any edge, more than a 15 s trial walks.
pub const TERRAIN_HALF_EXTENT_M: f64 = 50.0;

fn d_amplitude() -> f64 {
    0.08
}
fn d_wavelength() -> f64 {
    1.5
}
fn d_seed() -> u64 {
    1
}
fn d_degrees() -> f64 {
    5.0
}
fn d_step_height() -> f64 {
    0.1
}
fn d_step_depth() -> f64 {
    1.0
}

/// Difficulty levels of the terrain kinds: `level = 0..=TERRAIN_LEVELS - 1`.
pub const TERRAIN_LEVELS: u32 = 10;

/// Rough amplitude per level, m: level L has `amplitude_m = 0.025·L` (0.225 m at level 9).
pub const ROUGH_M_PER_LEVEL: f64 = 0.025;
/// Slope per level, degrees: level L has `degrees = 2·L` (18° at level 9).
pub const SLOPE_DEG_PER_LEVEL: f64 = 2.0;
/// Step rise per level, m: level L has `height_m = 0.04·L` (0.36 m at level 9, 1 m treads).
pub const STEP_M_PER_LEVEL: f64 = 0.04;

/// The ground (`[sim.terrain]`, e.g. `kind = "rough"`, `amplitude_m = 0.08`, or
/// `kind = "slope"`, `level = 5`): see the module docs. A `level` (0..=9) sets the kind's size
/// from the difficulty table ([`Terrain::at_level`]); `down = true` turns a slope or steps
/// downhill along +x. A config is read into the sizes the level stands for, so a saved config
/// (and its hash) holds the sizes.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
#[serde(
    tag = "kind",
    rename_all = "lowercase",
    deny_unknown_fields,
    try_from = "TerrainSpec"
)]
pub enum Terrain {
    /// The model's own ground (a plane for the built-in robots): the paper's.
    #[default]
    Flat,
    /// A seeded periodic heightfield.
    Rough {
        /// Largest height above (and depth below) the mean surface, m (default 0.08).
        #[serde(default = "d_amplitude")]
        amplitude_m: f64,
        /// Dominant wavelength of the bumps, m (default 1.5; wave numbers within ±30% of it).
        #[serde(default = "d_wavelength")]
        wavelength_m: f64,
        /// Seed of the surface (default 1).
        #[serde(default = "d_seed")]
        seed: u64,
        /// How the robot touches it: `planes` (default) or `heightfield`.
        #[serde(default)]
        contact: RoughContact,
    },
    /// A plane rising along +x.
    Slope {
        /// Inclination, degrees (default 5).
        #[serde(default = "d_degrees")]
        degrees: f64,
    },
    /// A staircase rising along +x.
    Steps {
        /// Rise of each step, m (default 0.1).
        #[serde(default = "d_step_height")]
        height_m: f64,
        /// Depth (tread) of each step, m (default 1.0).
        #[serde(default = "d_step_depth")]
        depth_m: f64,
    },
    /// A square pyramid around a flat platform at the start: a valley (degrees > 0: uphill
    /// whichever way the robot walks) or a peak (< 0: downhill). Reset mode only.
    Pyramid {
        /// Inclination of the four faces, degrees (default 5; negative: a peak).
        #[serde(default = "d_degrees")]
        degrees: f64,
        /// Half-size of the flat platform the robot starts on, m (default 2.5).
        #[serde(default = "d_platform")]
        platform_m: f64,
    },
    /// Square rings of steps around a flat platform at the start, up (height > 0) or down.
    /// Reset mode only.
    #[serde(rename = "pyramid-steps")]
    PyramidSteps {
        /// Rise of each ring, m (default 0.1; negative: steps down).
        #[serde(default = "d_step_height")]
        height_m: f64,
        /// Depth (tread) of each ring, m (default 1.0).
        #[serde(default = "d_step_depth")]
        depth_m: f64,
        /// Half-size of the flat platform the robot starts on, m (default 2.5).
        #[serde(default = "d_platform")]
        platform_m: f64,
    },
}

fn d_platform() -> f64 {
    2.5
}

/// How the robot touches rough ground (see the module docs).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum RoughContact {
    /// Each foot and the torso on the surface's exact tangent plane below it (default).
    #[default]
    Planes,
    /// A MuJoCo heightfield (the first representation).
    Heightfield,
}

/// `[sim.terrain]` as written: a kind with either its sizes or a difficulty level.
#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
enum TerrainSpec {
    Flat {},
    Rough {
        amplitude_m: Option<f64>,
        wavelength_m: Option<f64>,
        seed: Option<u64>,
        level: Option<u32>,
        #[serde(default)]
        contact: RoughContact,
    },
    Slope {
        degrees: Option<f64>,
        level: Option<u32>,
        #[serde(default)]
        down: bool,
    },
    Steps {
        height_m: Option<f64>,
        depth_m: Option<f64>,
        level: Option<u32>,
        #[serde(default)]
        down: bool,
    },
    Pyramid {
        degrees: Option<f64>,
        platform_m: Option<f64>,
        level: Option<u32>,
        #[serde(default)]
        down: bool,
    },
    #[serde(rename = "pyramid-steps")]
    PyramidSteps {
        height_m: Option<f64>,
        depth_m: Option<f64>,
        platform_m: Option<f64>,
        level: Option<u32>,
        #[serde(default)]
        down: bool,
    },
}

/// `Some(size)` from the size field or the level, never both.
fn size_or_level(
    field: &str,
    size: Option<f64>,
    level: Option<u32>,
    per_level: f64,
) -> Result<Option<f64>, String> {
    match (size, level) {
        (Some(_), Some(_)) => Err(format!(
            "sim.terrain: give {field} or level, not both (a level sets {field})"
        )),
        (_, Some(l)) if l >= TERRAIN_LEVELS => Err(format!(
            "sim.terrain.level = {l}: must be in 0..={}",
            TERRAIN_LEVELS - 1
        )),
        (_, Some(l)) => Ok(Some(per_level * l as f64)),
        (s, None) => Ok(s),
    }
}

impl TryFrom<TerrainSpec> for Terrain {
    type Error = String;
    fn try_from(t: TerrainSpec) -> Result<Terrain, String> {
        let sign = |down: bool| if down { -1.0 } else { 1.0 };
        Ok(match t {
            TerrainSpec::Flat {} => Terrain::Flat,
            TerrainSpec::Rough {
                amplitude_m,
                wavelength_m,
                seed,
                level,
                contact,
            } => match size_or_level("amplitude_m", amplitude_m, level, ROUGH_M_PER_LEVEL)? {
                Some(a) if a == 0.0 && level.is_some() => Terrain::Flat,
                a => Terrain::Rough {
                    amplitude_m: a.unwrap_or_else(d_amplitude),
                    wavelength_m: wavelength_m.unwrap_or_else(d_wavelength),
                    seed: seed.unwrap_or_else(d_seed),
                    contact,
                },
            },
            TerrainSpec::Pyramid {
                degrees,
                platform_m,
                level,
                down,
            } => match size_or_level("degrees", degrees, level, SLOPE_DEG_PER_LEVEL)? {
                Some(d) if d == 0.0 && level.is_some() => Terrain::Flat,
                d => Terrain::Pyramid {
                    degrees: sign(down) * d.unwrap_or_else(d_degrees),
                    platform_m: platform_m.unwrap_or_else(d_platform),
                },
            },
            TerrainSpec::PyramidSteps {
                height_m,
                depth_m,
                platform_m,
                level,
                down,
            } => match size_or_level("height_m", height_m, level, STEP_M_PER_LEVEL)? {
                Some(h) if h == 0.0 && level.is_some() => Terrain::Flat,
                h => Terrain::PyramidSteps {
                    height_m: sign(down) * h.unwrap_or_else(d_step_height),
                    depth_m: depth_m.unwrap_or_else(d_step_depth),
                    platform_m: platform_m.unwrap_or_else(d_platform),
                },
            },
            TerrainSpec::Slope {
                degrees,
                level,
                down,
            } => match size_or_level("degrees", degrees, level, SLOPE_DEG_PER_LEVEL)? {
                Some(d) if d == 0.0 && level.is_some() => Terrain::Flat,
                d => Terrain::Slope {
                    degrees: sign(down) * d.unwrap_or_else(d_degrees),
                },
            },
            TerrainSpec::Steps {
                height_m,
                depth_m,
                level,
                down,
            } => match size_or_level("height_m", height_m, level, STEP_M_PER_LEVEL)? {
                Some(h) if h == 0.0 && level.is_some() => Terrain::Flat,
                h => Terrain::Steps {
                    height_m: sign(down) * h.unwrap_or_else(d_step_height),
                    depth_m: depth_m.unwrap_or_else(d_step_depth),
                },
            },
        })
    }
}

/// The kinds of the difficulty table ([`Terrain::at_level`]): rough ground and the four
/// pyramids (slopes and steps, up and down, the same whichever way the robot walks).
pub const LEVELLED_KINDS: [&str; 5] = ["rough", "slope-up", "slope-down", "steps-up", "steps-down"];

/// One sinusoid of the rough surface: `a·sin(2π(m x + n y)/P + φ)`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Wave {
    m: f64,
    n: f64,
    a: f64,
    phase: f64,
}

impl Terrain {
    /// The documented defaults of a kind (`--terrain NAME`): `flat`, `rough`, `slope`, `steps`.
    pub fn named(name: &str) -> Result<Terrain, String> {
        Ok(match name {
            "flat" => Terrain::Flat,
            "rough" => Terrain::Rough {
                amplitude_m: d_amplitude(),
                wavelength_m: d_wavelength(),
                seed: d_seed(),
                contact: RoughContact::Planes,
            },
            "slope" => Terrain::Slope {
                degrees: d_degrees(),
            },
            "steps" => Terrain::Steps {
                height_m: d_step_height(),
                depth_m: d_step_depth(),
            },
            "pyramid" => Terrain::Pyramid {
                degrees: d_degrees(),
                platform_m: d_platform(),
            },
            "pyramid-steps" => Terrain::PyramidSteps {
                height_m: d_step_height(),
                depth_m: d_step_depth(),
                platform_m: d_platform(),
            },
            other => {
                return Err(format!(
                    "--terrain {other}: allowed are flat, rough, slope, steps, pyramid, pyramid-steps"
                ));
            }
        })
    }

    /// The terrain `kind` (one of [`LEVELLED_KINDS`]) at difficulty `level` (0..=9): rough
    /// amplitude 0.025·L m; pyramid slopes of 2·L degrees; pyramid steps 0.04·L m high with
    /// 1 m treads; each pyramid around a 5 m × 5 m platform, up (`-up`) or down (`-down`)
    /// whichever way the robot walks. Level 0 is flat ground for every kind.
    pub fn at_level(kind: &str, level: u32) -> Result<Terrain, String> {
        if level >= TERRAIN_LEVELS {
            return Err(format!(
                "terrain level {level}: must be in 0..={}",
                TERRAIN_LEVELS - 1
            ));
        }
        let l = level as f64;
        let t = match kind {
            "rough" => Terrain::Rough {
                amplitude_m: ROUGH_M_PER_LEVEL * l,
                wavelength_m: d_wavelength(),
                seed: d_seed(),
                contact: RoughContact::Planes,
            },
            "slope-up" | "slope-down" => Terrain::Pyramid {
                degrees: SLOPE_DEG_PER_LEVEL * l * if kind == "slope-up" { 1.0 } else { -1.0 },
                platform_m: d_platform(),
            },
            "steps-up" | "steps-down" => Terrain::PyramidSteps {
                height_m: STEP_M_PER_LEVEL * l * if kind == "steps-up" { 1.0 } else { -1.0 },
                depth_m: d_step_depth(),
                platform_m: d_platform(),
            },
            other => {
                return Err(format!(
                    "terrain kind {other:?}: the kinds with levels are {}",
                    LEVELLED_KINDS.join(", ")
                ));
            }
        };
        Ok(if level == 0 { Terrain::Flat } else { t })
    }

    /// Flat ground (the default: a config without `[sim.terrain]` serialises, and hashes, as
    /// before terrains existed).
    pub fn is_flat(&self) -> bool {
        *self == Terrain::Flat
    }

    /// The kind's name.
    pub fn name(&self) -> &'static str {
        match self {
            Terrain::Flat => "flat",
            Terrain::Rough { .. } => "rough",
            Terrain::Slope { .. } => "slope",
            Terrain::Steps { .. } => "steps",
            Terrain::Pyramid { .. } => "pyramid",
            Terrain::PyramidSteps { .. } => "pyramid-steps",
        }
    }

    /// A pyramid: centred on the start and not periodic, so only for reset-mode trials.
    pub fn is_pyramid(&self) -> bool {
        matches!(self, Terrain::Pyramid { .. } | Terrain::PyramidSteps { .. })
    }

    /// Checks the parameters; the error names the field.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad =
            |field: &'static str, v: f64, allowed: &str| Err(SimError::config(field, v, allowed));
        match *self {
            Terrain::Flat => Ok(()),
            Terrain::Rough {
                amplitude_m,
                wavelength_m,
                ..
            } => {
                if !(amplitude_m.is_finite() && amplitude_m > 0.0 && amplitude_m <= 2.0) {
                    return bad(
                        "terrain.amplitude_m",
                        amplitude_m,
                        "must be in (0, 2] metres",
                    );
                }
                if !(wavelength_m.is_finite() && (0.2..=10.0).contains(&wavelength_m)) {
                    return bad(
                        "terrain.wavelength_m",
                        wavelength_m,
                        "must be in [0.2, 10] metres (the heightfield's grid is wavelength/8)",
                    );
                }
                Ok(())
            }
            Terrain::Slope { degrees } => {
                if !(degrees.is_finite() && degrees.abs() <= 30.0) {
                    return bad("terrain.degrees", degrees, "must be in [-30, 30]");
                }
                Ok(())
            }
            Terrain::Steps { height_m, depth_m } => {
                if !(height_m.is_finite() && height_m.abs() <= 1.0) {
                    return bad("terrain.height_m", height_m, "must be in [-1, 1] metres");
                }
                if !(depth_m.is_finite() && (0.1..=10.0).contains(&depth_m)) {
                    return bad("terrain.depth_m", depth_m, "must be in [0.1, 10] metres");
                }
                Ok(())
            }
            Terrain::Pyramid {
                degrees,
                platform_m,
            } => {
                if !(degrees.is_finite() && degrees.abs() <= 30.0) {
                    return bad("terrain.degrees", degrees, "must be in [-30, 30]");
                }
                check_platform(platform_m)
            }
            Terrain::PyramidSteps {
                height_m,
                depth_m,
                platform_m,
            } => {
                if !(height_m.is_finite() && height_m.abs() <= 1.0) {
                    return bad("terrain.height_m", height_m, "must be in [-1, 1] metres");
                }
                if !(depth_m.is_finite() && (0.5..=10.0).contains(&depth_m)) {
                    return bad("terrain.depth_m", depth_m, "must be in [0.5, 10] metres");
                }
                check_platform(platform_m)
            }
        }
    }

    /// The rough surface's sinusoids: 12 waves with integer wave numbers (m, n) over the period
    /// (so z is exactly periodic), |k| within ±30% of 1/wavelength, uniform directions, phases
    /// and weights in [0.5, 1] from the seed; scaled afterwards to the amplitude.
    fn waves(wavelength_m: f64, seed: u64) -> Vec<Wave> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let k0 = TERRAIN_PERIOD_M / wavelength_m;
        (0..12)
            .map(|_| {
                let k = k0 * rng.random_range(0.7..1.3);
                let dir = rng.random_range(0.0..PI);
                Wave {
                    m: (k * dir.cos()).round(),
                    n: (k * dir.sin()).round(),
                    a: rng.random_range(0.5..1.0),
                    phase: rng.random_range(0.0..2.0 * PI),
                }
            })
            .collect()
    }

    /// The unscaled rough surface at (x, y).
    fn rough_raw(waves: &[Wave], x: f64, y: f64) -> f64 {
        waves
            .iter()
            .map(|w| w.a * (2.0 * PI * (w.m * x + w.n * y) / TERRAIN_PERIOD_M + w.phase).sin())
            .sum()
    }

    /// Grid cells per period of the rough heightfield: even (so that the field's 2.5 periods
    /// are whole cells) and fine enough for a spacing of at most wavelength/8 and 0.25 m. The
    /// grid points repeat exactly every period, so MuJoCo's interpolated surface is exactly
    /// periodic too.
    fn cells_per_period(wavelength_m: f64) -> usize {
        let max_spacing = (wavelength_m / 8.0).min(0.25);
        2 * (TERRAIN_PERIOD_M / (2.0 * max_spacing)).ceil() as usize
    }

    /// The rough surface: its waves and the factor that scales their sum to the amplitude (the
    /// sum's peak over the grid points of one period, which are all the grid's values).
    fn rough_surface(amplitude_m: f64, wavelength_m: f64, seed: u64) -> (Vec<Wave>, f64) {
        let waves = Terrain::waves(wavelength_m, seed);
        let c = Terrain::cells_per_period(wavelength_m);
        let s = TERRAIN_PERIOD_M / c as f64;
        let mut peak = 0.0f64;
        for r in 0..c {
            for col in 0..c {
                let v = Terrain::rough_raw(&waves, col as f64 * s, r as f64 * s);
                peak = peak.max(v.abs());
            }
        }
        (waves, amplitude_m / peak.max(1e-12))
    }

    /// The rough heightfield as MuJoCo wants it: `(n, data)` with an n × n grid over
    /// [−E, E]², row r at y = −E + 2E·r/(n−1), column c at x likewise, data in [0, 1] (height
    /// = −A + 2A·data).
    fn rough_grid(amplitude_m: f64, wavelength_m: f64, seed: u64) -> (usize, Vec<f32>) {
        let (waves, scale) = Terrain::rough_surface(amplitude_m, wavelength_m, seed);
        let e = TERRAIN_HALF_EXTENT_M;
        let cells = Terrain::cells_per_period(wavelength_m) * 5 / 2;
        let n = 2 * cells + 1;
        let step = e / cells as f64;
        let mut data = Vec::with_capacity(n * n);
        for r in 0..n {
            for c in 0..n {
                let z = Terrain::rough_raw(&waves, -e + c as f64 * step, -e + r as f64 * step);
                data.push(
                    (((z * scale + amplitude_m) / (2.0 * amplitude_m)) as f32).clamp(0.0, 1.0),
                );
            }
        }
        (n, data)
    }

    /// The surface heights at the points `xy`, m (see [`Terrain::height_at`]).
    pub fn heights(&self, xy: &[(f64, f64)]) -> Vec<f64> {
        let s = Surface::new(self);
        xy.iter().map(|&(x, y)| s.height(x, y)).collect()
    }

    /// The surface height at (x, y), m. MuJoCo's rough heightfield interpolates this between
    /// grid points `s ≤ wavelength/8` apart, so it differs from this by at most about
    /// `A·(πs/λ)²/2` (6 mm for the defaults); the other kinds are exact.
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        self.heights(&[(x, y)])[0]
    }

    /// A height grid for drawing: `nx × ny` heights, row-major in y, from (x0, y0) every `dx`
    /// metres.
    pub fn sample_grid(&self, x0: f64, y0: f64, dx: f64, nx: usize, ny: usize) -> Vec<f64> {
        let pts: Vec<(f64, f64)> = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (x0 + i as f64 * dx, y0 + j as f64 * dx)))
            .collect();
        self.heights(&pts)
    }

    /// Where to move a robot at (x, y) between trials: `Some((dx, dy, dz))` to add to its
    /// position so that the ground under it is the same, `None` to leave it (see the module
    /// docs; flat ground is handled by the simulator's own rule).
    pub fn recentre(&self, x: f64, y: f64) -> Option<(f64, f64, f64)> {
        let p = TERRAIN_PERIOD_M;
        match *self {
            Terrain::Flat => None,
            Terrain::Rough { .. } => {
                let (nx, ny) = ((x / p).round(), (y / p).round());
                (nx != 0.0 || ny != 0.0).then_some((-nx * p, -ny * p, 0.0))
            }
            Terrain::Slope { degrees } => {
                let dx = if x.abs() > p { -x } else { 0.0 };
                let dy = if y.abs() > p { -y } else { 0.0 };
                (dx != 0.0 || dy != 0.0).then_some((dx, dy, dx * degrees.to_radians().tan()))
            }
            Terrain::Steps { height_m, depth_m } => {
                let k = if x.abs() > p {
                    (x / depth_m).round()
                } else {
                    0.0
                };
                let dy = if y.abs() > p { -y } else { 0.0 };
                (k != 0.0 || dy != 0.0).then_some((-k * depth_m, dy, -k * height_m))
            }
            Terrain::Pyramid { .. } | Terrain::PyramidSteps { .. } => None,
        }
    }

    /// Replaces the model's `<geom … name="ground" …/>` with this terrain's geoms (keeping its
    /// contact, friction and colour attributes), and declares the rough heightfield. Flat: the
    /// XML unchanged. Errors if the model has no such geom.
    pub fn edit_xml(&self, xml: &str) -> Result<String, String> {
        if *self == Terrain::Flat {
            return Ok(xml.to_string());
        }
        let (start, end) = find_ground(xml)
            .ok_or("the model has no <geom name=\"ground\" …/> for the terrain to replace")?;
        let attrs = keep_attributes(&xml[start..end]);
        let geoms = match *self {
            Terrain::Flat => unreachable!(),
            Terrain::Rough {
                amplitude_m,
                contact: RoughContact::Heightfield,
                ..
            } => format!(
                r#"<geom name="ground" type="hfield" hfield="scope_terrain" pos="0 0 {:.17}" {attrs}/>"#,
                -amplitude_m
            ),
            Terrain::Rough { .. } => {
                // One mocap plane per foot and one for the torso: each collides only with its
                // own geom (the bits are set after compiling, model.rs).
                let planes = count_feet(xml) + 1;
                let attrs = without_contact_bits(&attrs);
                (0..planes)
                    .map(|i| {
                        format!(
                            r#"<body name="{CONTACT_PLANE_BODY}{i}" mocap="true"><geom name="scope_ground_{i}" type="box" size="{h} {h} {d}" pos="0 0 {z}" contype="0" conaffinity="0" {attrs}/></body>"#,
                            h = CONTACT_PLANE_HALF_SIZE_M,
                            d = CONTACT_PLANE_DEPTH_M / 2.0,
                            z = -CONTACT_PLANE_DEPTH_M / 2.0
                        )
                    })
                    .collect()
            }
            Terrain::Pyramid {
                degrees,
                platform_m: c,
            } => {
                let (sn, cs) = (degrees.to_radians().sin(), degrees.to_radians().cos());
                if degrees >= 0.0 {
                    // A valley: the solid under max(platform, four faces) is the union of the
                    // half-spaces under five planes.
                    let mut g =
                        format!(r#"<geom name="ground" type="plane" size="0 0 1" {attrs}/>"#);
                    for (k, (px, py, nx, ny)) in [
                        (c, 0.0, -sn, 0.0),
                        (-c, 0.0, sn, 0.0),
                        (0.0, c, 0.0, -sn),
                        (0.0, -c, 0.0, sn),
                    ]
                    .into_iter()
                    .enumerate()
                    {
                        g.push_str(&format!(
                            r#"<geom name="ground_face_{k}" type="plane" size="0 0 1" pos="{px:.17} {py:.17} 0" zaxis="{nx:.17} {ny:.17} {cs:.17}" {attrs}/>"#
                        ));
                    }
                    g
                } else {
                    // A peak: one convex solid, the frustum from the platform down to the edge.
                    format!(r#"<geom name="ground" type="mesh" mesh="scope_pyramid" {attrs}/>"#)
                }
            }
            Terrain::PyramidSteps {
                height_m,
                depth_m,
                platform_m,
            } => pyramid_steps_xml(height_m, depth_m, platform_m, &attrs),
            // The plane's normal (−sin θ, 0, cos θ): uphill along +x, in any angle unit.
            Terrain::Slope { degrees } => format!(
                r#"<geom name="ground" type="plane" size="0 0 1" zaxis="{:.17} 0 {:.17}" {attrs}/>"#,
                -degrees.to_radians().sin(),
                degrees.to_radians().cos()
            ),
            Terrain::Steps { height_m, depth_m } => {
                let e = TERRAIN_HALF_EXTENT_M;
                let k_max = (e / depth_m).ceil() as i64;
                let bottom = -e;
                let mut s = String::new();
                // Step k spans x in [(k − ½)d, (k + ½)d) with its top at k·h: the robot starts
                // in the middle of step 0.
                for k in -k_max..=k_max {
                    let top = height_m * k as f64;
                    let name = if k == 0 {
                        "ground".to_string()
                    } else {
                        format!("ground_step_{}", k + k_max)
                    };
                    s.push_str(&format!(
                        r#"<geom name="{name}" type="box" size="{:.17} {e} {:.17}" pos="{:.17} 0 {:.17}" {attrs}/>"#,
                        depth_m / 2.0,
                        (top - bottom) / 2.0,
                        k as f64 * depth_m,
                        (top + bottom) / 2.0,
                    ));
                }
                s
            }
        };
        let mut out = String::with_capacity(xml.len() + geoms.len() + 200);
        out.push_str(&xml[..start]);
        out.push_str(&geoms);
        out.push_str(&xml[end..]);
        if let Terrain::Pyramid {
            degrees,
            platform_m: c,
        } = *self
            && degrees < 0.0
        {
            let e = TERRAIN_HALF_EXTENT_M;
            let bottom = -(e - c) * degrees.abs().to_radians().tan();
            let mut v = String::new();
            for (h, z) in [(c, 0.0), (e, bottom)] {
                for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
                    v.push_str(&format!("{:.17} {:.17} {z:.17} ", sx * h, sy * h));
                }
            }
            let asset = format!(
                r#"<asset><mesh name="scope_pyramid" vertex="{}"/></asset>"#,
                v.trim()
            );
            let at = out
                .find("<worldbody")
                .ok_or("the model has no <worldbody>")?;
            out.insert_str(at, &asset);
        }
        if let Terrain::Rough {
            amplitude_m,
            wavelength_m,
            contact: RoughContact::Heightfield,
            ..
        } = *self
        {
            let e = TERRAIN_HALF_EXTENT_M;
            let n = 2 * (Terrain::cells_per_period(wavelength_m) * 5 / 2) + 1;
            let asset = format!(
                r#"<asset><hfield name="scope_terrain" nrow="{n}" ncol="{n}" size="{e} {e} {:.17} 1"/></asset>"#,
                2.0 * amplitude_m
            );
            let at = out
                .find("<worldbody")
                .ok_or("the model has no <worldbody>")?;
            out.insert_str(at, &asset);
        }
        Ok(out)
    }

    /// The rough heightfield's data (row-major, in [0, 1]) to write into the compiled model,
    /// if this is the rough kind.
    pub(crate) fn hfield_data(&self) -> Option<(usize, Vec<f32>)> {
        match *self {
            Terrain::Rough {
                amplitude_m,
                wavelength_m,
                seed,
                contact: RoughContact::Heightfield,
            } => Some(Terrain::rough_grid(amplitude_m, wavelength_m, seed)),
            _ => None,
        }
    }
}

/// The prefix of the mocap bodies that carry the contact planes of rough ground
/// (`scope_contact_0`, …: one per foot in model order, then the torso).
pub const CONTACT_PLANE_BODY: &str = "scope_contact_";

/// Half the side of a contact plane, m: a box whose top face is the tangent plane (MuJoCo's
/// broad phase does not pair planes carried by moving bodies), wider than the Mantis's torso.
pub const CONTACT_PLANE_HALF_SIZE_M: f64 = 3.0;

/// The depth of a contact plane's box below its top face, m.
pub const CONTACT_PLANE_DEPTH_M: f64 = 1.0;

fn check_platform(c: f64) -> Result<(), SimError> {
    if c.is_finite() && (0.5..=20.0).contains(&c) {
        Ok(())
    } else {
        Err(SimError::config(
            "terrain.platform_m",
            c,
            "must be in [0.5, 20] metres (half the side of the flat start)",
        ))
    }
}

/// The feet of a model, from its `name="<LEG>_foot"` attributes.
fn count_feet(xml: &str) -> usize {
    xml.match_indices("name=\"")
        .filter(|(i, m)| {
            let v = &xml[i + m.len()..];
            v.find('"').is_some_and(|end| v[..end].ends_with("_foot"))
        })
        .count()
}

/// `attrs` without `contype` and `conaffinity`.
fn without_contact_bits(attrs: &str) -> String {
    attrs
        .split(' ')
        .filter(|a| !a.starts_with("contype=") && !a.starts_with("conaffinity="))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Square rings of steps around the platform: the platform and each ring `k` (between half
/// sizes c + (k−1)d and c + kd, its top at k·h) as four boxes that do not overlap.
fn pyramid_steps_xml(h: f64, d: f64, c: f64, attrs: &str) -> String {
    let e = TERRAIN_HALF_EXTENT_M;
    let rings = ((e - c) / d).ceil() as usize;
    let bottom = -(rings as f64 + 1.0) * h.abs() - 1.0;
    let boxed = |name: String, x: [f64; 2], y: [f64; 2], top: f64| {
        format!(
            r#"<geom name="{name}" type="box" size="{:.17} {:.17} {:.17}" pos="{:.17} {:.17} {:.17}" {attrs}/>"#,
            (x[1] - x[0]) / 2.0,
            (y[1] - y[0]) / 2.0,
            (top - bottom) / 2.0,
            (x[0] + x[1]) / 2.0,
            (y[0] + y[1]) / 2.0,
            (top + bottom) / 2.0,
        )
    };
    let mut s = boxed("ground".into(), [-c, c], [-c, c], 0.0);
    for k in 1..=rings {
        let (a, b) = (c + (k - 1) as f64 * d, (c + k as f64 * d).min(e));
        let top = h * k as f64;
        s.push_str(&boxed(format!("ground_ring_{k}_px"), [a, b], [-b, b], top));
        s.push_str(&boxed(
            format!("ground_ring_{k}_mx"),
            [-b, -a],
            [-b, b],
            top,
        ));
        s.push_str(&boxed(format!("ground_ring_{k}_py"), [-a, a], [a, b], top));
        s.push_str(&boxed(
            format!("ground_ring_{k}_my"),
            [-a, a],
            [-b, -a],
            top,
        ));
    }
    s
}

/// A terrain's surface, ready to evaluate: `z(x, y)` and its gradient (the rough waves and
/// their scale computed once).
#[derive(Clone, Debug)]
pub(crate) struct Surface {
    terrain: Terrain,
    waves: Vec<Wave>,
    scale: f64,
}

impl Surface {
    pub(crate) fn new(t: &Terrain) -> Surface {
        let (waves, scale) = match *t {
            Terrain::Rough {
                amplitude_m,
                wavelength_m,
                seed,
                ..
            } => Terrain::rough_surface(amplitude_m, wavelength_m, seed),
            _ => (Vec::new(), 0.0),
        };
        Surface {
            terrain: t.clone(),
            waves,
            scale,
        }
    }

    /// The height at (x, y), m.
    pub(crate) fn height(&self, x: f64, y: f64) -> f64 {
        match self.terrain {
            Terrain::Flat => 0.0,
            Terrain::Rough { .. } => Terrain::rough_raw(&self.waves, x, y) * self.scale,
            Terrain::Slope { degrees } => x * degrees.to_radians().tan(),
            Terrain::Steps { height_m, depth_m } => height_m * (x / depth_m + 0.5).floor(),
            Terrain::Pyramid {
                degrees,
                platform_m,
            } => degrees.to_radians().tan() * (x.abs().max(y.abs()) - platform_m).max(0.0),
            Terrain::PyramidSteps {
                height_m,
                depth_m,
                platform_m,
            } => {
                let r = x.abs().max(y.abs());
                if r <= platform_m {
                    0.0
                } else {
                    height_m * ((r - platform_m) / depth_m).ceil()
                }
            }
        }
    }

    /// The height and its gradient (∂z/∂x, ∂z/∂y) at (x, y) of the rough surface (exact: the
    /// sinusoids' derivatives); other kinds: the height and a zero gradient.
    pub(crate) fn height_and_gradient(&self, x: f64, y: f64) -> (f64, f64, f64) {
        if self.waves.is_empty() {
            return (self.height(x, y), 0.0, 0.0);
        }
        let (mut z, mut gx, mut gy) = (0.0, 0.0, 0.0);
        let k = 2.0 * PI / TERRAIN_PERIOD_M;
        for w in &self.waves {
            let arg = k * (w.m * x + w.n * y) + w.phase;
            let (sn, cs) = arg.sin_cos();
            z += w.a * sn;
            gx += w.a * cs * k * w.m;
            gy += w.a * cs * k * w.n;
        }
        (z * self.scale, gx * self.scale, gy * self.scale)
    }
}

/// The byte range of the first `<geom …/>` element whose `name` is `ground`.
fn find_ground(xml: &str) -> Option<(usize, usize)> {
    let mut from = 0;
    while let Some(i) = xml[from..].find("<geom") {
        let start = from + i;
        let end = start + xml[start..].find("/>")? + 2;
        let el = &xml[start..end];
        if el.contains(r#"name="ground""#) || el.contains("name='ground'") {
            return Some((start, end));
        }
        from = end;
    }
    None
}

/// The attributes of a geom element worth keeping on the terrain (contact, friction, solver,
/// colour), as `key="value"` text.
fn keep_attributes(el: &str) -> String {
    const KEEP: [&str; 11] = [
        "class",
        "contype",
        "conaffinity",
        "condim",
        "friction",
        "solref",
        "solimp",
        "solmix",
        "margin",
        "rgba",
        "priority",
    ];
    let mut out = Vec::new();
    for k in KEEP {
        let pat = format!(" {k}=\"");
        if let Some(i) = el.find(&pat) {
            let v0 = i + pat.len();
            if let Some(len) = el[v0..].find('"') {
                out.push(format!("{k}=\"{}\"", &el[v0..v0 + len]));
            }
        }
    }
    out.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rough_is_periodic_and_scaled_to_its_amplitude() {
        let t = Terrain::named("rough").unwrap();
        let Terrain::Rough { amplitude_m, .. } = t else {
            unreachable!()
        };
        for (x, y) in [(0.3, -1.7), (5.25, 9.1), (-13.0, 2.2)] {
            let h = t.height_at(x, y);
            for (kx, ky) in [(1.0, 0.0), (0.0, 1.0), (-2.0, 1.0)] {
                let h2 = t.height_at(x + kx * TERRAIN_PERIOD_M, y + ky * TERRAIN_PERIOD_M);
                assert!((h - h2).abs() < 1e-9, "{h} vs {h2}");
            }
            assert!(h.abs() <= amplitude_m + 1e-12);
        }
        let (n, data) = Terrain::rough_grid(0.08, 1.5, 1);
        assert_eq!(data.len(), n * n);
        let (lo, hi) = data
            .iter()
            .fold((1.0f32, 0.0f32), |(a, b), &v| (a.min(v), b.max(v)));
        // The peak (up or down) reaches the amplitude exactly.
        assert!(lo >= 0.0 && hi <= 1.0, "{lo} {hi}");
        assert!((hi - 1.0).abs() < 1e-6 || lo.abs() < 1e-6, "{lo} {hi}");
        // The grid repeats every period: row r and row r + cells are the same heights, and
        // they are the surface's.
        let cells = Terrain::cells_per_period(1.5);
        let e = TERRAIN_HALF_EXTENT_M;
        let step = 2.0 * e / (n - 1) as f64;
        for (r, c) in [(3, 7), (100, 250), (17, 40)] {
            assert!((data[r * n + c] - data[(r + cells) * n + c]).abs() < 1e-6);
            assert!((data[r * n + c] - data[r * n + c + 2 * cells]).abs() < 1e-6);
            let z = t.height_at(-e + c as f64 * step, -e + r as f64 * step);
            let z_grid = -0.08 + 0.16 * data[r * n + c] as f64;
            assert!((z - z_grid).abs() < 1e-6, "{z} vs {z_grid}");
        }
        // Another seed, another surface; the same seed, the same one.
        let other = Terrain::Rough {
            amplitude_m: 0.08,
            wavelength_m: 1.5,
            seed: 2,
            contact: RoughContact::Planes,
        };
        assert_ne!(t.height_at(1.0, 1.0), other.height_at(1.0, 1.0));
        assert_eq!(t.height_at(1.0, 1.0), t.clone().height_at(1.0, 1.0));
    }

    #[test]
    fn recentring_keeps_the_ground_under_the_robot() {
        for t in ["rough", "slope", "steps"].map(|n| Terrain::named(n).unwrap()) {
            for (x, y) in [(37.3, -4.1), (-25.0, 31.7), (61.0, 0.4)] {
                let (dx, dy, dz) = t.recentre(x, y).unwrap();
                let (x2, y2) = (x + dx, y + dy);
                assert!(x2.abs() <= TERRAIN_PERIOD_M && y2.abs() <= TERRAIN_PERIOD_M);
                // The ground at the new place, moved by dz, is the ground at the old place.
                for (ox, oy) in [(0.0, 0.0), (1.3, -0.7), (-2.1, 1.9)] {
                    let before = t.height_at(x + ox, y + oy);
                    let after = t.height_at(x2 + ox, y2 + oy) - dz;
                    assert!(
                        (before - after).abs() < 1e-9,
                        "{t:?} at ({x},{y}): {before} vs {after}"
                    );
                }
            }
            assert_eq!(t.recentre(1.0, -2.0), None);
        }
        assert_eq!(Terrain::Flat.recentre(1e6, 0.0), None);
    }

    #[test]
    fn the_ground_geom_is_replaced_keeping_its_contact_attributes() {
        let xml = r#"<mujoco><worldbody><geom name="ground" type="plane" size="0 0 1" conaffinity="3" friction="12 0.005 0.0001" rgba="0.4 0.5 0.4 1"/><body/></worldbody></mujoco>"#;
        for name in ["rough", "slope", "steps"] {
            let t = Terrain::named(name).unwrap();
            let out = t.edit_xml(xml).unwrap();
            assert!(
                !out.contains(r#"type="plane" size="0 0 1" conaffinity"#),
                "{name}"
            );
            assert!(out.contains(r#"friction="12 0.005 0.0001""#), "{name}");
            // Rough ground's contact planes get their own bits after compiling.
            assert_eq!(
                out.contains(r#"conaffinity="3""#),
                name != "rough",
                "{name}"
            );
        }
        let hfield = Terrain::Rough {
            amplitude_m: 0.08,
            wavelength_m: 1.5,
            seed: 1,
            contact: RoughContact::Heightfield,
        };
        assert!(hfield.edit_xml(xml).unwrap().contains("<hfield"));
        // The xml has no feet: one contact plane, the torso's.
        let planes = Terrain::named("rough").unwrap().edit_xml(xml).unwrap();
        assert!(!planes.contains("<hfield") && planes.contains("scope_contact_0"));
        assert!(!planes.contains("scope_contact_1"));
        assert_eq!(Terrain::Flat.edit_xml(xml).unwrap(), xml);
        assert!(
            Terrain::named("steps")
                .unwrap()
                .edit_xml("<mujoco/>")
                .is_err()
        );
        assert!(Terrain::named("bumpy").is_err());
    }

    #[test]
    fn levels_set_the_sizes_of_the_table_and_level_zero_is_flat() {
        let read = |t: &str| toml::from_str::<Terrain>(t);
        assert_eq!(
            read("kind = \"slope\"\nlevel = 5").unwrap(),
            Terrain::Slope { degrees: 10.0 }
        );
        assert_eq!(
            read("kind = \"slope\"\nlevel = 5\ndown = true").unwrap(),
            Terrain::Slope { degrees: -10.0 }
        );
        assert_eq!(
            read("kind = \"steps\"\nlevel = 9").unwrap(),
            Terrain::Steps {
                height_m: 0.36,
                depth_m: 1.0
            }
        );
        let r = read("kind = \"rough\"\nlevel = 4").unwrap();
        assert_eq!(r, Terrain::at_level("rough", 4).unwrap());
        assert!(
            matches!(r, Terrain::Rough { amplitude_m, .. } if (amplitude_m - 0.1).abs() < 1e-15)
        );
        for k in LEVELLED_KINDS {
            assert_eq!(Terrain::at_level(k, 0).unwrap(), Terrain::Flat);
        }
        assert_eq!(read("kind = \"rough\"\nlevel = 0").unwrap(), Terrain::Flat);
        // Without a level, the sizes as before.
        assert_eq!(
            read("kind = \"slope\"").unwrap(),
            Terrain::Slope { degrees: 5.0 }
        );
        let e = read("kind = \"slope\"\nlevel = 10")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sim.terrain.level = 10: must be in 0..=9"),
            "{e}"
        );
        let e = read("kind = \"steps\"\nlevel = 2\nheight_m = 0.1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("height_m or level, not both"), "{e}");
        assert!(read("kind = \"flat\"\nlevel = 2").is_err());
        // The sizes are what is saved: a level reads back as its sizes.
        let saved = toml::to_string(&Terrain::at_level("steps-down", 3).unwrap()).unwrap();
        assert_eq!(
            read(&saved).unwrap(),
            Terrain::at_level("steps-down", 3).unwrap()
        );
        assert!(Terrain::at_level("stairs", 1).is_err());
    }
}
