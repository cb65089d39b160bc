//! [`MapElites`]: quality diversity with a grid archive (Mouret & Clune 2015), behind the same
//! ask/tell [`Optimizer`] surface, the behaviour descriptors carried by
//! [`Optimizer::tell_evaluations`].
//!
//! - **Archive** ([`GridArchive`]): any number of descriptor dimensions, each cut into `bins`
//!   equal intervals over `[lo, hi]`; a descriptor value `d` falls in bin
//!   `clamp(⌊(d − lo) / (hi − lo) · bins⌋, 0, bins − 1)` (pyribs's `GridArchive`: values outside
//!   the range go to the edge bins), and the cell index is row-major over the dimensions. A
//!   cell keeps one elite; a newcomer replaces it only when **strictly** better.
//! - **Emitters** ([`Emitter`]): Gaussian mutation `x' = x_i + σ·N(0, I)`, or iso+line
//!   variation (Vassiliades & Mouret 2018) `x' = x_i + σ_iso·N(0, I) + σ_line·N(0, 1)·(x_j − x_i)`,
//!   with `x_i`, `x_j` elites drawn uniformly with replacement; while the archive is empty a
//!   batch is `x0 + σ_iso·N(0, I)` (as pyribs's `IsoLineEmitter`), or, with `initial > 0`, the
//!   first `initial` evaluations are uniform random genomes in the bounds. Solutions are
//!   clipped to the bounds when there are bounds.
//! - **Metrics** ([`QdStats`], after every batch): the QD score `Σ_{filled cells} (f − offset)`
//!   with the stated offset, coverage = filled ÷ cells, and the maximum and mean fitness of the
//!   elites.
//!
//! Every draw comes from one seeded ChaCha8 stream; the state (archive, stream, pending batch)
//! is plain serde data, so a run resumes bit-identically.

use std::collections::BTreeMap;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::es::{derives_from, stream};
use crate::{Batch, Evaluation, EvoError, Optimizer};

/// The most cells an archive may have (10⁷: a guard against a typo in the bins).
pub const MAX_CELLS: usize = 10_000_000;

/// ChaCha stream of the emitter's draws.
const STREAM_EMIT: u64 = 1;

/// One elite: the best genome found for its cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Elite {
    /// The cell (row-major index over the grid).
    pub cell: usize,
    /// Its fitness.
    pub fitness: f64,
    /// Its behaviour descriptor.
    pub descriptor: Vec<f64>,
    /// Its genome.
    pub genome: Vec<f64>,
}

/// What an insertion did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Insert {
    /// The cell was empty.
    New,
    /// The newcomer beat the cell's elite.
    Improved,
    /// The cell's elite is at least as good.
    Rejected,
}

/// A grid of cells over the descriptor space, one elite per cell.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GridArchive {
    bins: Vec<usize>,
    ranges: Vec<[f64; 2]>,
    /// The elites in the order their cells were first filled.
    elites: Vec<Elite>,
    /// Cell → position in `elites` (rebuilt on deserialisation).
    #[serde(skip)]
    slot: BTreeMap<usize, usize>,
}

/// The archive's metrics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct QdStats {
    /// Filled cells.
    pub elites: usize,
    /// Filled cells ÷ cells.
    pub coverage: f64,
    /// `Σ (fitness − offset)` over the elites.
    pub qd_score: f64,
    /// The offset used for `qd_score`.
    pub qd_offset: f64,
    /// The best elite's fitness (−∞ when empty).
    pub max_fitness: f64,
    /// The elites' mean fitness (NaN when empty).
    pub mean_fitness: f64,
}

impl GridArchive {
    /// An empty grid of `bins[k]` bins over `ranges[k] = [lo, hi]` for each descriptor
    /// dimension k. Errors: no dimension, a zero bin count, an empty or non-finite range, more
    /// than [`MAX_CELLS`] cells.
    pub fn new(bins: Vec<usize>, ranges: Vec<[f64; 2]>) -> Result<GridArchive, EvoError> {
        let bad = |field: &'static str, value: String, reason: &str| EvoError::InvalidConfig {
            field,
            value,
            reason: reason.into(),
        };
        if bins.is_empty() || bins.len() != ranges.len() {
            return Err(bad(
                "qd.bins",
                format!("{} dimensions for {} ranges", bins.len(), ranges.len()),
                "give one bin count per descriptor dimension (at least one)",
            ));
        }
        if let Some(k) = bins.iter().position(|&b| b == 0) {
            return Err(bad(
                "qd.bins",
                format!("{bins:?}"),
                &format!("dimension {k} has 0 bins; each needs at least 1"),
            ));
        }
        if let Some(r) = ranges
            .iter()
            .find(|[lo, hi]| !(lo.is_finite() && hi.is_finite() && lo < hi))
        {
            return Err(bad(
                "qd.ranges",
                format!("{r:?}"),
                "each range must be [lo, hi] with finite lo < hi",
            ));
        }
        let cells = bins
            .iter()
            .try_fold(1usize, |acc, &b| acc.checked_mul(b))
            .filter(|&c| c <= MAX_CELLS);
        if cells.is_none() {
            return Err(bad(
                "qd.bins",
                format!("{bins:?}"),
                &format!("the grid would have more than {MAX_CELLS} cells"),
            ));
        }
        Ok(GridArchive {
            bins,
            ranges,
            elites: Vec::new(),
            slot: BTreeMap::new(),
        })
    }

    /// Descriptor dimensions.
    pub fn dims(&self) -> usize {
        self.bins.len()
    }

    /// Cells in the grid: the product of the bins.
    pub fn cells(&self) -> usize {
        self.bins.iter().product()
    }

    /// The cell of descriptor `d` (its length must be [`GridArchive::dims`]).
    pub fn cell_of(&self, d: &[f64]) -> usize {
        let mut cell = 0;
        for ((&x, &[lo, hi]), &b) in d.iter().zip(&self.ranges).zip(&self.bins) {
            let t = ((x - lo) / (hi - lo) * b as f64).floor();
            // NaN compares false everywhere: it lands in bin 0, like −∞.
            let k = if t >= b as f64 {
                b - 1
            } else if t > 0.0 {
                t as usize
            } else {
                0
            };
            cell = cell * b + k;
        }
        cell
    }

    /// Offers a genome to its cell; it stays only if the cell is empty or it is strictly better
    /// than the cell's elite.
    pub fn insert(&mut self, genome: &[f64], fitness: f64, descriptor: &[f64]) -> Insert {
        let cell = self.cell_of(descriptor);
        match self.slot.get(&cell) {
            Some(&i) if self.elites[i].fitness >= fitness => Insert::Rejected,
            Some(&i) => {
                self.elites[i] = Elite {
                    cell,
                    fitness,
                    descriptor: descriptor.to_vec(),
                    genome: genome.to_vec(),
                };
                Insert::Improved
            }
            None => {
                self.slot.insert(cell, self.elites.len());
                self.elites.push(Elite {
                    cell,
                    fitness,
                    descriptor: descriptor.to_vec(),
                    genome: genome.to_vec(),
                });
                Insert::New
            }
        }
    }

    /// The elites, in the order their cells were first filled.
    pub fn elites(&self) -> &[Elite] {
        &self.elites
    }

    /// The elite of `cell`, if it is filled.
    pub fn elite(&self, cell: usize) -> Option<&Elite> {
        self.slot.get(&cell).map(|&i| &self.elites[i])
    }

    /// The metrics, with the QD score counted from `offset`.
    pub fn stats(&self, offset: f64) -> QdStats {
        let n = self.elites.len();
        let sum: f64 = self.elites.iter().map(|e| e.fitness).sum();
        QdStats {
            elites: n,
            coverage: n as f64 / self.cells() as f64,
            qd_score: self.elites.iter().map(|e| e.fitness - offset).sum(),
            qd_offset: offset,
            max_fitness: self
                .elites
                .iter()
                .map(|e| e.fitness)
                .fold(f64::NEG_INFINITY, f64::max),
            mean_fitness: if n > 0 { sum / n as f64 } else { f64::NAN },
        }
    }

    /// Checks a deserialised archive and rebuilds its cell index.
    fn rebuilt(mut self) -> Result<GridArchive, String> {
        let fresh =
            GridArchive::new(self.bins.clone(), self.ranges.clone()).map_err(|e| e.to_string())?;
        self.slot.clear();
        for (i, e) in self.elites.iter().enumerate() {
            if e.descriptor.len() != fresh.dims() || fresh.cell_of(&e.descriptor) != e.cell {
                return Err(format!("elite {i} does not lie in its cell {}", e.cell));
            }
            if e.fitness.is_nan() {
                return Err(format!("elite {i} has a NaN fitness"));
            }
            if self.slot.insert(e.cell, i).is_some() {
                return Err(format!("cell {} holds two elites", e.cell));
            }
        }
        Ok(self)
    }
}

impl<'de> Deserialize<'de> for GridArchive {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            bins: Vec<usize>,
            ranges: Vec<[f64; 2]>,
            elites: Vec<Elite>,
        }
        let r = Raw::deserialize(d)?;
        GridArchive {
            bins: r.bins,
            ranges: r.ranges,
            elites: r.elites,
            slot: BTreeMap::new(),
        }
        .rebuilt()
        .map_err(serde::de::Error::custom)
    }
}

/// How new solutions are made from the elites.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind", deny_unknown_fields)]
pub enum Emitter {
    /// `x' = x_i + σ·N(0, I)`.
    Gaussian {
        /// σ.
        sigma: f64,
    },
    /// `x' = x_i + σ_iso·N(0, I) + σ_line·N(0, 1)·(x_j − x_i)`.
    IsoLine {
        /// σ_iso (pyribs's default 0.01).
        iso_sigma: f64,
        /// σ_line (pyribs's default 0.2).
        line_sigma: f64,
    },
}

impl Emitter {
    /// The spread of the noise around x0 while the archive is empty.
    fn start_sigma(&self) -> f64 {
        match *self {
            Emitter::Gaussian { sigma } => sigma,
            Emitter::IsoLine { iso_sigma, .. } => iso_sigma,
        }
    }
}

/// Options of [`MapElites`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapElitesConfig {
    /// Bins per descriptor dimension.
    pub bins: Vec<usize>,
    /// `[lo, hi]` of each descriptor dimension.
    pub ranges: Vec<[f64; 2]>,
    /// The variation operator.
    pub emitter: Emitter,
    /// Solutions per batch.
    pub batch: usize,
    /// Uniform random genomes in the bounds to start with (0: start from `x0` plus noise).
    pub initial: usize,
    /// The start point while the archive is empty (every gene).
    pub x0: f64,
    /// Per-gene bounds `[lo, hi]` every solution is clipped into (`None`: unbounded; then
    /// `initial` must be 0).
    pub bounds: Option<[f64; 2]>,
    /// The QD score's offset: counted from this fitness (a lower bound of the fitness, so the
    /// score only grows as cells fill).
    pub qd_offset: f64,
}

impl MapElitesConfig {
    fn validate(&self) -> Result<(), EvoError> {
        let bad = |field: &'static str, value: String, reason: &str| {
            Err(EvoError::InvalidConfig {
                field,
                value,
                reason: reason.into(),
            })
        };
        if self.batch == 0 {
            return bad("qd.batch", "0".into(), "must be at least 1");
        }
        let sigmas = match self.emitter {
            Emitter::Gaussian { sigma } => vec![sigma],
            Emitter::IsoLine {
                iso_sigma,
                line_sigma,
            } => vec![iso_sigma, line_sigma],
        };
        if let Some(s) = sigmas.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
            return bad(
                "qd.emitter",
                s.to_string(),
                "σ must be a finite number >= 0",
            );
        }
        match self.bounds {
            Some([lo, hi]) if !(lo.is_finite() && hi.is_finite() && lo < hi) => {
                return bad(
                    "qd.bounds",
                    format!("[{lo}, {hi}]"),
                    "must be finite lo < hi",
                );
            }
            None if self.initial > 0 => {
                return bad(
                    "qd.initial",
                    self.initial.to_string(),
                    "random initial genomes need bounds to draw from",
                );
            }
            _ => {}
        }
        if !self.x0.is_finite() || !self.qd_offset.is_finite() {
            return bad(
                "qd.x0",
                format!("{} (offset {})", self.x0, self.qd_offset),
                "x0 and the QD offset must be finite",
            );
        }
        Ok(())
    }
}

/// The whole serialisable state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    config: MapElitesConfig,
    genome_len: usize,
    seed: u64,
    rng: ChaCha8Rng,
    archive: GridArchive,
    /// Batches told.
    iterations: u64,
    evaluations: u64,
    /// The batch asked for and not yet told.
    pending: Option<Batch>,
}

/// MAP-Elites over a [`GridArchive`] (see the module docs). Needs a descriptor with every
/// evaluation: [`Optimizer::tell`] alone is refused, [`Optimizer::tell_evaluations`] inserts.
///
/// ```
/// use scope_evo::{Emitter, Evaluation, MapElites, MapElitesConfig, Optimizer};
///
/// // Descriptor: the genome itself; fitness: −|x|². 10 × 10 cells over [−1, 1]².
/// let cfg = MapElitesConfig {
///     bins: vec![10, 10],
///     ranges: vec![[-1.0, 1.0]; 2],
///     emitter: Emitter::IsoLine { iso_sigma: 0.1, line_sigma: 0.2 },
///     batch: 20,
///     initial: 0,
///     x0: 0.0,
///     bounds: Some([-1.0, 1.0]),
///     qd_offset: -2.0,
/// };
/// let mut me = MapElites::new(cfg, 2, 7)?;
/// for _ in 0..50 {
///     let batch = me.ask()?;
///     let evals: Vec<Evaluation> = batch
///         .genomes
///         .iter()
///         .map(|g| Evaluation {
///             fitness: -(g[0] * g[0] + g[1] * g[1]),
///             descriptor: Some(g.clone()),
///         })
///         .collect();
///     me.tell_evaluations(&evals)?;
/// }
/// let s = me.stats();
/// assert!(s.coverage > 0.5 && s.max_fitness <= 0.0, "{s:?}");
/// assert_eq!(me.evaluations(), 50 * 20);
/// # Ok::<(), scope_evo::EvoError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct MapElites {
    state: State,
}

impl MapElites {
    /// A new run for genomes of `genome_len` genes, every draw from `seed`.
    pub fn new(
        config: MapElitesConfig,
        genome_len: usize,
        seed: u64,
    ) -> Result<MapElites, EvoError> {
        config.validate()?;
        crate::es::check_genome_len(genome_len, 100_000_000, "a guard against typos")?;
        let archive = GridArchive::new(config.bins.clone(), config.ranges.clone())?;
        Ok(MapElites {
            state: State {
                config,
                genome_len,
                seed,
                rng: stream(seed, STREAM_EMIT),
                archive,
                iterations: 0,
                evaluations: 0,
                pending: None,
            },
        })
    }

    /// The archive.
    pub fn archive(&self) -> &GridArchive {
        &self.state.archive
    }

    /// The archive's metrics, with the configured QD offset.
    pub fn stats(&self) -> QdStats {
        self.state.archive.stats(self.state.config.qd_offset)
    }

    /// The options.
    pub fn config(&self) -> &MapElitesConfig {
        &self.state.config
    }

    /// The next batch: random initial genomes, x0 plus noise while the archive is empty, else
    /// variations of the elites.
    fn draw(&mut self) -> Batch {
        let s = &mut self.state;
        let (n, c) = (s.genome_len, &s.config);
        let mut genomes = Vec::with_capacity(c.batch);
        let normal = |rng: &mut ChaCha8Rng| -> f64 { rng.sample(StandardNormal) };
        for k in 0..c.batch {
            let g: Vec<f64> = match (c.bounds, s.archive.elites.len()) {
                (Some([lo, hi]), _) if s.evaluations + (k as u64) < c.initial as u64 => {
                    (0..n).map(|_| s.rng.random_range(lo..hi)).collect()
                }
                (_, 0) => {
                    let sd = c.emitter.start_sigma();
                    (0..n).map(|_| c.x0 + sd * normal(&mut s.rng)).collect()
                }
                (_, m) => {
                    let xi = &s.archive.elites[s.rng.random_range(0..m)].genome;
                    match c.emitter {
                        Emitter::Gaussian { sigma } => {
                            xi.iter().map(|x| x + sigma * normal(&mut s.rng)).collect()
                        }
                        Emitter::IsoLine {
                            iso_sigma,
                            line_sigma,
                        } => {
                            let xj = &s.archive.elites[s.rng.random_range(0..m)].genome;
                            let mut g: Vec<f64> = xi
                                .iter()
                                .map(|x| x + iso_sigma * normal(&mut s.rng))
                                .collect();
                            let t = line_sigma * normal(&mut s.rng);
                            for ((v, a), b) in g.iter_mut().zip(xi).zip(xj) {
                                *v += t * (b - a);
                            }
                            g
                        }
                    }
                }
            };
            genomes.push(match c.bounds {
                Some([lo, hi]) => g.into_iter().map(|v| v.clamp(lo, hi)).collect(),
                None => g,
            });
        }
        Batch {
            generation: s.iterations,
            genomes,
        }
    }
}

impl Optimizer for MapElites {
    fn ask(&mut self) -> Result<Batch, EvoError> {
        if self.state.pending.is_none() {
            let b = self.draw();
            self.state.pending = Some(b);
        }
        self.state.pending.clone().ok_or(EvoError::NotAsked)
    }

    /// Refused: an archive needs each evaluation's descriptor ([`Optimizer::tell_evaluations`]).
    fn tell(&mut self, fitness: &[f64]) -> Result<(), EvoError> {
        Err(EvoError::InvalidConfig {
            field: "tell",
            value: format!("{} fitness values without descriptors", fitness.len()),
            reason: "map-elites places each evaluation by its behaviour descriptor: use tell_evaluations".into(),
        })
    }

    fn tell_evaluations(&mut self, evals: &[Evaluation]) -> Result<(), EvoError> {
        let s = &mut self.state;
        let pending = s.pending.as_ref().ok_or(EvoError::NotAsked)?;
        if evals.len() != pending.genomes.len() {
            return Err(EvoError::FitnessCount {
                expected: pending.genomes.len(),
                got: evals.len(),
            });
        }
        let dims = s.archive.dims();
        for (index, e) in evals.iter().enumerate() {
            if e.fitness.is_nan() {
                return Err(EvoError::NanFitness { index });
            }
            match &e.descriptor {
                Some(d) if d.len() == dims && d.iter().all(|v| v.is_finite()) => {}
                other => {
                    return Err(EvoError::InvalidConfig {
                        field: "descriptor",
                        value: format!("{other:?} (batch entry {index})"),
                        reason: format!("each evaluation needs {dims} finite descriptor values"),
                    });
                }
            }
        }
        let pending = s.pending.take().ok_or(EvoError::NotAsked)?;
        for (g, e) in pending.genomes.iter().zip(evals) {
            if let Some(d) = &e.descriptor {
                s.archive.insert(g, e.fitness, d);
            }
        }
        s.iterations += 1;
        s.evaluations += evals.len() as u64;
        Ok(())
    }

    fn descriptor_dims(&self) -> usize {
        self.state.archive.dims()
    }

    fn generation(&self) -> u64 {
        self.state.iterations.saturating_sub(1)
    }

    fn evaluations(&self) -> u64 {
        self.state.evaluations
    }

    fn is_initialised(&self) -> bool {
        self.state.iterations > 0
    }

    fn genome_len(&self) -> usize {
        self.state.genome_len
    }

    fn name(&self) -> &'static str {
        "map-elites"
    }
}

impl Serialize for MapElites {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.state.serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for MapElites {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let state = State::deserialize(deserializer)?;
        let bad = |m: String| serde::de::Error::custom(format!("map-elites: {m}"));
        state.config.validate().map_err(|e| bad(e.to_string()))?;
        if !derives_from(&state.rng, state.seed, STREAM_EMIT) {
            return Err(bad(format!("rng does not derive from seed {}", state.seed)));
        }
        if state
            .archive
            .elites
            .iter()
            .any(|e| e.genome.len() != state.genome_len)
        {
            return Err(bad(format!(
                "an elite does not have {} genes",
                state.genome_len
            )));
        }
        if let Some(p) = &state.pending
            && (p.genomes.len() != state.config.batch
                || p.genomes.iter().any(|g| g.len() != state.genome_len))
        {
            return Err(bad("the pending batch does not fit the config".into()));
        }
        Ok(MapElites { state })
    }
}

/// The planar-arm repertoire (Vassiliades & Mouret 2018; pyribs's tutorial): `D = θ.len()`
/// links of length `1/D` with joint angles θ; the descriptor is the end effector
/// `(Σ_k L cos(Σ_{j≤k} θ_j), Σ_k L sin(Σ_{j≤k} θ_j))` in `[−1, 1]²` and the fitness
/// `−Var(θ)` (the population variance: all joints alike is best, 0).
pub fn planar_arm(theta: &[f64]) -> (f64, [f64; 2]) {
    let d = theta.len().max(1) as f64;
    let (mut a, mut x, mut y) = (0.0, 0.0, 0.0);
    for t in theta {
        a += t;
        x += a.cos() / d;
        y += a.sin() / d;
    }
    let mean = theta.iter().sum::<f64>() / d;
    let var = theta.iter().map(|t| (t - mean) * (t - mean)).sum::<f64>() / d;
    (-var, [x, y])
}

/// [`planar_arm`] of every genome, as the evaluations a MAP-Elites run is told.
pub fn planar_arm_batch(genomes: &[Vec<f64>]) -> Vec<Evaluation> {
    genomes
        .iter()
        .map(|g| {
            let (fitness, d) = planar_arm(g);
            Evaluation {
                fitness,
                descriptor: Some(d.to_vec()),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> GridArchive {
        GridArchive::new(vec![4, 3], vec![[0.0, 1.0], [-1.0, 2.0]]).unwrap()
    }

    #[test]
    fn cells_are_row_major_and_edges_clamp() {
        let g = grid();
        assert_eq!(g.cells(), 12);
        // Bin of x in [0, 1] by 4: ⌊4x⌋; of y in [−1, 2] by 3: ⌊y + 1⌋; cell = 3·bx + by.
        assert_eq!(g.cell_of(&[0.0, -1.0]), 0);
        assert_eq!(g.cell_of(&[0.26, 0.5]), 3 + 1);
        assert_eq!(g.cell_of(&[0.99, 1.99]), 3 * 3 + 2);
        // On the upper edge and beyond: the last bin; below the range: the first.
        assert_eq!(g.cell_of(&[1.0, 2.0]), 11);
        assert_eq!(g.cell_of(&[7.0, -9.0]), 9);
        assert_eq!(g.cell_of(&[-0.1, f64::NAN]), 0);
    }

    #[test]
    fn an_elite_is_replaced_only_by_a_strictly_better_one() {
        let mut g = grid();
        assert_eq!(g.insert(&[1.0], 0.5, &[0.1, 0.1]), Insert::New);
        assert_eq!(g.insert(&[2.0], 0.5, &[0.2, 0.2]), Insert::Rejected);
        assert_eq!(g.insert(&[3.0], 0.4, &[0.2, 0.2]), Insert::Rejected);
        assert_eq!(g.insert(&[4.0], 0.6, &[0.2, 0.2]), Insert::Improved);
        assert_eq!(g.insert(&[5.0], -1.0, &[0.9, 1.5]), Insert::New);
        let e = g.elite(g.cell_of(&[0.1, 0.1])).unwrap();
        assert_eq!((e.genome.clone(), e.fitness), (vec![4.0], 0.6));
        let s = g.stats(-2.0);
        assert_eq!(s.elites, 2);
        assert_eq!(s.coverage, 2.0 / 12.0);
        assert_eq!(s.qd_score, (0.6 + 2.0) + (-1.0 + 2.0));
        assert_eq!((s.max_fitness, s.mean_fitness), (0.6, (0.6 - 1.0) / 2.0));
    }

    #[test]
    fn bad_archives_are_one_line_errors_naming_the_field() {
        for (bins, ranges, want) in [
            (vec![], vec![], "qd.bins"),
            (vec![5, 0], vec![[0.0, 1.0]; 2], "0 bins"),
            (vec![5], vec![[1.0, 1.0]], "qd.ranges"),
            (
                vec![10_000, 10_000],
                vec![[0.0, 1.0]; 2],
                "more than 10000000 cells",
            ),
            (vec![usize::MAX, 4], vec![[0.0, 1.0]; 2], "more than"),
        ] {
            let msg = GridArchive::new(bins, ranges).unwrap_err().to_string();
            assert!(msg.contains(want) && !msg.contains('\n'), "{msg}");
        }
    }

    #[test]
    fn the_arm_matches_its_formula() {
        // Two links of 1/2 at 90° and then 0°: the end effector is (0, 1); Var = π²/16.
        let (f, d) = planar_arm(&[std::f64::consts::FRAC_PI_2, 0.0]);
        assert!((d[0]).abs() < 1e-15 && (d[1] - 1.0).abs() < 1e-15, "{d:?}");
        assert!((f + std::f64::consts::PI.powi(2) / 16.0).abs() < 1e-15);
        // All zeros: straight along x, the best fitness.
        assert_eq!(planar_arm(&[0.0; 5]), (0.0, [1.0, 0.0]));
    }

    fn arm_run(seed: u64, batches: usize, cut: Option<usize>) -> MapElites {
        let cfg = MapElitesConfig {
            bins: vec![20, 20],
            ranges: vec![[-1.0, 1.0]; 2],
            emitter: Emitter::IsoLine {
                iso_sigma: 0.1,
                line_sigma: 0.2,
            },
            batch: 30,
            initial: 0,
            x0: 0.0,
            bounds: Some([-std::f64::consts::PI, std::f64::consts::PI]),
            qd_offset: -std::f64::consts::PI.powi(2),
        };
        let mut me = MapElites::new(cfg, 6, seed).unwrap();
        for b in 0..batches {
            if Some(b) == cut {
                // Stop with a batch pending, serialise, restore, go on.
                me.ask().unwrap();
                let text = serde_json::to_string(&me).unwrap();
                me = serde_json::from_str(&text).unwrap();
            }
            let batch = me.ask().unwrap();
            me.tell_evaluations(&planar_arm_batch(&batch.genomes))
                .unwrap();
        }
        me
    }

    #[test]
    fn a_run_resumes_bit_identically_and_fills_the_map() {
        let whole = arm_run(3, 40, None);
        let resumed = arm_run(3, 40, Some(17));
        assert_eq!(
            serde_json::to_string(&whole).unwrap(),
            serde_json::to_string(&resumed).unwrap()
        );
        assert_ne!(arm_run(4, 40, None), whole);
        let s = whole.stats();
        assert!(s.coverage > 0.2, "{s:?}");
        assert_eq!(whole.evaluations(), 40 * 30);
        // Every elite lies in its cell and is the best of what was offered there.
        for e in whole.archive().elites() {
            assert_eq!(whole.archive().cell_of(&e.descriptor), e.cell);
            assert_eq!(planar_arm(&e.genome).0, e.fitness);
        }
    }

    #[test]
    fn tells_without_descriptors_or_with_bad_ones_are_refused_and_change_nothing() {
        let mut me = arm_run(1, 2, None);
        let before = serde_json::to_string(&me).unwrap();
        let b = me.ask().unwrap();
        assert!(me.tell(&vec![0.0; b.genomes.len()]).is_err());
        let short = vec![
            Evaluation {
                fitness: 0.0,
                descriptor: Some(vec![0.0]),
            };
            b.genomes.len()
        ];
        let msg = me.tell_evaluations(&short).unwrap_err().to_string();
        assert!(msg.contains("2 finite descriptor values"), "{msg}");
        assert_eq!(me.ask().unwrap(), b);
        let mut again: MapElites = serde_json::from_str(&before).unwrap();
        assert_eq!(again.ask().unwrap(), b);
        // A corrupt state is refused on load.
        let broken = before.replace("\"batch\":30", "\"batch\":0");
        assert!(serde_json::from_str::<MapElites>(&broken).is_err());
    }
}
