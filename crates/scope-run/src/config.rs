//! One TOML schema for a whole experiment: the run, the GA, the policy, the compression and the
//! simulation.
//!
//! Resolution order, each layer overriding the one before: the built-in defaults (the paper's
//! protocol, mirrored by `presets/paper.toml`) → a preset (`--preset NAME`) or a file
//! (`--config FILE`) → command-line flags. Every table has `deny_unknown_fields`, and
//! [`Config::validate`] names the field, its value and what is allowed.

use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

pub use scope_dct::{Order, Selection};
pub use scope_evo::{Algorithm, EsConfig, GaConfig};
pub use scope_sim::{SimConfig, TrialMode};

/// The presets compiled into the binary, so `--preset NAME` works from any directory.
pub const PRESETS: [(&str, &str); 4] = [
    ("paper", include_str!("../../../presets/paper.toml")),
    ("quick", include_str!("../../../presets/quick.toml")),
    (
        "physics-16ms",
        include_str!("../../../presets/physics-16ms.toml"),
    ),
    ("release", include_str!("../../../presets/release.toml")),
];

/// An invalid configuration: which field, which value, what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A field holds a value outside its allowed range.
    #[error("{field} = {value}: {allowed}")]
    Invalid {
        /// Dotted path of the field, e.g. `run.generations`.
        field: String,
        /// The offending value, as written.
        value: String,
        /// What would be accepted.
        allowed: String,
    },
    /// The TOML text could not be read as a config (syntax, unknown field, wrong type).
    #[error("{source_name}: {message}")]
    Parse {
        /// The file or preset the text came from.
        source_name: String,
        /// The parser's message, folded onto one line, with the line number when known.
        message: String,
    },
    /// A preset name that is not compiled in.
    #[error(
        "unknown preset `{0}`: allowed are paper, quick, physics-16ms, release (or pass a file with --config)"
    )]
    UnknownPreset(String),
    /// The config file could not be read.
    #[error("cannot read config {path}: {source}")]
    Io {
        /// The path given.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A lower crate rejected its part of the config.
    #[error("{0}")]
    Section(String),
}

/// Which inputs the policy sees and how it maps them to the gait: the input encoder
/// (`crate::inputs`) and the policy head (`crate::policy`) of a run. Genome lengths for the
/// Mantis at the default 6×9 size (54 features) in brackets; `docs/inputs.md` has the table.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The SCOPE method: the low-frequency 2D DCT-II block of the pose history, elementwise
    /// linear policy [108].
    #[default]
    Scope,
    /// The baseline: the raw pose history, vec(X), 2700 values [5400; 108 active with
    /// `first54`].
    Raw,
    /// The k1×k2×k3 block of the 3D DCT-II of the (leg × channel × time) tensor [108 for
    /// 6×3×3].
    Dct3,
    /// No inputs: the gait parameters are the genome (biases only) [54].
    OpenLoop,
    /// Seeded i.i.d. N(0, 1) values in place of the coefficients, same genome as SCOPE [108].
    NoiseInputs,
    /// A fixed Gaussian projection R·vec(X), R of k1·k2 × NM entries N(0, 1/NM), seeded per run
    /// [108].
    RandomProjection,
    /// The top k1·k2 principal directions of vec(X), fitted on the histories of the first batch,
    /// then frozen [108].
    Pca,
    /// The coarsest k1×k2 block of the orthonormal 2D Haar DWT of X [108].
    Haar,
    /// Koutník et al. 2010: the raw policy's weights and biases are the inverse 2D DCT of a
    /// k1×k2 block of genes each; reads every raw input [108].
    WeightDct,
    /// A small convolution over the k1×k2 DCT block (`crate::policy::conv`) [135].
    Conv,
}

impl Method {
    /// Every method, in the order reports list them.
    pub const ALL: [Method; 10] = [
        Method::Scope,
        Method::Raw,
        Method::Dct3,
        Method::OpenLoop,
        Method::NoiseInputs,
        Method::RandomProjection,
        Method::Pca,
        Method::Haar,
        Method::WeightDct,
        Method::Conv,
    ];

    /// The name used in configs, folders and reports.
    pub fn name(self) -> &'static str {
        match self {
            Method::Scope => "scope",
            Method::Raw => "raw",
            Method::Dct3 => "dct3",
            Method::OpenLoop => "open-loop",
            Method::NoiseInputs => "noise-inputs",
            Method::RandomProjection => "random-projection",
            Method::Pca => "pca",
            Method::Haar => "haar",
            Method::WeightDct => "weight-dct",
            Method::Conv => "conv",
        }
    }

    /// Parses a method name ([`Method::name`]).
    pub fn parse(s: &str) -> Result<Method, ConfigError> {
        let s = s.trim();
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| ConfigError::Invalid {
                field: "method".into(),
                value: s.into(),
                allowed: format!("allowed are {}", Method::ALL.map(Method::name).join(", ")),
            })
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How the raw baseline's 2700 policy outputs become the 54 gait parameters. The paper does not
/// say; these are the three plausible readings (reference sheet §3).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
#[serde(rename_all = "lowercase")]
pub enum RawReduction {
    /// The first 54 outputs, `y[0..54]`: what the authors' release reads (default, because it
    /// is the only reading we can check against released code). With row-major flattening those
    /// are the newest six frames of leg RP, so the other 5292 genes are inert.
    #[default]
    First54,
    /// gait[9·leg + j] = (1/F) Σ_f y[450·leg + 9·f + j]: the mean over the F frames of each
    /// (leg, column) entry.
    Mean,
    /// gait[9·leg + j] = Σ_f y[450·leg + 9·f + j]: the sum over the frames.
    Sum,
}

/// How the pose history X is laid out before an input encoder reads it.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    /// The paper's: row = leg, the newest frame's 3J values, then the next frame's, …
    /// (`X[leg, 3J·t + c]`).
    #[default]
    Interleaved,
    /// Row = leg, column `F·c + t` = channel c of the frame (the same channel order as a
    /// frame) at history position t (t = 0 newest), so that a DCT along a row runs along time
    /// within each channel.
    ChannelMajor,
}

/// The run itself: which method, which seed, how long, how often to checkpoint.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Which inputs the policy sees.
    pub method: Method,
    /// Seed of every random draw of the run (the GA's streams derive from it).
    pub seed: u64,
    /// Generations after the first batch (the initial population); each evaluates the
    /// optimiser's batch (two children for the SSGA, λ samples for an ES).
    pub generations: u64,
    /// An evaluation budget instead of `generations`: the run ends with the first generation
    /// at which it has done at least this many evaluations (so optimisers with different batch
    /// sizes compare at equal cost). `None`: `generations` decides.
    pub evaluations: Option<u64>,
    /// Write a checkpoint every this many generations (and on SIGINT / SIGTERM / SIGUSR1).
    pub checkpoint_every: u64,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            method: Method::Scope,
            seed: 1,
            generations: 5000,
            evaluations: None,
            checkpoint_every: 50,
        }
    }
}

/// The element-wise linear policy y = w ⊙ c + b.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct PolicyConfig {
    /// How the raw baseline's 2700 outputs become 54 gait parameters.
    pub raw_reduction: RawReduction,
}

/// The compression of the SCOPE method: which DCT coefficients the policy sees.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CompressionConfig {
    /// Rows (leg frequencies) of the kept block: at least 1; values above the robot's legs are
    /// clamped to them (6, the default, is all of the Mantis's rows and all 4 of the
    /// quadruped's).
    pub k1: usize,
    /// Columns (temporal frequencies) of the kept block, 1..=9·history_frames.
    pub k2: usize,
    /// Block (default), top-K by magnitude, or percentile sparsification.
    pub selection: Selection,
    /// Flattening of the kept block: `row` (the authors' release; default) or `col` (the
    /// paper's text).
    pub order: Order,
    /// The layout of X every encoder reads (`interleaved`, the paper's, or `channel-major`).
    pub layout: Layout,
    /// With a threshold in (0, 1]: the SCOPE block keeps every row (k1 = legs) and the smallest
    /// k2 whose retained energy ρ reaches it, chosen once at the run's first control cycle and
    /// recorded in the run folder (`inputs.json`), checkpoints and `best.json`; `k2` is then
    /// ignored. Genome: 2·legs·k2.
    pub energy: Option<f64>,
    /// The kept block of the 3D DCT (`method = "dct3"`): legs × channels × history frames (legs
    /// clamped to the robot's, as for `k1`).
    pub block3d: [usize; 3],
}

impl Default for CompressionConfig {
    fn default() -> Self {
        CompressionConfig {
            k1: 6,
            k2: 9,
            selection: Selection::default(),
            order: Order::default(),
            layout: Layout::default(),
            energy: None,
            block3d: [6, 3, 3],
        }
    }
}

/// Which optimiser evolves the genomes, and the evolution strategies' options (the SSGA's are
/// `[ga]`).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OptimizerConfig {
    /// `ssga` (the paper's steady-state GA, default), `cmaes`, `sep-cmaes` or `snes`.
    pub algorithm: Algorithm,
    /// The ESs' initial step size σ₀ (default 1/√3, the sd of the GA's U(−1, 1) genes).
    pub sigma0: f64,
    /// The ESs' samples per generation λ (default 4 + ⌊3 ln n⌋).
    pub popsize: Option<usize>,
    /// The ESs' initial mean, the same for every gene (default 0, the centre of U(−1, 1)).
    pub x0: f64,
}

impl Default for OptimizerConfig {
    fn default() -> Self {
        let es = EsConfig::default();
        OptimizerConfig {
            algorithm: Algorithm::Ssga,
            sigma0: es.sigma0,
            popsize: es.popsize,
            x0: es.x0,
        }
    }
}

impl OptimizerConfig {
    /// The evolution strategies' options.
    pub fn es(&self) -> EsConfig {
        EsConfig {
            sigma0: self.sigma0,
            popsize: self.popsize,
            x0: self.x0,
        }
    }
}

/// The behaviour descriptor a gait map is indexed by.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum QdDescriptor {
    /// Per leg, the fraction of control steps its foot touches the ground (Cully et al. 2015):
    /// one dimension per leg of the robot, each over [0, 1].
    #[default]
    DutyFactor,
}

/// The archive of a gait map.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum QdArchive {
    /// `bins` equal bins per descriptor dimension (`bins^dims` cells).
    #[default]
    Grid,
    /// A centroidal Voronoi tessellation (Vassiliades et al. 2018): `cells` centroids from seeded
    /// k-means on `samples` uniform samples of the descriptor space, computed when the run
    /// starts and stored with it (checkpoint and `archive.json`).
    Cvt,
}

/// MAP-Elites' variation operator.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum QdEmitter {
    /// `x' = x_i + σ_iso·N(0, I) + σ_line·N(0, 1)·(x_j − x_i)` (Vassiliades & Mouret 2018).
    #[default]
    IsoLine,
    /// `x' = x_i + σ·N(0, I)`.
    Gaussian,
}

/// `[qd]`: the gait map of `optimizer.algorithm = "map-elites"` (read only by it). The budget is
/// `run.evaluations` (whole batches) or `run.generations` batches after the first.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct QdConfig {
    /// What indexes the map: `duty-factor` (the only one).
    pub descriptor: QdDescriptor,
    /// Bins per descriptor dimension (default 5, as Cully et al.: 5⁶ = 15 625 cells on a
    /// hexapod).
    pub bins: usize,
    /// `grid` (default) or `cvt`.
    pub archive: QdArchive,
    /// A CVT's cells, its k-means centroids (read only by `archive = "cvt"`; default 1000).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cells: Option<usize>,
    /// The uniform samples a CVT's k-means clusters (read only by `archive = "cvt"`; default
    /// 20 000, at least `cells`). The k-means costs about `samples × cells × legs` flops per
    /// iteration: 1000 cells from 20 000 samples take a few seconds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// `iso-line` (default) or `gaussian`.
    pub emitter: QdEmitter,
    /// σ_iso of the iso+line emitter (default 0.02: Vassiliades & Mouret's 0.01 on genes in
    /// [0, 1], scaled to the genes' [−1, 1]).
    pub iso_sigma: f64,
    /// σ_line of the iso+line emitter (default 0.2).
    pub line_sigma: f64,
    /// σ of the Gaussian emitter (default 0.05).
    pub sigma: f64,
    /// Genomes per batch (default 100), each batch evaluated on all `--jobs` threads.
    pub batch: usize,
    /// Uniform random genomes in `bounds` to start with (default 100, the GA's population).
    pub initial: usize,
    /// Per-gene bounds every genome is clipped into (default [−1, 1], the GA's initial range).
    pub bounds: [f64; 2],
}

impl Default for QdConfig {
    fn default() -> Self {
        QdConfig {
            descriptor: QdDescriptor::DutyFactor,
            bins: 5,
            archive: QdArchive::Grid,
            cells: None,
            samples: None,
            emitter: QdEmitter::IsoLine,
            iso_sigma: 0.02,
            line_sigma: 0.2,
            sigma: 0.05,
            batch: 100,
            initial: 100,
            bounds: [-1.0, 1.0],
        }
    }
}

impl QdConfig {
    /// A CVT's default cells.
    pub const DEFAULT_CVT_CELLS: usize = 1000;
    /// A CVT's default k-means samples.
    pub const DEFAULT_CVT_SAMPLES: usize = 20_000;

    /// MAP-Elites' options for a robot of `legs` legs: `bins` bins over [0, 1] per leg (or a
    /// CVT of `cells` over [0, 1]^legs), x0 = 0, QD offset 0 (a distance is ≥ 0, so the QD score
    /// is the sum of the elites' distances).
    pub fn map_elites(&self, legs: usize) -> scope_evo::MapElitesConfig {
        let cvt = (self.archive == QdArchive::Cvt).then(|| scope_evo::CvtConfig {
            cells: self.cells.unwrap_or(Self::DEFAULT_CVT_CELLS),
            samples: self.samples.unwrap_or(Self::DEFAULT_CVT_SAMPLES),
        });
        scope_evo::MapElitesConfig {
            bins: if cvt.is_some() {
                Vec::new()
            } else {
                vec![self.bins; legs]
            },
            ranges: vec![[0.0, 1.0]; legs],
            emitter: match self.emitter {
                QdEmitter::IsoLine => scope_evo::Emitter::IsoLine {
                    iso_sigma: self.iso_sigma,
                    line_sigma: self.line_sigma,
                },
                QdEmitter::Gaussian => scope_evo::Emitter::Gaussian { sigma: self.sigma },
            },
            batch: self.batch,
            initial: self.initial,
            x0: 0.0,
            bounds: Some(self.bounds),
            qd_offset: 0.0,
            cvt,
        }
    }
}

/// A whole experiment.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Method, seed, length, checkpoints.
    pub run: RunConfig,
    /// The optimiser (the SSGA by default) and the evolution strategies' options.
    pub optimizer: OptimizerConfig,
    /// The steady-state GA.
    pub ga: GaConfig,
    /// The linear policy.
    pub policy: PolicyConfig,
    /// The DCT compression (SCOPE method only).
    pub compression: CompressionConfig,
    /// The simulated robot, control loop and trials.
    pub sim: SimConfig,
    /// The gait map of `optimizer.algorithm = "map-elites"` (absent otherwise, so every other
    /// config keeps its hash).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qd: Option<QdConfig>,
}

impl Config {
    /// Parses a TOML text; `source_name` names it in errors. Does not validate.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Config, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Parse {
            source_name: source_name.to_string(),
            message: one_line_toml_error(text, &e),
        })
    }

    /// A compiled-in preset by name (`paper`, `quick`).
    pub fn preset(name: &str) -> Result<Config, ConfigError> {
        let (_, text) = PRESETS
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| ConfigError::UnknownPreset(name.to_string()))?;
        Config::from_toml(text, &format!("preset {name}"))
    }

    /// Reads a config file.
    pub fn from_file(path: &Path) -> Result<Config, ConfigError> {
        let text = read_text(path)?;
        Config::from_toml(&text, &path.display().to_string())
    }

    /// The config of several layers, each overriding the ones before, over the built-in
    /// defaults: `(source name, TOML text)` pairs, e.g. a preset then `--config` files in order.
    ///
    /// Each layer is first parsed on its own, so an unknown field or a wrong type is reported
    /// with its file and line; then the tables are merged with [`merge_tables`] and the result
    /// is read as a config. Does not validate.
    pub fn from_layers(layers: &[(String, String)]) -> Result<Config, ConfigError> {
        let mut merged = toml::Table::new();
        for (name, text) in layers {
            Config::from_toml(text, name)?;
            let table: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse {
                source_name: name.clone(),
                message: one_line_toml_error(text, &e),
            })?;
            merge_tables(&mut merged, &table);
        }
        Config::from_table(merged, "the merged config")
    }

    /// Reads a config from a TOML table (a merge of layers); `source_name` names it in errors.
    pub fn from_table(table: toml::Table, source_name: &str) -> Result<Config, ConfigError> {
        toml::Value::Table(table.clone())
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Parse {
                source_name: source_name.to_string(),
                message: table_error_field(&table).unwrap_or_else(|| {
                    e.message().split_whitespace().collect::<Vec<_>>().join(" ")
                }),
            })
    }

    /// The config as a TOML table (for layering). An error rather than an empty table if it
    /// ever cannot be written as TOML: layering over an empty table would silently give the
    /// defaults.
    pub fn to_table(&self) -> Result<toml::Table, ConfigError> {
        toml::Table::try_from(self)
            .map_err(|e| ConfigError::Section(format!("the config as a TOML table: {e}")))
    }

    /// The resolved config as TOML (what `scope config show` prints and runs record).
    pub fn to_toml(&self) -> String {
        // Serialising plain data structs to TOML cannot fail; fall back to Debug rather than
        // panic if a future field type ever makes it.
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise config: {e}\n"))
    }

    /// `sha256:<hex>` of [`Config::to_toml`]: identifies a config across checkpoints and
    /// machines.
    pub fn hash(&self) -> String {
        let digest = Sha256::digest(self.to_toml().as_bytes());
        let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
        format!("sha256:{hex}")
    }

    /// Checks every field on its own; the first problem found is returned, naming field, value
    /// and the allowed range. Checks that need the robot (the block against the history, the
    /// genome against the GA) are [`crate::setup::RunSetup::resolve`]'s.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let invalid = |field: &str, value: String, allowed: &str| ConfigError::Invalid {
            field: field.into(),
            value,
            allowed: allowed.into(),
        };
        if self.run.generations == 0 {
            return Err(invalid("run.generations", "0".into(), "must be at least 1"));
        }
        if self.run.checkpoint_every == 0 {
            return Err(invalid(
                "run.checkpoint_every",
                "0".into(),
                "must be at least 1",
            ));
        }
        if let Some(0) = self.run.evaluations {
            return Err(invalid(
                "run.evaluations",
                "0".into(),
                "must be at least 1 (or absent: run.generations decides)",
            ));
        }
        self.ga
            .validate()
            .map_err(|e| ConfigError::Section(format!("{e}")))?;
        self.optimizer
            .es()
            .validate()
            .map_err(|e| ConfigError::Section(format!("{e}")))?;
        self.sim
            .validate()
            .map_err(|e| ConfigError::Section(format!("{e}")))?;
        self.validate_qd()?;
        if let Some(e) = self.compression.energy {
            if !(e > 0.0 && e <= 1.0) {
                return Err(invalid(
                    "compression.energy",
                    e.to_string(),
                    "must be in (0, 1] (the retained-energy ratio to reach)",
                ));
            }
            if self.run.method != Method::Scope {
                return Err(invalid(
                    "compression.energy",
                    e.to_string(),
                    &format!(
                        "chooses the SCOPE block; run.method = {} has none to choose (remove it or use method scope)",
                        self.run.method
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl Config {
    /// `optimizer.algorithm = "map-elites"` and `[qd]` go together, in reset mode, in a world
    /// whose trials repeat (every batch is evaluated in parallel from fresh simulators, so a
    /// random draw would be the same for every genome). The cell count is checked against the
    /// robot in [`crate::setup::RunSetup::resolve`].
    fn validate_qd(&self) -> Result<(), ConfigError> {
        let invalid = |field: &str, value: String, allowed: &str| ConfigError::Invalid {
            field: field.into(),
            value,
            allowed: allowed.into(),
        };
        let me = self.optimizer.algorithm == Algorithm::MapElites;
        match (&self.qd, me) {
            (None, false) => return Ok(()),
            (None, true) => {
                return Err(invalid(
                    "optimizer.algorithm",
                    "\"map-elites\"".into(),
                    "needs a [qd] table (its archive and emitter; `[qd]` alone takes the defaults)",
                ));
            }
            (Some(_), false) => {
                return Err(invalid(
                    "qd",
                    "a [qd] table".into(),
                    &format!(
                        "is read only by optimizer.algorithm = \"map-elites\" (this config's is {})",
                        self.optimizer.algorithm
                    ),
                ));
            }
            (Some(_), true) => {}
        }
        let Some(q) = &self.qd else { return Ok(()) };
        if q.archive == QdArchive::Grid {
            for (field, v) in [("qd.cells", q.cells), ("qd.samples", q.samples)] {
                if let Some(v) = v {
                    return Err(invalid(
                        field,
                        v.to_string(),
                        "is read only by qd.archive = \"cvt\" (this map is a grid: set qd.bins)",
                    ));
                }
            }
        }
        if q.bins == 0 {
            return Err(invalid("qd.bins", "0".into(), "must be at least 1"));
        }
        if q.batch == 0 {
            return Err(invalid("qd.batch", "0".into(), "must be at least 1"));
        }
        for (field, v) in [
            ("qd.iso_sigma", q.iso_sigma),
            ("qd.line_sigma", q.line_sigma),
            ("qd.sigma", q.sigma),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(
                    field,
                    v.to_string(),
                    "must be a finite number >= 0",
                ));
            }
        }
        let [lo, hi] = q.bounds;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(invalid(
                "qd.bounds",
                format!("[{lo}, {hi}]"),
                "must be finite [lo, hi] with lo < hi",
            ));
        }
        if self.sim.mode != scope_sim::TrialMode::Reset {
            return Err(invalid(
                "sim.mode",
                format!("{:?}", self.sim.mode).to_lowercase(),
                "must be \"reset\" for map-elites (every genome's trial starts from the keyframe, as Cully et al.'s do)",
            ));
        }
        if self.sim.is_random() {
            return Err(invalid(
                "sim",
                "sensor noise, a random push direction or sim.randomize".into(),
                "are not supported with map-elites yet: its batches are evaluated in parallel from freshly seeded simulators, so every genome would see the same draw",
            ));
        }
        Ok(())
    }
}

/// Reads a text file for a config layer.
pub fn read_text(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// The text of a compiled-in preset, as a layer `(source name, text)`.
pub fn preset_layer(name: &str) -> Result<(String, String), ConfigError> {
    PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(n, text)| (format!("preset {n}"), text.to_string()))
        .ok_or_else(|| ConfigError::UnknownPreset(name.to_string()))
}

/// Merges `over` into `base`: tables merge key by key, recursively; any other value (numbers,
/// strings, arrays) replaces the base's. A table that is the choice of a kind replaces the
/// base's table whole, so the fields of two kinds never mix: one with a `kind` key (a terrain,
/// `{ kind = "steps", … }`) or, below the top level, a `mode` key other than `sim`'s
/// (`compression.selection = { mode = "topk", k = 20 }`). `sim.mode` is the trial mode, a
/// plain field: an overlay `sim = { mode = "reset" }` keeps every other field of the base's
/// `sim` (its robot, physics, terrain).
pub fn merge_tables(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        let kind_choice = |o: &toml::Table| {
            o.contains_key("kind") || (o.contains_key("mode") && k.as_str() != "sim")
        };
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) if !kind_choice(o) => {
                merge_tables(b, o)
            }
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// Folds a TOML parse error onto one line: ``line L (`the line`): message``.
/// The error of reading `table` as a config, naming the field: serde's errors from a table
/// carry no place ("unknown variant `sideways`"), but the same table written as TOML and read
/// back gives the error a span, hence its table header and key (`sim.coxa_sign = "sideways":
/// unknown variant …`). None if the table reads (or cannot be written) as text.
fn table_error_field(table: &toml::Table) -> Option<String> {
    let text = toml::to_string(table).ok()?;
    let e = toml::from_str::<Config>(&text).err()?;
    let msg = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    let start = e.span()?.start.min(text.len());
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("").trim();
    let header = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(['[', ']']).to_string());
    if line.starts_with('[') {
        return Some(format!("[{}]: {msg}", line.trim_matches(['[', ']'])));
    }
    let (key, value) = line.split_once('=').map(|(k, v)| (k.trim(), v.trim()))?;
    let path = match header {
        Some(h) => format!("{h}.{key}"),
        None => key.to_string(),
    };
    Some(format!("{path} = {value}: {msg}"))
}

fn one_line_toml_error(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    match e.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let line = text[..start].matches('\n').count() + 1;
            // The line itself names the field, which serde's type errors do not.
            let src = text.lines().nth(line - 1).unwrap_or("").trim();
            format!("line {line} (`{src}`): {msg}")
        }
        None => msg,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trial_mode_overlay_keeps_the_rest_of_sim_and_kinds_replace_whole() {
        let mut base: toml::Table = toml::from_str(
            "[sim]\nmodel = \"quadruped\"\nservo_p = 12.0\n[sim.terrain]\nkind = \"rough\"\nheight_m = 0.02\n[compression.selection]\nmode = \"topk\"\nk = 20\n",
        )
        .unwrap();
        let over: toml::Table = toml::from_str(
            "[sim]\nmode = \"reset\"\n[sim.terrain]\nkind = \"flat\"\n[compression.selection]\nmode = \"block\"\n",
        )
        .unwrap();
        merge_tables(&mut base, &over);
        let sim = base["sim"].as_table().unwrap();
        assert_eq!(sim["model"].as_str(), Some("quadruped"));
        assert_eq!(sim["servo_p"].as_float(), Some(12.0));
        assert_eq!(sim["mode"].as_str(), Some("reset"));
        // A new kind brings none of the old kind's fields.
        assert!(!sim["terrain"].as_table().unwrap().contains_key("height_m"));
        let sel = base["compression"]["selection"].as_table().unwrap();
        assert!(!sel.contains_key("k"), "{sel:?}");
    }

    #[test]
    fn a_bad_value_in_a_table_names_its_field() {
        let base = Config::default().to_table().unwrap();
        for (over, want) in [
            (
                "[sim]\ncoxa_sign = \"sideways\"\n",
                "sim.coxa_sign = \"sideways\": unknown variant `sideways`",
            ),
            ("[run]\nseed = -1\n", "run.seed = -1: invalid value"),
            (
                "[sim.push]\nforce_n = \"big\"\n",
                "sim.push.force_n = \"big\": invalid type",
            ),
        ] {
            let mut t = base.clone();
            merge_tables(&mut t, &toml::from_str(over).unwrap());
            let e = Config::from_table(t, "overrides").unwrap_err().to_string();
            assert!(e.contains(want), "{over}: {e}");
        }
        // A good table still reads, to the same config.
        assert_eq!(
            Config::from_table(base, "defaults").unwrap(),
            Config::default()
        );
    }

    #[test]
    fn paper_preset_equals_the_defaults() {
        // presets/paper.toml mirrors the defaults: one place of truth, checked.
        assert_eq!(Config::preset("paper").unwrap(), Config::default());
    }

    #[test]
    fn the_release_preset_is_the_paper_with_the_releases_three_conventions() {
        let mut want = Config::default();
        want.sim.coxa_sign = scope_sim::CoxaSign::Release;
        want.sim.history_layout = scope_sim::HistoryLayout::Release;
        want.sim.window = scope_sim::Window::Handover;
        assert_eq!(Config::preset("release").unwrap(), want);
        // Defaults are not written, so every existing config keeps its text and hash.
        let text = Config::default().to_toml();
        for f in ["coxa_sign", "history_layout", "window"] {
            assert!(!text.contains(f), "{f} in the default config's TOML");
        }
        let rel = Config::preset("release").unwrap();
        assert_ne!(rel.hash(), Config::default().hash());
        assert_eq!(Config::from_toml(&rel.to_toml(), "r").unwrap(), rel);
    }

    #[test]
    fn a_bad_convention_value_is_one_line_naming_the_field_and_the_choices() {
        for (field, good) in [
            ("coxa_sign", "mirrored, release"),
            ("history_layout", "fifty, release"),
            ("window", "trial, handover"),
        ] {
            let text = format!("[sim]\n{field} = \"sideways\"\n");
            let msg = Config::from_toml(&text, "x.toml").unwrap_err().to_string();
            let (a, b) = good.split_once(", ").unwrap();
            assert!(
                msg.contains(field)
                    && msg.contains("sideways")
                    && msg.contains(a)
                    && msg.contains(b),
                "{msg}"
            );
            assert!(!msg.contains('\n'), "{msg}");
        }
        let mut c = Config::preset("release").unwrap();
        c.sim.mode = TrialMode::Reset;
        let msg = c.validate().unwrap_err().to_string();
        assert!(
            msg.contains("sim.window") && msg.contains("continuous"),
            "{msg}"
        );
    }

    #[test]
    fn presets_validate() {
        for (name, _) in PRESETS {
            Config::preset(name).unwrap().validate().unwrap();
        }
    }

    #[test]
    fn resolved_config_round_trips_through_toml() {
        let c = Config::preset("quick").unwrap();
        let back = Config::from_toml(&c.to_toml(), "round trip").unwrap();
        assert_eq!(back, c);
        assert_eq!(back.hash(), c.hash());
    }

    #[test]
    fn hash_changes_with_any_field() {
        let a = Config::default();
        let mut b = a.clone();
        b.ga.mutation_rate = 0.004;
        assert_ne!(a.hash(), b.hash());
    }

    #[test]
    fn unknown_field_is_named_with_its_line() {
        let err = Config::from_toml("[ga]\npopulation = 10\nfoo = 1\n", "x.toml").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("x.toml: line 3"), "{msg}");
        assert!(msg.contains("foo"), "{msg}");
        assert!(!msg.contains('\n'), "{msg}");
    }

    #[test]
    fn bad_values_name_field_value_and_range() {
        use crate::setup::RunSetup;
        let genes = |c: &Config| RunSetup::resolve(c).map(|s| s.size.genes);
        let mut c = Config::default();
        c.compression.k1 = 0;
        let msg = genes(&c).unwrap_err().to_string();
        assert!(msg.contains("compression.k1 = 0"), "{msg}");
        // Above the legs, k1 is clamped: 7 rows of a 6-legged robot are its 6.
        c.compression.k1 = 7;
        assert_eq!(genes(&c).unwrap(), genes(&Config::default()).unwrap());

        let mut c = Config::default();
        c.run.generations = 0;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("run.generations")
        );

        let mut c = Config::default();
        c.ga.tournament = c.ga.population + 1;
        let msg = c.validate().unwrap_err().to_string();
        assert!(msg.contains("tournament"), "{msg}");
    }

    #[test]
    fn layers_override_in_order_and_kinds_replace_whole() {
        let quick = preset_layer("quick").unwrap();
        let a = (
            "a.toml".to_string(),
            "[run]\ngenerations = 7\n[compression]\nk2 = 3\n[compression.selection]\nmode = \"percentile\"\nq = 50\n".to_string(),
        );
        let b = (
            "b.toml".to_string(),
            "[compression.selection]\nmode = \"topk\"\nk = 5\n[ga]\npopulation = 20\n".to_string(),
        );
        let c = Config::from_layers(&[quick, a, b]).unwrap();
        // Later layers win field by field; untouched fields keep the earlier layers' values.
        assert_eq!(c.run.generations, 7);
        assert_eq!(c.run.checkpoint_every, 50);
        assert_eq!(c.compression.k2, 3);
        assert_eq!(c.ga.population, 20);
        assert_eq!(c.ga.tournament, 5);
        // The selection kind was replaced, not mixed with the percentile's q.
        assert_eq!(
            c.compression.selection,
            Selection::TopK { k: 5, freeze: true }
        );
        // A bad layer is named with its line.
        let bad = (
            "bad.toml".to_string(),
            "[run]\ngenrations = 3\n".to_string(),
        );
        let msg = Config::from_layers(&[bad]).unwrap_err().to_string();
        assert!(msg.contains("bad.toml: line 2"), "{msg}");
    }

    #[test]
    fn unknown_preset_lists_the_allowed_ones() {
        let msg = Config::preset("nope").unwrap_err().to_string();
        assert!(msg.contains("paper") && msg.contains("quick"), "{msg}");
    }
}
