//! Where a tree of runs is: per method, runs finished / running / interrupted / failed / not
//! started, and the generation each reached.
//!
//! Read only from the files the runs write (`DIR/<method>/run-<i>/progress.json`, see
//! `docs/design.md`) and the tree's `compare.toml` (written by `scope compare` and `scope slurm`,
//! which says how many runs to expect), so it works while a job array or a compare is still
//! running, from any machine that sees the folder. A run folder without `progress.json` has not
//! started; a `progress.json` that cannot be read is reported as *unreadable* with the reason,
//! never as an error of the whole scan.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::Value;

/// Why a tree could not be scanned at all (problems inside single runs are reported per run).
#[derive(Debug, thiserror::Error)]
pub enum StatusError {
    /// The folder does not exist or cannot be listed.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The folder.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
}

/// State of one run.
#[derive(Serialize, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    /// `progress.json` says `finished` (and `summary.json` agrees).
    Finished,
    /// `progress.json` says `running`.
    Running,
    /// Stopped on a signal after a checkpoint; `--resume` (or a requeue) continues it.
    Interrupted,
    /// `progress.json` says `failed`; `error` says why.
    Failed,
    /// No `progress.json` yet (or no run folder at all).
    NotStarted,
    /// `progress.json` exists but cannot be read, or contradicts `summary.json`.
    Unreadable,
}

impl RunState {
    /// Every state, in the order the table shows them.
    pub const ALL: [RunState; 6] = [
        RunState::Finished,
        RunState::Running,
        RunState::Interrupted,
        RunState::Failed,
        RunState::NotStarted,
        RunState::Unreadable,
    ];

    /// The name used in the table and the JSON.
    pub fn name(self) -> &'static str {
        match self {
            RunState::Finished => "finished",
            RunState::Running => "running",
            RunState::Interrupted => "interrupted",
            RunState::Failed => "failed",
            RunState::NotStarted => "not started",
            RunState::Unreadable => "unreadable",
        }
    }
}

/// One run's status.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct RunStatus {
    /// Run index (`run-<index>`).
    pub index: usize,
    /// The run folder.
    pub dir: PathBuf,
    /// Its state.
    pub state: RunState,
    /// Generations completed, if known.
    pub generation: Option<u64>,
    /// Generations asked for, if known.
    pub generations: Option<u64>,
    /// Evaluations done, if known.
    pub evaluations: Option<u64>,
    /// Host of the process that last wrote `progress.json`.
    pub host: Option<String>,
    /// Its process id.
    pub pid: Option<u64>,
    /// When it last wrote `progress.json` (seconds since the Unix epoch).
    pub updated_unix: Option<u64>,
    /// The error of a failed run, why the run is unreadable, or a warning (a `running` run whose
    /// process is gone from this host).
    pub detail: Option<String>,
}

/// One method's runs.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct MethodStatus {
    /// The method (its folder name).
    pub method: String,
    /// Its runs, by index.
    pub runs: Vec<RunStatus>,
}

impl MethodStatus {
    /// How many runs are in `state`.
    pub fn count(&self, state: RunState) -> usize {
        self.runs.iter().filter(|r| r.state == state).count()
    }

    /// (min, median, max) of the generation reached over the runs that report one; the median
    /// of an even count is the lower middle value, so it is always a generation some run reached.
    pub fn generation_range(&self) -> Option<(u64, u64, u64)> {
        let mut g: Vec<u64> = self.runs.iter().filter_map(|r| r.generation).collect();
        if g.is_empty() {
            return None;
        }
        g.sort_unstable();
        Some((g[0], g[(g.len() - 1) / 2], g[g.len() - 1]))
    }

    /// The largest `generations` asked for by any run (the target of the table).
    pub fn generations_target(&self) -> Option<u64> {
        self.runs.iter().filter_map(|r| r.generations).max()
    }
}

/// A whole tree.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct TreeStatus {
    /// The scanned folder.
    pub dir: PathBuf,
    /// Runs per method expected by `compare.toml`, if it could be read.
    pub expected_runs: Option<usize>,
    /// Problems with `compare.toml` itself (missing is not a problem).
    pub spec_problem: Option<String>,
    /// Methods: those of `compare.toml` first, in its order, then any other method folders.
    pub methods: Vec<MethodStatus>,
    /// When the scan was made (seconds since the Unix epoch).
    pub scanned_unix: u64,
}

impl TreeStatus {
    /// Runs in `state`, over all methods.
    pub fn count(&self, state: RunState) -> usize {
        self.methods.iter().map(|m| m.count(state)).sum()
    }

    /// Total runs, over all methods.
    pub fn total(&self) -> usize {
        self.methods.iter().map(|m| m.runs.len()).sum()
    }
}

/// `run-<digits>` → the index.
fn run_index(name: &str) -> Option<usize> {
    let d = name.strip_prefix("run-")?;
    if d.is_empty() || !d.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    d.parse().ok()
}

/// The run indices found under a folder (its `run-<i>` subfolders).
fn run_folders(dir: &Path) -> Vec<usize> {
    let Ok(rd) = fs::read_dir(dir) else {
        return Vec::new();
    };
    rd.filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .filter_map(|e| run_index(&e.file_name().to_string_lossy()))
        .collect()
}

/// The arms and runs per arm the tree expects: `arms` and `runs` of `experiment.toml` (written
/// by `scope experiment`), else `methods` and `runs` of `compare.toml` (`scope compare`,
/// `scope slurm`), read loosely (only these two fields), so a spec written by another version
/// still gives the expected counts.
fn read_spec(dir: &Path) -> Result<Option<(Vec<String>, usize)>, String> {
    let (path, key) = {
        let e = dir.join(crate::experiment::EXPERIMENT_FILE);
        if e.is_file() {
            (e, "arms")
        } else {
            (dir.join(crate::slurm::SPEC_FILE), "methods")
        }
    };
    let text = match fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    let v: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| format!("{}: {}", path.display(), e.message()))?;
    let methods = v
        .get(key)
        .and_then(|m| m.as_array())
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str().map(str::to_string))
                .collect::<Vec<_>>()
        })
        .ok_or_else(|| format!("{}: no `{key}` list", path.display()))?;
    let runs = v
        .get("runs")
        .and_then(|r| r.as_integer())
        .and_then(|r| usize::try_from(r).ok())
        .ok_or_else(|| format!("{}: no non-negative `runs`", path.display()))?;
    Ok(Some((methods, runs)))
}

/// Marks `st` finished if the folder has no progress file but its `summary.json` says
/// `finished: true`, taking the counts from the summary.
fn imported(dir: &Path, st: &mut RunStatus) {
    let Some(summary) = fs::read(dir.join(crate::evolve::files::SUMMARY))
        .ok()
        .and_then(|t| serde_json::from_slice::<Value>(&t).ok())
    else {
        return;
    };
    if summary.get("finished").and_then(Value::as_bool) == Some(true) {
        st.state = RunState::Finished;
        st.generation = summary.get("generations_done").and_then(Value::as_u64);
        st.generations = summary.get("generations").and_then(Value::as_u64);
        st.evaluations = summary.get("evaluations").and_then(Value::as_u64);
    }
}

/// Reads one run folder. Never fails: whatever is wrong becomes [`RunState::Unreadable`] with
/// the reason in `detail`.
pub fn read_run(dir: &Path, index: usize) -> RunStatus {
    let mut st = RunStatus {
        index,
        dir: dir.to_path_buf(),
        state: RunState::NotStarted,
        generation: None,
        generations: None,
        evaluations: None,
        host: None,
        pid: None,
        updated_unix: None,
        detail: None,
    };
    let path = dir.join(crate::evolve::files::PROGRESS);
    let text = match fs::read(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // A run written whole, not evolved here (`scope import authors`): no progress file,
            // but a summary that says it is finished.
            imported(dir, &mut st);
            return st;
        }
        Err(e) => {
            st.state = RunState::Unreadable;
            st.detail = Some(format!("progress.json: {e}"));
            return st;
        }
    };
    let v: Value = match serde_json::from_slice(&text) {
        Ok(v @ Value::Object(_)) => v,
        Ok(_) => {
            st.state = RunState::Unreadable;
            st.detail = Some("progress.json: not a JSON object".into());
            return st;
        }
        Err(e) => {
            st.state = RunState::Unreadable;
            st.detail = Some(format!("progress.json: {e}"));
            return st;
        }
    };
    st.generation = v.get("generation").and_then(Value::as_u64);
    st.generations = v.get("generations").and_then(Value::as_u64);
    st.evaluations = v.get("evaluations").and_then(Value::as_u64);
    st.host = v.get("host").and_then(Value::as_str).map(str::to_string);
    st.pid = v.get("pid").and_then(Value::as_u64);
    st.updated_unix = v.get("updated_unix").and_then(Value::as_u64);
    let error = v.get("error").and_then(Value::as_str).map(str::to_string);
    let state = v.get("state").and_then(Value::as_str);
    st.state = match state {
        Some("finished") => RunState::Finished,
        Some("running") => RunState::Running,
        Some("interrupted") => RunState::Interrupted,
        Some("failed") => RunState::Failed,
        Some(other) => {
            st.detail = Some(format!(
                "progress.json: unknown state `{other}` (expected running, interrupted, finished or failed)"
            ));
            RunState::Unreadable
        }
        None => {
            st.detail = Some("progress.json: no `state` string".into());
            RunState::Unreadable
        }
    };
    match st.state {
        RunState::Failed => st.detail = Some(error.unwrap_or_else(|| "(no error recorded)".into())),
        RunState::Finished => {
            // progress.json is written after summary.json; a finished run without a readable
            // summary cannot be reported on.
            let summary = fs::read(dir.join(crate::evolve::files::SUMMARY))
                .ok()
                .and_then(|t| serde_json::from_slice::<Value>(&t).ok());
            let ok = summary
                .as_ref()
                .and_then(|s| s.get("finished"))
                .and_then(Value::as_bool)
                == Some(true);
            if !ok {
                st.state = RunState::Unreadable;
                st.detail = Some(match summary {
                    None => {
                        "progress.json says finished but summary.json is missing or not JSON".into()
                    }
                    Some(_) => "progress.json says finished but summary.json does not".into(),
                });
            }
        }
        RunState::Running => {
            // Only checkable on the writer's own host: a run killed hard (SIGKILL, OOM, node
            // failure) leaves `running` behind.
            if let (Some(host), Some(pid)) = (&st.host, st.pid)
                && Path::new("/proc/self").exists()
                && host != "unknown"
                && crate::io::host_name() == *host
                && !Path::new(&format!("/proc/{pid}")).exists()
            {
                st.detail = Some(format!(
                    "no process {pid} on {host}: the run was killed; resume it"
                ));
            }
        }
        _ => {}
    }
    st
}

/// Scans a tree `DIR/<method>/run-<i>/`. The runs listed are those of `compare.toml` (so that
/// pending array tasks count as not started) plus every `run-<i>` folder present.
pub fn scan(dir: &Path) -> Result<TreeStatus, StatusError> {
    let io = |source| StatusError::Io {
        path: dir.display().to_string(),
        source,
    };
    let entries = fs::read_dir(dir).map_err(io)?;
    let (spec, spec_problem) = match read_spec(dir) {
        Ok(s) => (s, None),
        Err(e) => (None, Some(e)),
    };
    // method name -> run indices; BTreeMap for a stable order of extra folders.
    let mut found: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for e in entries.filter_map(|e| e.ok()) {
        if !e.file_type().is_ok_and(|t| t.is_dir()) {
            continue;
        }
        let runs = run_folders(&e.path());
        if !runs.is_empty() {
            found.insert(e.file_name().to_string_lossy().into_owned(), runs);
        }
    }
    let mut order: Vec<String> = Vec::new();
    if let Some((methods, _)) = &spec {
        order.extend(methods.iter().cloned());
    }
    for m in found.keys() {
        if !order.contains(m) {
            order.push(m.clone());
        }
    }
    let expected_runs = spec.as_ref().map(|(_, n)| *n);
    let methods = order
        .into_iter()
        .map(|method| {
            let mut idx: Vec<usize> = found.get(&method).cloned().unwrap_or_default();
            if let Some((ms, n)) = &spec
                && ms.contains(&method)
            {
                idx.extend(0..*n);
            }
            idx.sort_unstable();
            idx.dedup();
            let runs = idx
                .into_iter()
                .map(|i| read_run(&dir.join(&method).join(format!("run-{i}")), i))
                .collect();
            MethodStatus { method, runs }
        })
        .collect();
    Ok(TreeStatus {
        dir: dir.to_path_buf(),
        expected_runs,
        spec_problem,
        methods,
        scanned_unix: crate::io::now_unix(),
    })
}

/// "5 s" / "3 min" / "2.0 h" / "1.5 d".
fn age(secs: u64) -> String {
    match secs {
        s if s < 120 => format!("{s} s"),
        s if s < 7200 => format!("{} min", s / 60),
        s if s < 172_800 => format!("{:.1} h", s as f64 / 3600.0),
        s => format!("{:.1} d", s as f64 / 86_400.0),
    }
}

/// The human table: one row per arm (method), then one line per run that needs a look (running,
/// interrupted, failed, unreadable); `all` lists every run.
pub fn render_table(t: &TreeStatus, all: bool) -> String {
    let mut s = String::new();
    let head = [
        "arm",
        "runs",
        "finished",
        "running",
        "interrupted",
        "failed",
        "not started",
        "unreadable",
        "generation min/median/max",
    ];
    let mut rows: Vec<Vec<String>> = vec![head.iter().map(|h| h.to_string()).collect()];
    for m in &t.methods {
        let mut row = vec![m.method.clone(), m.runs.len().to_string()];
        row.extend(RunState::ALL.iter().map(|&st| m.count(st).to_string()));
        row.push(match (m.generation_range(), m.generations_target()) {
            (Some((lo, med, hi)), Some(target)) => format!("{lo}/{med}/{hi} of {target}"),
            (Some((lo, med, hi)), None) => format!("{lo}/{med}/{hi}"),
            _ => "-".into(),
        });
        rows.push(row);
    }
    let widths: Vec<usize> = (0..head.len())
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    let _ = writeln!(
        s,
        "{}: {} runs{}",
        t.dir.display(),
        t.total(),
        match t.expected_runs {
            Some(n) =>
                format!(" ({n} per arm expected by the tree's experiment.toml or compare.toml)"),
            None => String::new(),
        }
    );
    if let Some(p) = &t.spec_problem {
        let _ = writeln!(s, "warning: {p}");
    }
    if t.methods.is_empty() {
        let _ = writeln!(s, "no run folders (<method>/run-<i>/) here yet");
        return s;
    }
    for row in &rows {
        let cells: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(c, v)| {
                if c == 0 || c == head.len() - 1 {
                    format!("{v:<w$}", w = widths[c])
                } else {
                    format!("{v:>w$}", w = widths[c])
                }
            })
            .collect();
        let _ = writeln!(s, "{}", cells.join("  ").trim_end());
    }
    let mut listed = false;
    for m in &t.methods {
        for r in &m.runs {
            let notable =
                !matches!(r.state, RunState::Finished | RunState::NotStarted) || r.detail.is_some();
            if !(all || notable) {
                continue;
            }
            if !listed {
                s.push('\n');
                listed = true;
            }
            let mut line = format!("{}/run-{}: {}", m.method, r.index, r.state.name());
            if let Some(g) = r.generation {
                let _ = write!(line, ", generation {g}");
                if let Some(n) = r.generations {
                    let _ = write!(line, " of {n}");
                }
            }
            if let (Some(h), Some(p)) = (&r.host, r.pid) {
                let _ = write!(line, ", {h} pid {p}");
            }
            if let Some(u) = r.updated_unix {
                let _ = write!(
                    line,
                    ", updated {} ago",
                    age(t.scanned_unix.saturating_sub(u))
                );
            }
            if let Some(d) = &r.detail {
                let _ = write!(line, ": {}", d.replace('\n', " "));
            }
            let _ = writeln!(s, "{line}");
        }
    }
    s
}

/// The machine-readable form (`scope status --json`): the whole [`TreeStatus`] plus per-method
/// counts.
pub fn render_json(t: &TreeStatus) -> String {
    let methods: Vec<Value> = t
        .methods
        .iter()
        .map(|m| {
            let mut counts = serde_json::Map::new();
            for st in RunState::ALL {
                counts.insert(
                    serde_json::to_value(st)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default(),
                    Value::from(m.count(st)),
                );
            }
            serde_json::json!({
                "method": m.method,
                "counts": counts,
                "generation_min_median_max": m.generation_range().map(|(a, b, c)| vec![a, b, c]),
                "generations": m.generations_target(),
                "runs": m.runs,
            })
        })
        .collect();
    let v = serde_json::json!({
        "dir": t.dir,
        "expected_runs": t.expected_runs,
        "spec_problem": t.spec_problem,
        "scanned_unix": t.scanned_unix,
        "total": t.total(),
        "methods": methods,
    });
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_else(|_| "{}".into());
    s.push('\n');
    s
}
