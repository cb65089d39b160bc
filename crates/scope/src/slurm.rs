//! Slurm job arrays for many runs: one array task per (arm, run index).
//!
//! [`ArrayJob::write`] turns resolved arms and the run layout of [`crate::experiment`] (the
//! layout `scope compare` uses too) into a self-contained folder:
//!
//! | file | content |
//! |---|---|
//! | `DIR/scope.sbatch` | the batch script (`sbatch DIR/scope.sbatch`); `scope-0.sbatch`, `scope-1.sbatch`, … when the tasks exceed one array ([`ArrayJob::max_array_size`]) |
//! | `DIR/config.toml` + `DIR/compare.toml` | `scope slurm` (the compare case): the resolved config every task starts from, and the same [`CompareSpec`] `scope compare` writes, so `scope status`, `scope report` and `scope compare` read the tree as theirs |
//! | `DIR/<arm>/arm.toml` | `scope experiment slurm`: each arm's resolved config (with `DIR/experiment.toml`, as `scope experiment run` writes them) |
//! | `DIR/logs/` | one log per run (`<arm>-run-<i>.log`, appended across requeues) |
//!
//! **Task id → run.** With arms `A[0..m]` and `N` runs per arm, task `t` (`0 ≤ t < m·N`) is
//! run `i = t mod N` of arm `A[⌊t / N⌋]`, with seed [`compare::run_seed`]`(seed_base, i)` =
//! `seed_base + i` and folder `DIR/<arm>/run-<i>/`, exactly the seed and folder `scope compare`
//! and `scope experiment run` give that run, so cluster and workstation results are
//! interchangeable.
//!
//! **Many tasks.** Slurm refuses an array index of `MaxArraySize` or more (1001 by default): with
//! more than that many tasks the runs are split into several arrays of at most
//! `max_array_size − 1` tasks, script `k` covering tasks `k·C … k·C + C − 1` (its array index
//! plus `OFFSET = k·C`). 30 arms × 500 runs = 15 000 tasks are 15 arrays of 1000, submitted one
//! after the other (`--max-running` applies to each).
//!
//! **Time limits and preemption.** The script asks Slurm for `SIGUSR1` `signal_secs` before the
//! time limit, sent to the batch shell only (`--signal=B:USR1@S`). The shell runs `scope evolve`
//! in the background, forwards the signal to it (bash `trap` + `wait`), `scope evolve` writes its
//! checkpoint and exits with [`crate::EXIT_CHECKPOINTED`] (75), and the script requeues its own
//! task (`scontrol requeue <array job>_<task>`, allowed by `--requeue`). The requeued task starts
//! `scope evolve --resume`, which continues from the checkpoint; the final files equal an
//! uninterrupted run's.

use std::fmt;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::compare::{self, CompareSpec};
use crate::config::{Config, Method};
use crate::io::write_atomic;

/// Name of the batch script inside the output folder.
pub const SBATCH_FILE: &str = "scope.sbatch";
/// Name of the resolved config inside the output folder.
pub const CONFIG_FILE: &str = "config.toml";

/// The batch script, with `__NAME__` placeholders ([`ArrayJob::sbatch_script`] fills them).
pub const SBATCH_TEMPLATE: &str = include_str!("../templates/scope.sbatch");
/// Name of the compare spec inside the output folder (shared with `scope compare`).
pub const SPEC_FILE: &str = "compare.toml";
/// Folder of the per-run logs inside the output folder.
pub const LOG_DIR: &str = "logs";
/// Slurm's largest warning-signal offset (`--signal=…@secs` is a 16-bit field).
pub const MAX_SIGNAL_SECS: u64 = 65_535;
/// Slurm's default `MaxArraySize`: array indices must be below it unless the site raised it.
pub const DEFAULT_MAX_ARRAY_SIZE: usize = 1001;

/// Why an array job could not be written or submitted.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// An option holds a value outside its allowed range.
    #[error("{field} = {value}: {allowed}")]
    Invalid {
        /// The option, e.g. `--time`.
        field: String,
        /// The offending value, as given.
        value: String,
        /// What would be accepted.
        allowed: String,
    },
    /// A file or folder could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The folder already holds a different experiment.
    #[error("{dir} holds another experiment ({why}); use a new --out, or --force to rewrite it")]
    OtherExperiment {
        /// The output folder.
        dir: String,
        /// What differs.
        why: String,
    },
    /// `sbatch` could not be run or refused the script.
    #[error("sbatch: {0}")]
    Submit(String),
}

fn invalid(field: &str, value: impl fmt::Display, allowed: &str) -> SlurmError {
    let value = value.to_string();
    // Keep the message on one line even when the value holds a newline.
    let value = if value.chars().any(char::is_control) {
        value.escape_debug().to_string()
    } else {
        value
    };
    SlurmError::Invalid {
        field: field.into(),
        value,
        allowed: allowed.into(),
    }
}

/// A Slurm time limit, whole seconds. Parsed from `HH:MM:SS` or `D-HH:MM:SS` (hours may exceed
/// 23 in the first form, minutes and seconds are 0..=59); written back as `D-HH:MM:SS` or
/// `HH:MM:SS`, which every Slurm version accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct TimeLimit {
    secs: u64,
}

impl TimeLimit {
    /// A time limit of `secs` seconds (at least 1 minute: Slurm counts limits in minutes).
    pub fn from_secs(secs: u64) -> Result<TimeLimit, SlurmError> {
        if secs < 60 {
            return Err(invalid(
                "--time",
                format!("{secs} s"),
                "must be at least 00:01:00 (Slurm counts time limits in minutes)",
            ));
        }
        Ok(TimeLimit { secs })
    }

    /// Parses `HH:MM:SS` or `D-HH:MM:SS`.
    pub fn parse(s: &str) -> Result<TimeLimit, SlurmError> {
        let bad = || {
            invalid(
                "--time",
                s,
                "expected HH:MM:SS or D-HH:MM:SS (minutes and seconds 00-59), e.g. 24:00:00",
            )
        };
        let (days, hms) = match s.split_once('-') {
            Some((d, rest)) => (number(d).ok_or_else(bad)?, rest),
            None => (0, s),
        };
        let parts: Vec<&str> = hms.split(':').collect();
        let [h, m, sec] = parts.as_slice() else {
            return Err(bad());
        };
        let (h, m, sec) = (
            number(h).ok_or_else(bad)?,
            number(m).ok_or_else(bad)?,
            number(sec).ok_or_else(bad)?,
        );
        if m > 59 || sec > 59 || (days > 0 && h > 23) {
            return Err(bad());
        }
        let secs = days
            .checked_mul(86_400)
            .and_then(|d| d.checked_add(h.checked_mul(3600)?))
            .and_then(|t| t.checked_add(m * 60 + sec))
            .ok_or_else(bad)?;
        TimeLimit::from_secs(secs)
    }

    /// The limit in seconds.
    pub fn secs(self) -> u64 {
        self.secs
    }
}

/// A non-negative decimal integer of at most 9 digits (no sign, no spaces).
fn number(s: &str) -> Option<u64> {
    if s.is_empty() || s.len() > 9 || !s.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    s.parse().ok()
}

impl fmt::Display for TimeLimit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (d, rest) = (self.secs / 86_400, self.secs % 86_400);
        let (h, m, s) = (rest / 3600, rest % 3600 / 60, rest % 60);
        if d > 0 {
            write!(f, "{d}-{h:02}:{m:02}:{s:02}")
        } else {
            write!(f, "{h:02}:{m:02}:{s:02}")
        }
    }
}

/// One arm of a job: its name (folder), its resolved config, and how a task passes it.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmArm {
    /// Folder name under the output folder.
    pub name: String,
    /// The resolved config of its runs (`run.seed` is set per task).
    pub config: Config,
    /// The compare case: every task reads `DIR/config.toml` and passes `--method <name>`;
    /// otherwise it reads `DIR/<name>/arm.toml`.
    pub method_arg: bool,
}

/// One array task: which run it does.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    /// The global task id (array index + the script's offset).
    pub id: usize,
    /// Arm of the run.
    pub arm: String,
    /// Run index within the method (0-based).
    pub index: usize,
    /// Seed of the run: `seed_base + index`.
    pub seed: u64,
    /// Run folder: `DIR/<arm>/run-<index>`.
    pub dir: PathBuf,
}

/// Everything a job array needs; [`ArrayJob::write`] turns it into files.
#[derive(Clone, Debug)]
pub struct ArrayJob {
    /// Arms, in task order (tasks `k·N .. (k+1)·N` are arm `k`).
    pub arms: Vec<SlurmArm>,
    /// Runs per arm (`N` ≥ 1).
    pub runs: usize,
    /// Seed of run 0; run `i` uses `seed_base + i`.
    pub seed_base: u64,
    /// The output folder, absolute (the batch script runs from anywhere).
    pub out_dir: PathBuf,
    /// The `scope` executable the tasks call, absolute.
    pub scope_bin: PathBuf,
    /// `--partition`, if any.
    pub partition: Option<String>,
    /// `--time` of each task (each requeue gets a fresh one).
    pub time_limit: TimeLimit,
    /// `--cpus-per-task` (also the task's `RAYON_NUM_THREADS`).
    pub cpus_per_task: u32,
    /// At most this many tasks running at once (`--array=…%K`).
    pub max_running: Option<usize>,
    /// Seconds before the time limit at which Slurm sends SIGUSR1.
    pub signal_secs: u64,
    /// `--job-name`.
    pub job_name: String,
    /// The cluster's `MaxArraySize` (Slurm's default 1001): arrays have at most one task less.
    pub max_array_size: usize,
}

/// What [`ArrayJob::write`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// The batch scripts, one per array, in task order.
    pub sbatch: Vec<PathBuf>,
    /// The resolved config (the compare case).
    pub config: Option<PathBuf>,
    /// The compare spec (the compare case).
    pub spec: Option<PathBuf>,
}

/// Characters allowed in names that go onto `#SBATCH` lines unquoted.
fn is_token(s: &str) -> bool {
    !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"_.,-+".contains(&b))
}

/// `s` as one single-quoted bash word (`'` becomes `'\''`).
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

impl ArrayJob {
    /// Checks every option; the first problem is returned naming the option, its value and what
    /// is allowed.
    pub fn validate(&self) -> Result<(), SlurmError> {
        if self.arms.is_empty() {
            return Err(invalid("--methods", "", "give at least one arm (method)"));
        }
        for (i, a) in self.arms.iter().enumerate() {
            if self.arms[..i].iter().any(|b| b.name == a.name) {
                return Err(invalid(
                    "--methods",
                    &a.name,
                    "each arm may appear only once",
                ));
            }
            if !is_token(&a.name) {
                return Err(invalid(
                    "arm",
                    &a.name,
                    "letters, digits and _ . , - + only (it goes into the script)",
                ));
            }
        }
        if self.max_array_size < 2 {
            return Err(invalid(
                "--max-array-size",
                self.max_array_size,
                "must be at least 2 (the cluster's MaxArraySize)",
            ));
        }
        if self.runs == 0 {
            return Err(invalid("--runs", 0, "must be at least 1"));
        }
        if self.cpus_per_task == 0 {
            return Err(invalid("--cpus-per-task", 0, "must be at least 1"));
        }
        if self.max_running == Some(0) {
            return Err(invalid("--max-running", 0, "must be at least 1"));
        }
        if self.signal_secs == 0 || self.signal_secs > MAX_SIGNAL_SECS {
            return Err(invalid(
                "--signal-secs",
                self.signal_secs,
                &format!("must be 1..={MAX_SIGNAL_SECS}"),
            ));
        }
        if self.signal_secs >= self.time_limit.secs() {
            return Err(invalid(
                "--signal-secs",
                self.signal_secs,
                &format!(
                    "must be less than the time limit ({} = {} s)",
                    self.time_limit,
                    self.time_limit.secs()
                ),
            ));
        }
        if let Some(p) = &self.partition
            && !is_token(p)
        {
            return Err(invalid(
                "--partition",
                p,
                "letters, digits and _ . , - + only",
            ));
        }
        if !is_token(&self.job_name) {
            return Err(invalid(
                "--job-name",
                &self.job_name,
                "letters, digits and _ . , - + only",
            ));
        }
        let out = self.out_dir.to_string_lossy();
        if !self.out_dir.is_absolute() {
            return Err(invalid("--out", out, "must be an absolute path"));
        }
        if out
            .chars()
            .any(|c| c.is_whitespace() || "%'\"\\$`".contains(c))
        {
            return Err(invalid(
                "--out",
                out,
                "may not contain spaces, quotes, %, $, ` or \\ (it goes onto #SBATCH lines)",
            ));
        }
        if !self.scope_bin.is_absolute() || self.scope_bin.to_string_lossy().contains('\n') {
            return Err(invalid(
                "--scope-bin",
                self.scope_bin.display(),
                "must be an absolute path to the scope executable",
            ));
        }
        if self
            .runs
            .checked_mul(self.arms.len())
            .is_none_or(|n| n > u32::MAX as usize)
        {
            return Err(invalid("--runs", self.runs, "too many tasks"));
        }
        Ok(())
    }

    /// Number of tasks: arms × runs.
    pub fn task_count(&self) -> usize {
        self.arms.len() * self.runs
    }

    /// Tasks per array: all of them if they fit one array, else `max_array_size − 1`.
    pub fn chunk(&self) -> usize {
        let t = self.task_count();
        if t < self.max_array_size {
            t.max(1)
        } else {
            self.max_array_size - 1
        }
    }

    /// Number of arrays (batch scripts).
    pub fn arrays(&self) -> usize {
        self.task_count().div_ceil(self.chunk()).max(1)
    }

    /// The run task `id` does: run `id mod N` of arm `⌊id / N⌋`; `None` past the end.
    pub fn task(&self, id: usize) -> Option<Task> {
        if self.runs == 0 || id >= self.task_count() {
            return None;
        }
        let arm = &self.arms[id / self.runs];
        let index = id % self.runs;
        Some(Task {
            id,
            arm: arm.name.clone(),
            index,
            seed: compare::run_seed(self.seed_base, index),
            dir: self.out_dir.join(&arm.name).join(format!("run-{index}")),
        })
    }

    /// Every task, in id order.
    pub fn tasks(&self) -> Vec<Task> {
        (0..self.task_count())
            .filter_map(|i| self.task(i))
            .collect()
    }

    /// Tasks `offset .. offset + len` of array `k`.
    pub fn array_tasks(&self, k: usize) -> (usize, usize) {
        let c = self.chunk();
        let offset = k * c;
        (offset, c.min(self.task_count().saturating_sub(offset)))
    }

    /// The `--array` value of array `k`: `0-(len−1)`, with `%K` when `max_running` is set.
    pub fn array_spec(&self, k: usize) -> String {
        let last = self.array_tasks(k).1.saturating_sub(1);
        match self.max_running {
            Some(r) => format!("0-{last}%{r}"),
            None => format!("0-{last}"),
        }
    }

    /// The compare case: every arm reads the same config and passes `--method`.
    fn is_compare(&self) -> bool {
        self.arms.iter().all(|a| a.method_arg)
    }

    /// The spec `scope compare` would write for the same runs (the compare case).
    pub fn compare_spec(&self) -> Option<CompareSpec> {
        if !self.is_compare() {
            return None;
        }
        let mut config = self.arms.first()?.config.clone();
        config.run.method = Method::default();
        config.run.seed = self.seed_base;
        Some(CompareSpec {
            methods: self.arms.iter().map(|a| a.config.run.method).collect(),
            runs: self.runs,
            seed_base: self.seed_base,
            config,
        })
    }

    /// The file name of batch script `k`.
    pub fn sbatch_name(&self, k: usize) -> String {
        if self.arrays() == 1 {
            SBATCH_FILE.to_string()
        } else {
            format!("scope-{k}.sbatch")
        }
    }

    /// The batch script ([`SBATCH_TEMPLATE`] filled in). Self-contained: absolute paths to the
    /// executable, the config and the run folders; the seed table is written out so no 64-bit
    /// arithmetic happens in bash. The traps come first, so a warning that arrives before the
    /// child exists is remembered and forwarded as soon as it does; an array index past this
    /// script's own tasks is refused, so `sbatch --array=...` on the wrong script cannot run
    /// another array's task.
    pub fn sbatch_script(&self, array: usize) -> String {
        let out = self.out_dir.to_string_lossy().into_owned();
        let n = self.runs;
        let (offset, len) = self.array_tasks(array);
        let array_note = if self.arrays() > 1 {
            format!(
                "# Array {array} of {}: tasks {offset}-{} (task t = OFFSET + the array index).\n",
                self.arrays(),
                offset + len - 1
            )
        } else {
            String::new()
        };
        let task_lines: String = self
            .arms
            .iter()
            .enumerate()
            .map(|(k, a)| {
                format!(
                    "#   tasks {}-{}: {} runs 0-{}, seeds {}-{}\n",
                    k * n,
                    k * n + n - 1,
                    a.name,
                    n - 1,
                    compare::run_seed(self.seed_base, 0),
                    compare::run_seed(self.seed_base, n - 1)
                )
            })
            .collect();
        let partition = self
            .partition
            .as_ref()
            .map_or(String::new(), |p| format!("#SBATCH --partition={p}\n"));
        let arms: Vec<&str> = self.arms.iter().map(|a| a.name.as_str()).collect();
        // 1: the compare case (DIR/config.toml and --method <arm>); 0: DIR/<arm>/arm.toml.
        let margs: Vec<&str> = self
            .arms
            .iter()
            .map(|a| if a.method_arg { "1" } else { "0" })
            .collect();
        let seeds: Vec<String> = (0..n)
            .map(|i| compare::run_seed(self.seed_base, i).to_string())
            .collect();
        let (runs, offset, len) = (n.to_string(), offset.to_string(), len.to_string());
        let (signal, cpus) = (self.signal_secs.to_string(), self.cpus_per_task.to_string());
        crate::template::fill(
            SBATCH_TEMPLATE,
            &[
                ("__VERSION__", env!("CARGO_PKG_VERSION")),
                ("__SBATCH_NAME__", &self.sbatch_name(array)),
                ("__ARRAY_NOTE__", &array_note),
                ("__TASK_LINES__", &task_lines),
                ("__SIGNAL_SECS__", &signal),
                ("__JOB_NAME__", &self.job_name),
                ("__ARRAY_SPEC__", &self.array_spec(array)),
                ("__TIME_LIMIT__", &self.time_limit.to_string()),
                ("__CPUS__", &cpus),
                ("__PARTITION__", &partition),
                ("__LOG_DIR__", LOG_DIR),
                (
                    "__SCOPE_BIN_Q__",
                    &sh_quote(&self.scope_bin.to_string_lossy()),
                ),
                ("__OUT_Q__", &sh_quote(&out)),
                ("__OUT__", &out),
                ("__ARMS__", &arms.join(" ")),
                ("__METHOD_ARG__", &margs.join(" ")),
                ("__RUNS__", &runs),
                ("__OFFSET__", &offset),
                ("__ARRAY_TASKS__", &len),
                ("__SEEDS__", &seeds.join(" ")),
                ("__CONFIG_FILE__", CONFIG_FILE),
            ],
        )
    }

    /// Why the spec at `path` is not this job's experiment; `None` if there is none or it is
    /// the same.
    fn differs_from(&self, path: &Path) -> Option<String> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return None,
            Err(e) => return Some(format!("cannot read {SPEC_FILE}: {e}")),
        };
        let old: CompareSpec = match toml::from_str(&text) {
            Ok(s) => s,
            Err(e) => return Some(format!("{SPEC_FILE} is not readable: {}", e.message())),
        };
        let new = self.compare_spec()?;
        if old.methods != new.methods {
            Some(format!(
                "methods {:?}, not {:?}",
                names(&old.methods),
                names(&new.methods)
            ))
        } else if old.runs != new.runs {
            Some(format!("{} runs per method, not {}", old.runs, new.runs))
        } else if old.seed_base != new.seed_base {
            Some(format!(
                "seed base {}, not {}",
                old.seed_base, new.seed_base
            ))
        } else if old.config != new.config {
            Some(format!(
                "config {}, not {}",
                old.config.hash(),
                new.config.hash()
            ))
        } else {
            None
        }
    }

    /// Validates, then writes the configs (the compare case: `DIR/config.toml` and
    /// `DIR/compare.toml`; otherwise each `DIR/<arm>/arm.toml` must exist already, written by
    /// [`crate::experiment::prepare`]) and the batch scripts (each atomically; the scripts last,
    /// so a script on disk always has its config), and creates `DIR/logs/`.
    ///
    /// Writing the same experiment again is allowed (it only rewrites the files: the runs
    /// resume). A folder whose `compare.toml` describes another experiment (other methods,
    /// runs, seeds or config) is refused unless `force`, so runs of two configs never mix.
    pub fn write(&self, force: bool) -> Result<Written, SlurmError> {
        self.validate()?;
        let io = |p: &Path| {
            let path = p.display().to_string();
            move |source| SlurmError::Io { path, source }
        };
        let spec = self.out_dir.join(SPEC_FILE);
        if !force && let Some(why) = self.differs_from(&spec) {
            return Err(SlurmError::OtherExperiment {
                dir: self.out_dir.display().to_string(),
                why,
            });
        }
        let logs = self.out_dir.join(LOG_DIR);
        std::fs::create_dir_all(&logs).map_err(io(&logs))?;
        let (mut config_path, mut spec_path) = (None, None);
        if let Some(cs) = self.compare_spec() {
            let config = self.out_dir.join(CONFIG_FILE);
            write_atomic(&config, cs.config.to_toml().as_bytes()).map_err(io(&config))?;
            let spec_text = toml::to_string(&cs)
                .map_err(|e| invalid("config", "(resolved)", &format!("cannot serialise: {e}")))?;
            write_atomic(&spec, spec_text.as_bytes()).map_err(io(&spec))?;
            config_path = Some(config);
            spec_path = Some(spec);
        } else {
            for a in &self.arms {
                let p = self.out_dir.join(&a.name).join("arm.toml");
                if !p.is_file() {
                    return Err(SlurmError::Io {
                        path: p.display().to_string(),
                        source: std::io::Error::other(
                            "missing: the arm's config (scope experiment slurm writes it)",
                        ),
                    });
                }
            }
        }
        let mut scripts = Vec::new();
        for k in 0..self.arrays() {
            let sbatch = self.out_dir.join(self.sbatch_name(k));
            write_atomic(&sbatch, self.sbatch_script(k).as_bytes()).map_err(io(&sbatch))?;
            set_executable(&sbatch).map_err(io(&sbatch))?;
            scripts.push(sbatch);
        }
        Ok(Written {
            sbatch: scripts,
            config: config_path,
            spec: spec_path,
        })
    }
}

fn names(methods: &[Method]) -> Vec<&'static str> {
    methods.iter().map(|m| m.name()).collect()
}

#[cfg(unix)]
fn set_executable(p: &Path) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755))
}

#[cfg(not(unix))]
fn set_executable(_p: &Path) -> std::io::Result<()> {
    Ok(())
}

/// The job id in `sbatch` output: `--parsable` prints `ID` or `ID;cluster`, plain `sbatch`
/// prints `Submitted batch job ID`.
pub fn parse_job_id(stdout: &str) -> Option<String> {
    let last = stdout.lines().map(str::trim).rfind(|l| !l.is_empty())?;
    let word = last
        .strip_prefix("Submitted batch job ")
        .unwrap_or(last)
        .split(';')
        .next()?
        .trim();
    (!word.is_empty() && word.bytes().all(|b| b.is_ascii_digit())).then(|| word.to_string())
}

/// Submits `script` with `sbatch --parsable` (the program can be replaced, e.g. by a wrapper,
/// through `sbatch`) and returns the job id.
pub fn submit(sbatch: &Path, script: &Path) -> Result<String, SlurmError> {
    let out = Command::new(sbatch)
        .arg("--parsable")
        .arg(script)
        .output()
        .map_err(|e| {
            SlurmError::Submit(format!(
                "cannot run {}: {e} (is Slurm installed here? submit {} from a login node)",
                sbatch.display(),
                script.display()
            ))
        })?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let msg: Vec<&str> = err
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        return Err(SlurmError::Submit(format!(
            "{} ({})",
            if msg.is_empty() {
                "failed".to_string()
            } else {
                msg.join("; ")
            },
            out.status
        )));
    }
    parse_job_id(&stdout)
        .ok_or_else(|| SlurmError::Submit(format!("no job id in its output: {:?}", stdout.trim())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_limits_parse_and_print_back() {
        for (s, secs, back) in [
            ("00:01:00", 60, "00:01:00"),
            ("24:00:00", 86_400, "1-00:00:00"),
            ("48:30:15", 48 * 3600 + 30 * 60 + 15, "2-00:30:15"),
            ("1-02:03:04", 86_400 + 2 * 3600 + 3 * 60 + 4, "1-02:03:04"),
            ("7:05:00", 7 * 3600 + 300, "07:05:00"),
        ] {
            let t = TimeLimit::parse(s).unwrap();
            assert_eq!(t.secs(), secs, "{s}");
            assert_eq!(t.to_string(), back, "{s}");
            assert_eq!(TimeLimit::parse(back).unwrap(), t, "{back}");
        }
    }

    #[test]
    fn bad_time_limits_are_one_line_errors_naming_the_option() {
        for s in [
            "",
            "1:00",
            "00:60:00",
            "00:00:60",
            "1-24:00:00",
            "a:b:c",
            "-1:00:00",
            "00:00:30",
            "1:2:3:4",
            " 01:00:00",
            "+1:00:00",
        ] {
            let e = TimeLimit::parse(s).expect_err(s).to_string();
            assert!(e.starts_with("--time = "), "{s}: {e}");
            assert!(!e.contains('\n'), "{s}: {e}");
        }
    }

    #[test]
    fn job_ids_from_sbatch_output() {
        assert_eq!(parse_job_id("123\n").as_deref(), Some("123"));
        assert_eq!(parse_job_id("123;cluster\n").as_deref(), Some("123"));
        assert_eq!(
            parse_job_id("Submitted batch job 42\n").as_deref(),
            Some("42")
        );
        assert_eq!(parse_job_id(""), None);
        assert_eq!(parse_job_id("error\n"), None);
    }

    #[test]
    fn shell_quoting_survives_quotes() {
        assert_eq!(sh_quote("/a b/it's"), r"'/a b/it'\''s'");
    }
}
