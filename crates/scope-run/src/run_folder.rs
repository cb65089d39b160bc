//! The run folder: its file names, the records a run writes there (`summary.json`,
//! `best.json`, `progress.json`, `checkpoint.json`, `inputs.json`) and `evaluations.csv`, all
//! written atomically or truncated back to a checkpoint, so a reader never sees a half-written
//! record (docs/design.md, "The run folder"). Readers (the report, `scope status`, export) take
//! the names from [`files`].

use std::fs::{self, File, OpenOptions};
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use scope_evo::AnyOptimizer;
use scope_sim::SimSnapshot;
use serde::{Deserialize, Serialize};

use crate::config::{Config, Method};
use crate::error::{EvolveError, io_err};
use crate::eval::Eval;
use crate::inputs::EncoderState;
use crate::io::{host_name, json_bytes, now_unix, write_atomic};
use crate::policy::Policy;
use crate::setup::Choices;

/// File names inside a run folder.
pub mod files {
    /// The resolved config of the run.
    pub const CONFIG: &str = "config.toml";
    /// One row per evaluation.
    pub const EVALUATIONS: &str = "evaluations.csv";
    /// Final numbers of a finished run.
    pub const SUMMARY: &str = "summary.json";
    /// The best genome found, with what it needs to replay.
    pub const BEST: &str = "best.json";
    /// The best genome of the run's final batch (the SSGA's last two children, an ES's last
    /// λ samples), in the format of `best.json`.
    pub const FINAL: &str = "final.json";
    /// State of the run, updated at every checkpoint (read by `scope status`).
    pub const PROGRESS: &str = "progress.json";
    /// GA + simulator state for `--resume`.
    pub const CHECKPOINT: &str = "checkpoint.json";
    /// What the run chose at its start (e.g. the energy-chosen k2), when it chose anything.
    pub const INPUTS: &str = "inputs.json";
    /// A gait map's metrics after every batch (MAP-Elites runs).
    pub const QD: &str = "qd.csv";
    /// A gait map's final archive: every elite's cell, descriptor, fitness and genome.
    pub const ARCHIVE: &str = "archive.json";
    /// The lock file that keeps a second writer out (`crate::run_lock`).
    pub const LOCK: &str = crate::run_lock::LOCK_FILE;
    /// Every file a run writes (what `--force` removes; the lock stays with its holder).
    pub const ALL: [&str; 10] = [
        CONFIG,
        EVALUATIONS,
        SUMMARY,
        BEST,
        FINAL,
        PROGRESS,
        CHECKPOINT,
        INPUTS,
        QD,
        ARCHIVE,
    ];
}

/// Header of `evaluations.csv`: the authors' columns first, so their plotting scripts read it.
pub const CSV_HEADER: [&str; 10] = [
    "Generation",
    "Individual",
    "DistanceDifference",
    "evaluation",
    "tipped_over",
    "rate_clamps",
    "limit_clamps",
    "sim_fault",
    "body_height_min_m",
    "body_height_max_m",
];

/// Running totals of a run, carried in checkpoints.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct RunStats {
    /// Evaluations done.
    pub evaluations: u64,
    /// Best fitness of any evaluation so far (m).
    pub best_so_far: f64,
    /// Generation in which the best was evaluated (0 = initial population).
    pub best_generation: u64,
    /// The genome that scored `best_so_far`.
    pub best_genome: Vec<f64>,
    /// Mean fitness of the last batch told (the two children, or the initial population).
    pub last_mean: f64,
    /// Trials ended by a simulator fault.
    pub sim_faults: u64,
    /// Trials that started from the keyframe because the robot was tipped over
    /// (`sim.reset_when_tipped`).
    #[serde(default)]
    pub tip_resets: u64,
    /// Wall time spent evaluating, summed over all sessions of the run (s).
    pub wall_s: f64,
    /// A gait map's metrics after every batch (empty for other optimisers), so `qd.csv` is
    /// rewritten whole from the checkpoint's totals.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub qd: Vec<QdRow>,
}

/// One row of `qd.csv`: the archive after a batch.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct QdRow {
    /// The batch (0 = the first).
    pub batch: u64,
    /// Evaluations done after it.
    pub evaluations: u64,
    /// Filled cells.
    pub elites: usize,
    /// Filled cells ÷ cells.
    pub coverage: f64,
    /// `Σ (fitness − qd_offset)` over the elites.
    pub qd_score: f64,
    /// The offset of `qd_score` (0: distances are ≥ 0).
    pub qd_offset: f64,
    /// The best elite's distance (m).
    pub max_fitness: f64,
    /// The elites' mean distance (m).
    pub mean_fitness: f64,
}

/// `archive.json`: a finished gait map.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct ArchiveFile {
    /// Bins per descriptor dimension (one per leg; empty for a CVT).
    pub bins: Vec<usize>,
    /// `[lo, hi]` of each dimension.
    pub ranges: Vec<[f64; 2]>,
    /// A CVT's centroids, cell i at position i (absent for a grid).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub centroids: Vec<Vec<f64>>,
    /// The robot's legs, in descriptor order.
    pub legs: Vec<String>,
    /// The final metrics.
    pub stats: QdRow,
    /// The elites, in the order their cells were first filled.
    pub elites: Vec<scope_evo::Elite>,
}

impl ArchiveFile {
    /// Cells of the map: the product of the bins, or the number of centroids.
    pub fn cells(&self) -> usize {
        if self.centroids.is_empty() {
            self.bins.iter().product()
        } else {
            self.centroids.len()
        }
    }

    /// Whether the map is a CVT (else a grid).
    pub fn is_cvt(&self) -> bool {
        !self.centroids.is_empty()
    }

    /// Parses an `archive.json` and checks that it is one map: a range per leg, a bin count
    /// per leg (a grid) or centroids of that many dimensions (a CVT), and every elite in a cell
    /// of the map, at most one per cell, with a descriptor per leg. The error says what is
    /// wrong (the readers add the path).
    pub fn parse(text: &str) -> Result<ArchiveFile, String> {
        let a: ArchiveFile =
            serde_json::from_str(text).map_err(|e| format!("not an archive.json: {e}"))?;
        let d = a.legs.len();
        if a.ranges.len() != d {
            return Err(format!("{} ranges for {d} legs", a.ranges.len()));
        }
        if a.is_cvt() {
            if let Some(c) = a.centroids.iter().find(|c| c.len() != d) {
                return Err(format!("a centroid has {} coordinates, not {d}", c.len()));
            }
        } else if a.bins.len() != d || a.bins.contains(&0) {
            return Err(format!(
                "bins {:?} for {d} legs (one bin count ≥ 1 each)",
                a.bins
            ));
        }
        let cells = a.cells();
        let mut seen = std::collections::HashSet::with_capacity(a.elites.len());
        for e in &a.elites {
            if e.cell >= cells {
                return Err(format!(
                    "an elite in cell {}: the map has cells 0..{cells}",
                    e.cell
                ));
            }
            if !seen.insert(e.cell) {
                return Err(format!("two elites in cell {}", e.cell));
            }
            if e.descriptor.len() != d {
                return Err(format!(
                    "the elite of cell {} has {} descriptor values, not {d}",
                    e.cell,
                    e.descriptor.len()
                ));
            }
        }
        Ok(a)
    }
}

/// What `checkpoint.json` holds: everything a resumed run needs to continue bit-identically.
#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    /// Version of scope that wrote it.
    pub version: String,
    /// `sha256:` of the run's config; a resume with another config is refused.
    pub config_hash: String,
    /// Length of `evaluations.csv` at the checkpoint; rows after it are written again.
    pub csv_len: u64,
    /// The run's totals.
    pub stats: RunStats,
    /// The optimiser's whole state.
    pub optimizer: AnyOptimizer,
    /// The simulator's state (physics and pose history).
    pub sim: SimSnapshot,
    /// The input encoder's fitted or drawn state (top-K mask, projection, PCA basis, noise
    /// stream), once there is one.
    #[serde(default)]
    pub inputs: Option<EncoderState>,
    /// What the run chose at its start (the energy-chosen k2).
    #[serde(default)]
    pub choices: Choices,
}

/// `summary.json` of a finished run. Everything but `timing` is a deterministic function of the
/// config: an interrupted-and-resumed run writes the same values as an uninterrupted one.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// The input kind and policy (`scope`, `raw`, …).
    pub method: Method,
    /// The optimiser (`ssga`, `cmaes`, `sep-cmaes`, `snes`).
    #[serde(default = "default_algorithm")]
    pub algorithm: scope_evo::Algorithm,
    /// The run's seed.
    pub seed: u64,
    /// Generations asked for (with an evaluation budget: the generations it takes).
    pub generations: u64,
    /// Generations completed.
    pub generations_done: u64,
    /// Whether all generations were done.
    pub finished: bool,
    /// Evaluations done (population + 2 per generation).
    pub evaluations: u64,
    /// Mean fitness of the final generation's two children (m per trial).
    pub final_mean: f64,
    /// Best fitness of any evaluation (m per trial).
    pub best_so_far: f64,
    /// Generation that produced the best.
    pub best_generation: u64,
    /// Genes per chromosome.
    pub genome_len: usize,
    /// Genes that can affect the gait (fewer than `genome_len` for raw `first54`: 108 of 5400).
    #[serde(default)]
    pub active_genes: Option<usize>,
    /// Policy inputs (features) per control cycle.
    #[serde(default)]
    pub inputs: Option<usize>,
    /// The genome that scored `best_so_far`.
    pub best_genome: Vec<f64>,
    /// Trials ended by a simulator fault (scored 0).
    pub sim_faults: u64,
    /// Trials that started from the keyframe because the robot was tipped over at their start
    /// (`sim.reset_when_tipped`, on for the quadruped).
    #[serde(default)]
    pub tip_resets: u64,
    /// Version of scope that wrote the file.
    pub version: String,
    /// `sha256:` of the resolved config.
    pub config_hash: String,
    /// Wall-clock numbers: the only fields that differ between identical runs.
    pub timing: Timing,
}

/// Wall-clock numbers of a run.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Timing {
    /// Evaluations per second of wall time spent evaluating.
    pub evals_per_s: f64,
    /// Wall time spent evaluating, over all sessions of the run (s).
    pub wall_s: f64,
}

fn default_algorithm() -> scope_evo::Algorithm {
    scope_evo::Algorithm::Ssga
}

/// `best.json`: a genome and everything needed to replay it.
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct BestGenome {
    /// The input kind and policy.
    pub method: Method,
    /// Fitness it scored when evaluated during the run (m per trial).
    pub fitness: f64,
    /// Generation it was evaluated in.
    pub generation: u64,
    /// The genes, `[w…, b…]`.
    pub genome: Vec<f64>,
    /// The run's effective config (policy, compression and simulator settings, with what
    /// the run chose at its start filled in, e.g. the energy-chosen `compression.k2`).
    pub config: Config,
    /// The frozen top-K mask of a `topk` compression (written by the first reproduction's
    /// builds; newer ones write `inputs`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mask: Option<Vec<usize>>,
    /// The input encoder's fitted or drawn state at the end of the run (top-K mask,
    /// projection, PCA basis, noise stream).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<EncoderState>,
}

impl BestGenome {
    /// Reads a `best.json`.
    pub fn read(path: &Path) -> Result<BestGenome, EvolveError> {
        let text = fs::read_to_string(path).map_err(io_err(path))?;
        serde_json::from_str(&text).map_err(|e| EvolveError::Checkpoint {
            path: path.display().to_string(),
            why: format!("not a best.json genome file: {e}"),
        })
    }

    /// The policy of this genome on the robot of its config, ready to drive the simulator.
    pub fn policy(&self) -> Result<Policy, EvolveError> {
        let robot = scope_sim::RobotLayout::load(&self.config.sim)
            .map_err(|e| EvolveError::Sim(e.to_string()))?;
        self.policy_for(&robot)
    }

    /// The policy of this genome for `robot`.
    pub fn policy_for(&self, robot: &scope_sim::RobotLayout) -> Result<Policy, EvolveError> {
        let mut p = Policy::new(&self.config, robot)?;
        p.set_genome(&self.genome)?;
        let state = self
            .inputs
            .clone()
            .or_else(|| self.mask.clone().map(|mask| EncoderState::TopK { mask }));
        if let Some(s) = &state {
            p.set_encoder_state(s)?;
        }
        Ok(p)
    }
}

/// `progress.json`: where a run is, for `scope status` and cluster monitoring.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Progress {
    /// `running`, `interrupted`, `finished` or `failed`.
    pub state: String,
    /// Generations completed.
    pub generation: u64,
    /// Generations asked for.
    pub generations: u64,
    /// Evaluations done.
    pub evaluations: u64,
    /// Process id of the writer.
    pub pid: u32,
    /// Host name of the writer.
    pub host: String,
    /// Seconds since the Unix epoch at the time of writing.
    pub updated_unix: u64,
    /// The error of a failed run.
    pub error: Option<String>,
}

impl Progress {
    /// The progress record of this process, now.
    pub fn now(state: &str, generation: u64, cfg: &Config, evaluations: u64) -> Progress {
        Progress {
            state: state.into(),
            generation,
            generations: cfg.run.generations,
            evaluations,
            pid: std::process::id(),
            host: host_name(),
            updated_unix: now_unix(),
            error: None,
        }
    }
}

impl RunStats {
    /// The totals of a run that has evaluated nothing.
    pub fn new() -> RunStats {
        RunStats {
            evaluations: 0,
            best_so_far: f64::NEG_INFINITY,
            best_generation: 0,
            best_genome: Vec::new(),
            last_mean: 0.0,
            sim_faults: 0,
            tip_resets: 0,
            wall_s: 0.0,
            qd: Vec::new(),
        }
    }

    /// Adds a batch of generation `generation`: counts, faults, tip resets, the best so far
    /// (replaced only by a strictly better fitness, the first of equals kept) and the batch's
    /// mean.
    pub fn record(&mut self, generation: u64, genomes: &[Vec<f64>], evals: &[Eval]) {
        for (genome, e) in genomes.iter().zip(evals) {
            self.sim_faults += u64::from(e.trial.fault.is_some());
            self.tip_resets += u64::from(e.trial.tip_reset);
            self.evaluations += 1;
            if e.fitness > self.best_so_far {
                self.best_so_far = e.fitness;
                self.best_generation = generation;
                self.best_genome.clone_from(genome);
            }
        }
        self.last_mean = evals.iter().map(|e| e.fitness).sum::<f64>() / evals.len().max(1) as f64;
    }
}

impl Default for RunStats {
    fn default() -> Self {
        RunStats::new()
    }
}

/// Reads `summary.json` of a run folder, finished or not.
pub fn read_summary(dir: &Path) -> Option<RunSummary> {
    let text = fs::read_to_string(dir.join(files::SUMMARY)).ok()?;
    serde_json::from_str(&text).ok()
}

/// Reads the summary of a finished run folder, if it has one.
pub fn finished_summary(dir: &Path) -> Option<RunSummary> {
    read_summary(dir).filter(|s| s.finished)
}

/// A run folder, for the one process that holds its lock.
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// The folder `dir` (not created here).
    pub fn new(dir: &Path) -> RunFolder {
        RunFolder {
            dir: dir.to_path_buf(),
        }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The path of file `name` ([`files`]) in the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Writes `v` as pretty JSON to file `name`, atomically.
    pub fn write_json<T: Serialize>(&self, name: &str, v: &T) -> Result<(), EvolveError> {
        let p = self.path(name);
        write_atomic(&p, &json_bytes(v)).map_err(io_err(&p))
    }

    /// Writes `qd.csv` whole from `rows`, atomically (a resumed run's rows are its checkpoint's).
    pub fn write_qd_csv(&self, rows: &[QdRow]) -> Result<(), EvolveError> {
        let p = self.path(files::QD);
        let mut w = csv::Writer::from_writer(Vec::new());
        for r in rows {
            w.serialize(r)
                .map_err(|e| io_err(&p)(std::io::Error::other(e)))?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| io_err(&p)(std::io::Error::other(e.to_string())))?;
        write_atomic(&p, &bytes).map_err(io_err(&p))
    }

    /// Removes every file a run writes (for `--force` and for restarting a run that never
    /// reached a checkpoint).
    pub fn clear(&self) -> Result<(), EvolveError> {
        for name in files::ALL {
            let p = self.path(name);
            if p.exists() {
                fs::remove_file(&p).map_err(io_err(&p))?;
            }
        }
        Ok(())
    }

    /// Reads `checkpoint.json`, refusing one written for another config than `hash`.
    pub fn read_checkpoint(&self, hash: &str) -> Result<Checkpoint, EvolveError> {
        let path = self.path(files::CHECKPOINT);
        let bad = |why: String| EvolveError::Checkpoint {
            path: path.display().to_string(),
            why,
        };
        let text = fs::read(&path).map_err(io_err(&path))?;
        let ck: Checkpoint = serde_json::from_slice(&text).map_err(|e| {
            bad(format!(
                "corrupt or truncated checkpoint ({e}); delete it and use --force to start over"
            ))
        })?;
        if ck.config_hash != hash {
            return Err(bad(format!(
                "was written for another config ({}, this one is {hash}); resume with the run's own \
                 config.toml, or use --force to start over",
                ck.config_hash
            )));
        }
        Ok(ck)
    }

    /// Writes `checkpoint.json` atomically (the previous one stays until the new one is
    /// complete) and returns its path.
    pub fn write_checkpoint(&self, ck: &Checkpoint) -> Result<PathBuf, EvolveError> {
        let path = self.path(files::CHECKPOINT);
        let bytes = serde_json::to_vec(ck).map_err(|e| EvolveError::Checkpoint {
            path: path.display().to_string(),
            why: format!("cannot serialise: {e}"),
        })?;
        write_atomic(&path, &bytes).map_err(io_err(&path))?;
        Ok(path)
    }

    /// Writes `best.json`, `summary.json` (last: it marks the run finished, so it comes after
    /// everything it vouches for) and a finished `progress.json`, then removes the checkpoint.
    pub fn write_finished(
        &self,
        best: &BestGenome,
        summary: &RunSummary,
        cfg: &Config,
    ) -> Result<(), EvolveError> {
        self.write_json(files::BEST, best)?;
        self.write_json(files::SUMMARY, summary)?;
        self.write_json(
            files::PROGRESS,
            &Progress::now(
                "finished",
                summary.generations_done,
                cfg,
                summary.evaluations,
            ),
        )?;
        let ck = self.path(files::CHECKPOINT);
        if ck.exists() {
            fs::remove_file(&ck).map_err(io_err(&ck))?;
        }
        Ok(())
    }
}

/// `evaluations.csv`: one row per evaluation ([`CSV_HEADER`]), appended batch by batch and
/// synced at every checkpoint.
pub struct EvaluationsCsv {
    path: PathBuf,
    csv: csv::Writer<BufWriter<File>>,
}

impl EvaluationsCsv {
    /// A new file with its header (replacing any old one).
    pub fn create(path: &Path) -> Result<EvaluationsCsv, EvolveError> {
        let file = File::create(path).map_err(io_err(path))?;
        let mut csv = csv::Writer::from_writer(BufWriter::new(file));
        csv.write_record(CSV_HEADER).map_err(|e| csv_io(path, e))?;
        Ok(EvaluationsCsv {
            path: path.to_path_buf(),
            csv,
        })
    }

    /// The existing file truncated to `len` bytes (the length the checkpoint at `checkpoint`
    /// recorded: the rows after it are written again), opened for appending.
    pub fn resume(path: &Path, len: u64, checkpoint: &Path) -> Result<EvaluationsCsv, EvolveError> {
        let file = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io_err(path))?;
        let have = file.metadata().map_err(io_err(path))?.len();
        if have < len {
            return Err(EvolveError::Checkpoint {
                path: checkpoint.display().to_string(),
                why: format!(
                    "{} is shorter ({have} bytes) than the checkpoint recorded ({len} bytes)",
                    path.display()
                ),
            });
        }
        file.set_len(len).map_err(io_err(path))?;
        drop(file);
        let file = OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(io_err(path))?;
        Ok(EvaluationsCsv {
            path: path.to_path_buf(),
            csv: csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(BufWriter::new(file)),
        })
    }

    /// The rows of a batch of generation `generation` whose first evaluation is the run's
    /// `first_evaluation`-th (1-based).
    pub fn write_batch(
        &mut self,
        generation: u64,
        evals: &[Eval],
        first_evaluation: u64,
    ) -> Result<(), EvolveError> {
        for (i, e) in evals.iter().enumerate() {
            let r = &e.trial;
            self.csv
                .write_record([
                    generation.to_string(),
                    i.to_string(),
                    e.fitness.to_string(),
                    (first_evaluation + i as u64).to_string(),
                    u8::from(r.tipped_over).to_string(),
                    r.rate_clamps.to_string(),
                    r.limit_clamps.to_string(),
                    r.fault.clone().unwrap_or_default(),
                    r.height_min_m.to_string(),
                    r.height_max_m.to_string(),
                ])
                .map_err(|e| csv_io(&self.path, e))?;
        }
        Ok(())
    }

    /// Flushes and syncs the file; returns its length.
    pub fn sync(&mut self) -> Result<u64, EvolveError> {
        self.csv.flush().map_err(io_err(&self.path))?;
        let file = self.csv.get_ref().get_ref();
        file.sync_data().map_err(io_err(&self.path))?;
        Ok(file.metadata().map_err(io_err(&self.path))?.len())
    }
}

fn csv_io(path: &Path, e: csv::Error) -> EvolveError {
    EvolveError::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> ArchiveFile {
        let elite = |cell: usize, d: [f64; 2]| scope_evo::Elite {
            cell,
            fitness: 1.0,
            descriptor: d.to_vec(),
            genome: vec![0.5; 3],
        };
        ArchiveFile {
            bins: vec![2, 2],
            ranges: vec![[0.0, 1.0]; 2],
            centroids: vec![],
            legs: vec!["L".into(), "R".into()],
            stats: QdRow {
                batch: 0,
                evaluations: 2,
                elites: 2,
                coverage: 0.5,
                qd_score: 2.0,
                qd_offset: 0.0,
                max_fitness: 1.0,
                mean_fitness: 1.0,
            },
            elites: vec![elite(0, [0.1, 0.1]), elite(3, [0.9, 0.9])],
        }
    }

    #[test]
    fn an_archive_json_parses_only_if_every_elite_is_in_a_cell_of_its_map() {
        let text = |a: &ArchiveFile| serde_json::to_string(a).unwrap();
        assert_eq!(ArchiveFile::parse(&text(&map())).unwrap(), map());
        let err = |f: fn(&mut ArchiveFile)| {
            let mut a = map();
            f(&mut a);
            ArchiveFile::parse(&text(&a)).unwrap_err()
        };
        assert!(err(|a| a.elites[1].cell = 4).contains("cell 4: the map has cells 0..4"));
        assert!(err(|a| a.elites[1].cell = 0).contains("two elites in cell 0"));
        assert!(
            err(|a| {
                a.elites[0].descriptor.pop();
            })
            .contains("1 descriptor")
        );
        assert!(err(|a| a.bins = vec![2]).contains("bins [2] for 2 legs"));
        assert!(
            err(|a| {
                a.ranges.pop();
            })
            .contains("1 ranges for 2 legs")
        );
        // A CVT: cells are its centroids, each with a coordinate per leg.
        fn cvt(a: &mut ArchiveFile) {
            a.bins.clear();
            a.centroids = vec![vec![0.2, 0.2], vec![0.8, 0.8]];
        }
        assert!(
            err(|a| {
                cvt(a);
                a.elites[1].cell = 2;
            })
            .contains("cells 0..2")
        );
        assert!(
            err(|a| {
                cvt(a);
                a.centroids[1].pop();
            })
            .contains("a centroid has 1 coordinates, not 2")
        );
        let mut a = map();
        cvt(&mut a);
        a.elites[1].cell = 1;
        assert!(ArchiveFile::parse(&text(&a)).is_ok());
        assert!(
            ArchiveFile::parse("{}")
                .unwrap_err()
                .starts_with("not an archive.json")
        );
    }
}
