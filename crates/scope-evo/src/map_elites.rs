//! [`MapElites`]: quality diversity with a grid or CVT archive (Mouret & Clune 2015;
//! Vassiliades, Chatzilygeroudis & Mouret 2018), behind the same
//! ask/tell [`Optimizer`] surface, the behaviour descriptors carried by
//! [`Optimizer::tell_evaluations`].
//!
//! - **Archive** ([`Archive`]), a grid: any number of descriptor dimensions, each cut into `bins`
//!   equal intervals over `[lo, hi]`; a descriptor value `d` falls in bin
//!   `clamp(⌊(d − lo) / (hi − lo) · bins⌋, 0, bins − 1)` (pyribs's `GridArchive`: values outside
//!   the range go to the edge bins), and the cell index is row-major over the dimensions. A
//!   cell keeps one elite; a newcomer replaces it only when **strictly** better. Or a CVT:
//!   `k` centroids from seeded k-means on uniform samples of the descriptor space
//!   ([`cvt_centroids`]), a descriptor in the cell of its nearest centroid.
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

/// Cells over the descriptor space, one elite per cell: a grid, or a centroidal Voronoi
/// tessellation (CVT).
///
/// - **Grid** (`centroids` empty): `bins[k]` equal bins per dimension, the cell index row-major.
/// - **CVT** (`bins` empty): `k` centroids `c_1 … c_k`; a descriptor `d` belongs to the cell of
///   its nearest centroid, `argmin_i |d − c_i|²` (the lowest index on a tie), in descriptor
///   units. [`cvt_centroids`] computes the centroids; they are part of the archive's state, so
///   a checkpoint and `archive.json` carry them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Archive {
    bins: Vec<usize>,
    ranges: Vec<[f64; 2]>,
    /// The CVT's centroids (empty for a grid).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    centroids: Vec<Vec<f64>>,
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

fn bad_config(field: &'static str, value: String, reason: &str) -> EvoError {
    EvoError::InvalidConfig {
        field,
        value,
        reason: reason.into(),
    }
}

/// Checks descriptor ranges: at least one, each finite `lo < hi`.
fn check_ranges(ranges: &[[f64; 2]]) -> Result<(), EvoError> {
    if ranges.is_empty() {
        return Err(bad_config(
            "qd.ranges",
            "[]".into(),
            "give one [lo, hi] per descriptor dimension (at least one)",
        ));
    }
    if let Some(r) = ranges
        .iter()
        .find(|[lo, hi]| !(lo.is_finite() && hi.is_finite() && lo < hi))
    {
        return Err(bad_config(
            "qd.ranges",
            format!("{r:?}"),
            "each range must be [lo, hi] with finite lo < hi",
        ));
    }
    Ok(())
}

/// Checks a grid's shape without building it: one bin count (≥ 1) per range, at most
/// [`MAX_CELLS`] cells.
fn check_grid(bins: &[usize], ranges: &[[f64; 2]]) -> Result<(), EvoError> {
    if bins.is_empty() || bins.len() != ranges.len() {
        return Err(bad_config(
            "qd.bins",
            format!("{} dimensions for {} ranges", bins.len(), ranges.len()),
            "give one bin count per descriptor dimension (at least one)",
        ));
    }
    if let Some(k) = bins.iter().position(|&b| b == 0) {
        return Err(bad_config(
            "qd.bins",
            format!("{bins:?}"),
            &format!("dimension {k} has 0 bins; each needs at least 1"),
        ));
    }
    check_ranges(ranges)?;
    let cells = bins
        .iter()
        .try_fold(1usize, |acc, &b| acc.checked_mul(b))
        .filter(|&c| c <= MAX_CELLS);
    if cells.is_none() {
        return Err(bad_config(
            "qd.bins",
            format!("{bins:?}"),
            &format!("the grid would have more than {MAX_CELLS} cells"),
        ));
    }
    Ok(())
}

impl Archive {
    /// An empty grid of `bins[k]` bins over `ranges[k] = [lo, hi]` for each descriptor
    /// dimension k. Errors: no dimension, a zero bin count, an empty or non-finite range, more
    /// than [`MAX_CELLS`] cells.
    pub fn grid(bins: Vec<usize>, ranges: Vec<[f64; 2]>) -> Result<Archive, EvoError> {
        check_grid(&bins, &ranges)?;
        Ok(Archive {
            bins,
            ranges,
            centroids: Vec::new(),
            elites: Vec::new(),
            slot: BTreeMap::new(),
        })
    }

    /// An empty CVT archive with the given centroids (each of `ranges.len()` finite values), e.g.
    /// from [`cvt_centroids`] or read from a file. Errors: no centroid, more than
    /// [`MAX_CELLS`], a centroid of the wrong length or with a non-finite value.
    pub fn cvt(centroids: Vec<Vec<f64>>, ranges: Vec<[f64; 2]>) -> Result<Archive, EvoError> {
        check_ranges(&ranges)?;
        if centroids.is_empty() || centroids.len() > MAX_CELLS {
            return Err(bad_config(
                "qd.cells",
                centroids.len().to_string(),
                &format!("a CVT archive needs 1 to {MAX_CELLS} centroids"),
            ));
        }
        if let Some(i) = centroids
            .iter()
            .position(|c| c.len() != ranges.len() || !c.iter().all(|v| v.is_finite()))
        {
            return Err(bad_config(
                "qd.centroids",
                format!("centroid {i} = {:?}", centroids[i]),
                &format!("each centroid needs {} finite values", ranges.len()),
            ));
        }
        Ok(Archive {
            bins: Vec::new(),
            ranges,
            centroids,
            elites: Vec::new(),
            slot: BTreeMap::new(),
        })
    }

    /// Descriptor dimensions.
    pub fn dims(&self) -> usize {
        self.ranges.len()
    }

    /// Cells: the product of the bins, or the number of centroids.
    pub fn cells(&self) -> usize {
        if self.is_cvt() {
            self.centroids.len()
        } else {
            self.bins.iter().product()
        }
    }

    /// Whether this is a CVT archive (else a grid).
    pub fn is_cvt(&self) -> bool {
        !self.centroids.is_empty()
    }

    /// A grid's bins per dimension (empty for a CVT).
    pub fn bins(&self) -> &[usize] {
        &self.bins
    }

    /// `[lo, hi]` per descriptor dimension.
    pub fn ranges(&self) -> &[[f64; 2]] {
        &self.ranges
    }

    /// A CVT's centroids, cell i at position i (empty for a grid).
    pub fn centroids(&self) -> &[Vec<f64>] {
        &self.centroids
    }

    /// The cell of descriptor `d` (its length must be [`Archive::dims`]).
    pub fn cell_of(&self, d: &[f64]) -> usize {
        if self.is_cvt() {
            return nearest(&self.centroids, d);
        }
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
    fn rebuilt(mut self) -> Result<Archive, String> {
        let fresh = if self.centroids.is_empty() {
            Archive::grid(self.bins.clone(), self.ranges.clone())
        } else {
            Archive::cvt(self.centroids.clone(), self.ranges.clone())
        }
        .map_err(|e| e.to_string())?;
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

impl<'de> Deserialize<'de> for Archive {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            bins: Vec<usize>,
            ranges: Vec<[f64; 2]>,
            #[serde(default)]
            centroids: Vec<Vec<f64>>,
            elites: Vec<Elite>,
        }
        let r = Raw::deserialize(d)?;
        Archive {
            bins: r.bins,
            ranges: r.ranges,
            centroids: r.centroids,
            elites: r.elites,
            slot: BTreeMap::new(),
        }
        .rebuilt()
        .map_err(serde::de::Error::custom)
    }
}

/// The index of the point of `points` nearest to `d` (squared Euclidean distance; the lowest
/// index on a tie).
fn nearest(points: &[Vec<f64>], d: &[f64]) -> usize {
    let mut best = (0, f64::INFINITY);
    for (i, c) in points.iter().enumerate() {
        let dist: f64 = c.iter().zip(d).map(|(a, b)| (a - b) * (a - b)).sum();
        if dist < best.1 {
            best = (i, dist);
        }
    }
    best.0
}

/// The most uniform samples a CVT's k-means may draw (10⁷).
pub const MAX_CVT_SAMPLES: usize = 10_000_000;

/// The CVT archive's cells (Vassiliades, Chatzilygeroudis & Mouret 2018).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CvtConfig {
    /// Centroids k (the archive's cells).
    pub cells: usize,
    /// Uniform samples of the descriptor space that k-means clusters (≥ k).
    pub samples: usize,
}

impl CvtConfig {
    /// Checks `1 ≤ cells ≤ samples ≤` [`MAX_CVT_SAMPLES`] and `cells ≤` [`MAX_CELLS`].
    pub fn validate(&self) -> Result<(), EvoError> {
        if self.cells == 0 || self.cells > MAX_CELLS {
            return Err(bad_config(
                "qd.cells",
                self.cells.to_string(),
                &format!("a CVT archive needs 1 to {MAX_CELLS} cells"),
            ));
        }
        if self.samples < self.cells || self.samples > MAX_CVT_SAMPLES {
            return Err(bad_config(
                "qd.samples",
                self.samples.to_string(),
                &format!(
                    "k-means needs at least as many samples as cells ({}) and at most {MAX_CVT_SAMPLES}",
                    self.cells
                ),
            ));
        }
        Ok(())
    }
}

/// ChaCha stream of a CVT's uniform samples and its k-means seed.
const STREAM_CVT: u64 = 2;

/// A CVT's centroids: `cvt.samples` points drawn uniformly in `ranges` from the seeded stream,
/// clustered by Lloyd's k-means into `cvt.cells` centroids (linfa-clustering; random initial
/// centroids among the samples, one run, at most 300 iterations, tolerance 10⁻⁴ on the
/// centroids' movement). The result depends only on (`cvt`, `ranges`, `seed`), not on the
/// number of threads: the assignment step runs in parallel, but each sample's nearest centroid
/// is computed alone and the centroid update is sequential.
///
/// Cost: about `samples · cells · dims` flops per iteration (1000 cells from 20 000 6-D samples:
/// a few seconds).
pub fn cvt_centroids(
    cvt: &CvtConfig,
    ranges: &[[f64; 2]],
    seed: u64,
) -> Result<Vec<Vec<f64>>, EvoError> {
    use linfa::prelude::*;
    use rand_xoshiro::rand_core::SeedableRng as _;
    cvt.validate()?;
    check_ranges(ranges)?;
    let mut rng = stream(seed, STREAM_CVT);
    let d = ranges.len();
    let mut flat = Vec::with_capacity(cvt.samples * d);
    for _ in 0..cvt.samples {
        for &[lo, hi] in ranges {
            flat.push(rng.random_range(lo..hi));
        }
    }
    let x = ndarray::Array2::from_shape_vec((cvt.samples, d), flat)
        .map_err(|e| EvoError::NumericalBreakdown(format!("cvt: {e}")))?;
    let km_rng = rand_xoshiro::Xoshiro256Plus::seed_from_u64(rng.random::<u64>());
    let model = linfa_clustering::KMeans::params_with_rng(cvt.cells, km_rng)
        .n_runs(1)
        .init_method(linfa_clustering::KMeansInit::Random)
        .max_n_iterations(300)
        .tolerance(1e-4)
        .fit(&linfa::DatasetBase::from(x))
        .map_err(|e| EvoError::NumericalBreakdown(format!("cvt: k-means failed: {e}")))?;
    Ok(model
        .centroids()
        .rows()
        .into_iter()
        .map(|r| r.to_vec())
        .collect())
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
    /// Bins per descriptor dimension of a grid (empty for a CVT).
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
    /// A CVT archive instead of the grid (`bins` then empty); its centroids are computed once,
    /// from the run's seed, when the run starts ([`cvt_centroids`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cvt: Option<CvtConfig>,
}

impl MapElitesConfig {
    /// Checks every option without building the archive (a CVT's k-means is not run).
    pub fn validate(&self) -> Result<(), EvoError> {
        match &self.cvt {
            Some(cvt) => {
                if !self.bins.is_empty() {
                    return Err(bad_config(
                        "qd.bins",
                        format!("{:?}", self.bins),
                        "a CVT archive has no bins (leave them empty)",
                    ));
                }
                cvt.validate()?;
                check_ranges(&self.ranges)?;
            }
            None => check_grid(&self.bins, &self.ranges)?,
        }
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
    archive: Archive,
    /// Batches told.
    iterations: u64,
    evaluations: u64,
    /// The batch asked for and not yet told.
    pending: Option<Batch>,
}

/// MAP-Elites over an [`Archive`] (see the module docs). Needs a descriptor with every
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
///     cvt: None,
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
        let archive = match &config.cvt {
            Some(cvt) => Archive::cvt(
                cvt_centroids(cvt, &config.ranges, seed)?,
                config.ranges.clone(),
            )?,
            None => Archive::grid(config.bins.clone(), config.ranges.clone())?,
        };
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
    pub fn archive(&self) -> &Archive {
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
        let (a, c) = (&state.archive, &state.config);
        let cells_fit = match &c.cvt {
            Some(cvt) => a.centroids.len() == cvt.cells,
            None => a.centroids.is_empty(),
        };
        if a.bins != c.bins || a.ranges != c.ranges || !cells_fit {
            return Err(bad("the archive's cells do not fit the config".into()));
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

    fn grid() -> Archive {
        Archive::grid(vec![4, 3], vec![[0.0, 1.0], [-1.0, 2.0]]).unwrap()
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
            let msg = Archive::grid(bins, ranges).unwrap_err().to_string();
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
        arm_run_in(None, seed, batches, cut)
    }

    /// The arm on a 20 × 20 grid, or on a CVT of the given cells.
    fn arm_run_in(
        cvt: Option<CvtConfig>,
        seed: u64,
        batches: usize,
        cut: Option<usize>,
    ) -> MapElites {
        let cfg = MapElitesConfig {
            bins: if cvt.is_some() { vec![] } else { vec![20, 20] },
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
            cvt,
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

    /// The samples `cvt_centroids` clusters, drawn again from the same stream.
    fn cvt_samples(cvt: &CvtConfig, ranges: &[[f64; 2]], seed: u64) -> Vec<Vec<f64>> {
        let mut rng = stream(seed, STREAM_CVT);
        (0..cvt.samples)
            .map(|_| {
                ranges
                    .iter()
                    .map(|&[lo, hi]| rng.random_range(lo..hi))
                    .collect()
            })
            .collect()
    }

    #[test]
    fn cvt_centroids_are_a_lloyd_fixed_point_inside_the_ranges() {
        let cvt = CvtConfig {
            cells: 40,
            samples: 4000,
        };
        let ranges = [[0.0, 1.0], [-1.0, 2.0]];
        let c = cvt_centroids(&cvt, &ranges, 5).unwrap();
        assert_eq!(c.len(), 40);
        let x = cvt_samples(&cvt, &ranges, 5);
        // Lloyd's fixed point, checked naively: every centroid is (within the stop tolerance)
        // the mean of the samples nearest to it, and none is empty.
        let mut sum = vec![[0.0; 2]; 40];
        let mut n = [0usize; 40];
        for p in &x {
            let i = nearest(&c, p);
            sum[i][0] += p[0];
            sum[i][1] += p[1];
            n[i] += 1;
        }
        for i in 0..40 {
            assert!(n[i] > 0, "centroid {i} owns no sample");
            for k in 0..2 {
                let mean = sum[i][k] / n[i] as f64;
                assert!(
                    (mean - c[i][k]).abs() < 1e-3,
                    "centroid {i}: {mean} vs {:?}",
                    c[i]
                );
                assert!(c[i][k] > ranges[k][0] && c[i][k] < ranges[k][1]);
            }
        }
        // A CVT of uniform samples spreads its cells evenly: no cell owns more than 3× or less
        // than a third of its fair share (random centres would: their shares are exponential).
        let fair = 4000.0 / 40.0;
        assert!(
            n.iter()
                .all(|&k| (k as f64) < 3.0 * fair && (k as f64) > fair / 3.0),
            "{n:?}"
        );
        // Seeded: the same seed gives the same centroids, another seed others.
        assert_eq!(cvt_centroids(&cvt, &ranges, 5).unwrap(), c);
        assert_ne!(cvt_centroids(&cvt, &ranges, 6).unwrap(), c);
    }

    #[test]
    fn cvt_centroids_do_not_depend_on_the_number_of_threads() {
        let cvt = CvtConfig {
            cells: 100,
            samples: 5000,
        };
        let ranges = vec![[0.0, 1.0]; 6];
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| cvt_centroids(&cvt, &ranges, 11).unwrap())
        };
        assert_eq!(on(1), on(2));
    }

    #[test]
    fn a_cvt_run_resumes_bit_identically_and_its_elites_lie_in_their_cells() {
        let cvt = Some(CvtConfig {
            cells: 50,
            samples: 2000,
        });
        let whole = arm_run_in(cvt, 3, 30, None);
        let resumed = arm_run_in(cvt, 3, 30, Some(11));
        assert_eq!(
            serde_json::to_string(&whole).unwrap(),
            serde_json::to_string(&resumed).unwrap()
        );
        let a = whole.archive();
        assert!(a.is_cvt() && a.cells() == 50 && a.bins().is_empty());
        for (i, c) in a.centroids().iter().enumerate() {
            assert_eq!(a.cell_of(c), i, "a centroid lies in its own cell");
        }
        for e in a.elites() {
            // The cell is the nearest centroid, by a naive scan.
            let d2 =
                |c: &Vec<f64>| (c[0] - e.descriptor[0]).powi(2) + (c[1] - e.descriptor[1]).powi(2);
            let best = a.centroids().iter().map(d2).fold(f64::INFINITY, f64::min);
            assert_eq!(d2(&a.centroids()[e.cell]), best);
            assert_eq!(planar_arm(&e.genome).0, e.fitness);
        }
        let s = whole.stats();
        assert!(s.coverage > 0.3 && s.coverage <= 1.0, "{s:?}");
        // A checkpoint whose centroids were edited away is refused.
        let text = serde_json::to_string(&whole).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let mut v2 = v.clone();
        v2["archive"]["centroids"].as_array_mut().unwrap().pop();
        assert!(serde_json::from_value::<MapElites>(v2).is_err());
    }

    #[test]
    fn bad_cvt_options_are_one_line_errors_naming_the_field() {
        let base = MapElitesConfig {
            bins: vec![],
            ranges: vec![[0.0, 1.0]; 2],
            emitter: Emitter::Gaussian { sigma: 0.1 },
            batch: 10,
            initial: 0,
            x0: 0.0,
            bounds: None,
            qd_offset: 0.0,
            cvt: Some(CvtConfig {
                cells: 10,
                samples: 100,
            }),
        };
        let cases: Vec<(&str, MapElitesConfig)> = vec![
            (
                "qd.bins",
                MapElitesConfig {
                    bins: vec![3, 3],
                    ..base.clone()
                },
            ),
            (
                "qd.cells",
                MapElitesConfig {
                    cvt: Some(CvtConfig {
                        cells: 0,
                        samples: 100,
                    }),
                    ..base.clone()
                },
            ),
            (
                "qd.samples",
                MapElitesConfig {
                    cvt: Some(CvtConfig {
                        cells: 10,
                        samples: 9,
                    }),
                    ..base.clone()
                },
            ),
            (
                "qd.ranges",
                MapElitesConfig {
                    ranges: vec![],
                    ..base.clone()
                },
            ),
        ];
        for (field, cfg) in cases {
            let msg = MapElites::new(cfg, 3, 1).unwrap_err().to_string();
            assert!(
                msg.starts_with(field) && !msg.contains('\n'),
                "{field}: {msg}"
            );
        }
        assert!(MapElites::new(base, 3, 1).is_ok());
    }
}
