//! Reading a run tree `DIR/<method>/run-<i>/` (the run-folder contract of docs/design.md):
//! which runs are usable, and their per-generation fitness curves from `evaluations.csv`.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::ReportError;
use crate::evolve::files;

/// The fields of `summary.json` the report uses. Unknown fields are ignored (the file belongs
/// to `scope evolve` and may grow); missing ones are `None`.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct SummaryFile {
    /// Method name as recorded by the run.
    pub method: Option<String>,
    /// The run's seed.
    pub seed: Option<u64>,
    /// Generations asked for.
    pub generations: Option<u64>,
    /// Generations completed.
    pub generations_done: Option<u64>,
    /// Whether the run completed.
    pub finished: Option<bool>,
    /// Number of evaluations.
    pub evaluations: Option<u64>,
    /// Mean of the last generation's two children.
    pub final_mean: Option<f64>,
    /// Best fitness of any evaluation.
    pub best_so_far: Option<f64>,
    /// Genes per chromosome.
    pub genome_len: Option<usize>,
    /// Genes that can affect the gait.
    pub active_genes: Option<usize>,
    /// The optimiser (`ssga`, `cmaes`, …).
    pub algorithm: Option<String>,
    /// Wall-clock seconds (design.md lists it at the top level).
    pub wall_s: Option<f64>,
    /// Wall-clock numbers, where `scope evolve` writes them (`timing.wall_s`).
    pub timing: Option<TimingFile>,
}

/// The `timing` object of `summary.json`.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct TimingFile {
    /// Wall time spent evaluating (s).
    pub wall_s: Option<f64>,
    /// Evaluations per second.
    pub evals_per_s: Option<f64>,
}

/// One usable (finished) run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunData {
    /// The `<i>` of `run-<i>`.
    pub index: u64,
    /// The run folder.
    pub path: PathBuf,
    /// The seed from `summary.json`, if recorded.
    pub seed: Option<u64>,
    /// Genes per chromosome, if `summary.json` records it (runs imported from other tools'
    /// logs may not know it).
    pub genome_len: Option<usize>,
    /// Genes that can affect the gait, if recorded.
    pub active_genes: Option<usize>,
    /// Per-generation average fitness: `curve[0]` = mean of the initial population,
    /// `curve[g]` (g ≥ 1) = mean of generation g's children (two in the SSGA).
    pub curve: Vec<f64>,
    /// Evaluations done by the end of each generation (`evals_at[g]`), the x axis that compares
    /// optimisers with different batch sizes fairly.
    pub evals_at: Vec<u64>,
    /// The final-generation fitness, `curve[last]`.
    pub final_mean: f64,
    /// The best fitness of any evaluation of the run.
    pub best_so_far: f64,
    /// Number of evaluations (rows of `evaluations.csv`).
    pub evaluations: usize,
    /// Wall-clock seconds, if recorded.
    pub wall_s: Option<f64>,
}

/// A run folder that was left out, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Skipped {
    /// Method folder name.
    pub method: String,
    /// The run folder.
    pub path: String,
    /// Why it was not used (one line).
    pub reason: String,
}

/// All runs of one method.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodRuns {
    /// Method folder name.
    pub name: String,
    /// Usable runs, by run index.
    pub runs: Vec<RunData>,
}

/// A loaded run tree.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTree {
    /// The tree's root.
    pub dir: PathBuf,
    /// Methods in report order: alphabetical, with the baseline `raw` last.
    pub methods: Vec<MethodRuns>,
    /// Runs left out.
    pub skipped: Vec<Skipped>,
    /// Inconsistencies found in usable runs (one line each).
    pub warnings: Vec<String>,
}

/// Report order of method names: alphabetical, with `raw` (the baseline) last.
pub fn method_order(a: &str, b: &str) -> std::cmp::Ordering {
    (a == "raw", a).cmp(&(b == "raw", b))
}

/// Reads every `DIR/<method>/run-<i>/` folder. A method is any sub-folder holding at least one
/// `run-<i>` folder (i a non-negative integer). Unfinished or unreadable runs are listed in
/// `skipped` with the reason; it is an error only if `dir` cannot be read or holds no run
/// folder at all.
pub fn load_tree(dir: &Path) -> Result<RunTree, ReportError> {
    let io_err = |path: &Path, source| ReportError::Io {
        path: path.display().to_string(),
        source,
    };
    let mut methods = Vec::new();
    let mut skipped = Vec::new();
    let mut warnings = Vec::new();
    let mut method_dirs: Vec<(String, PathBuf)> = Vec::new();
    for entry in fs::read_dir(dir).map_err(|e| io_err(dir, e))? {
        let entry = entry.map_err(|e| io_err(dir, e))?;
        if entry.path().is_dir() {
            method_dirs.push((
                entry.file_name().to_string_lossy().into_owned(),
                entry.path(),
            ));
        }
    }
    method_dirs.sort_by(|a, b| method_order(&a.0, &b.0));
    for (name, mdir) in method_dirs {
        let mut run_dirs: BTreeMap<u64, PathBuf> = BTreeMap::new();
        let mut unusable = Vec::new();
        for entry in fs::read_dir(&mdir).map_err(|e| io_err(&mdir, e))? {
            let entry = entry.map_err(|e| io_err(&mdir, e))?;
            let fname = entry.file_name().to_string_lossy().into_owned();
            let Some(i) = fname
                .strip_prefix("run-")
                .and_then(|s| s.parse::<u64>().ok())
            else {
                continue;
            };
            // Nothing vanishes from a report: a run entry that is not a readable folder is
            // listed as skipped, with why.
            let path = entry.path();
            match fs::metadata(&path) {
                Ok(md) if md.is_dir() => match fs::read_dir(&path) {
                    Ok(_) => {
                        run_dirs.insert(i, path);
                    }
                    Err(e) => unusable.push((path, format!("cannot read the run folder: {e}"))),
                },
                Ok(_) => unusable.push((path, "not a folder".to_string())),
                Err(e) => {
                    let why = if fs::symlink_metadata(&path).is_ok() {
                        format!("a dangling link ({e})")
                    } else {
                        e.to_string()
                    };
                    unusable.push((path, why));
                }
            }
        }
        for (path, reason) in unusable {
            skipped.push(Skipped {
                method: name.clone(),
                path: path.display().to_string(),
                reason,
            });
        }
        if run_dirs.is_empty() {
            if skipped.iter().any(|s| s.method == name) {
                methods.push(MethodRuns {
                    name,
                    runs: Vec::new(),
                });
            }
            continue;
        }
        let mut runs = Vec::new();
        for (index, path) in run_dirs {
            match load_run(&path, index) {
                Ok((run, mut w)) => {
                    warnings.append(&mut w);
                    runs.push(run);
                }
                Err(reason) => skipped.push(Skipped {
                    method: name.clone(),
                    path: path.display().to_string(),
                    reason,
                }),
            }
        }
        methods.push(MethodRuns { name, runs });
    }
    if methods.is_empty() {
        return Err(ReportError::NoRuns(dir.display().to_string()));
    }
    Ok(RunTree {
        dir: dir.to_path_buf(),
        methods,
        skipped,
        warnings,
    })
}

/// Why a run without a finished `summary.json` is not usable, from its `progress.json`.
fn unfinished_reason(dir: &Path) -> String {
    #[derive(Deserialize)]
    struct Progress {
        state: Option<String>,
        generation: Option<u64>,
        generations: Option<u64>,
        error: Option<String>,
    }
    let text = match fs::read_to_string(dir.join(files::PROGRESS)) {
        Ok(t) => t,
        Err(_) => return "not started or no summary.json / progress.json yet".into(),
    };
    match serde_json::from_str::<Progress>(&text) {
        Ok(p) => {
            let state = p.state.unwrap_or_else(|| "unknown state".into());
            let at = match (p.generation, p.generations) {
                (Some(g), Some(n)) => format!(" at generation {g}/{n}"),
                _ => String::new(),
            };
            let error = p.error.map(|e| format!(": {e}")).unwrap_or_default();
            format!("not finished ({state}{at}{error})")
        }
        Err(e) => format!("not finished (progress.json unreadable: {e})"),
    }
}

/// Loads one run folder; `Err` is the one-line reason to skip it. The curve and the final and
/// best fitness come from `evaluations.csv`; `summary.json` must say `finished: true` (its
/// `genome_len` is optional). Disagreements between the two files come back as warnings.
pub fn load_run(dir: &Path, index: u64) -> Result<(RunData, Vec<String>), String> {
    let summary_path = dir.join(files::SUMMARY);
    let text = match fs::read_to_string(&summary_path) {
        Ok(t) => t,
        Err(_) => return Err(unfinished_reason(dir)),
    };
    let summary: SummaryFile =
        serde_json::from_str(&text).map_err(|e| format!("summary.json unreadable: {e}"))?;
    if summary.finished != Some(true) {
        return Err(match summary.generations_done.zip(summary.generations) {
            Some((d, g)) => format!("not finished (summary.json: {d}/{g} generations)"),
            None => "not finished (summary.json: finished is not true)".into(),
        });
    }
    let (curve, best, evaluations, counts) = read_curve_counts(&dir.join(files::EVALUATIONS))?;
    let evals_at: Vec<u64> = counts
        .iter()
        .scan(0u64, |acc, &c| {
            *acc += c as u64;
            Some(*acc)
        })
        .collect();
    let final_mean = *curve.last().ok_or("evaluations.csv has no rows")?;
    let mut warnings = Vec::new();
    let name = dir.display();
    let differs = |a: f64, b: f64| (a - b).abs() > 1e-9 * a.abs().max(b.abs()).max(1.0);
    if let Some(done) = summary.generations_done
        && done != (curve.len() - 1) as u64
    {
        warnings.push(format!(
            "{name}: summary.json says {done} generations done, evaluations.csv has {}",
            curve.len() - 1
        ));
    }
    if let Some(f) = summary.final_mean
        && differs(f, final_mean)
    {
        warnings.push(format!(
            "{name}: summary.json final_mean {f} differs from evaluations.csv {final_mean}"
        ));
    }
    if let Some(b) = summary.best_so_far
        && differs(b, best)
    {
        warnings.push(format!(
            "{name}: summary.json best_so_far {b} differs from evaluations.csv {best}"
        ));
    }
    Ok((
        RunData {
            index,
            path: dir.to_path_buf(),
            seed: summary.seed,
            genome_len: summary.genome_len,
            active_genes: summary.active_genes,
            curve,
            evals_at,
            final_mean,
            best_so_far: best,
            evaluations,
            wall_s: summary
                .wall_s
                .or(summary.timing.as_ref().and_then(|t| t.wall_s)),
        },
        warnings,
    ))
}

/// Reads `evaluations.csv` (columns found by header name: `Generation`, `DistanceDifference`)
/// into the per-generation mean curve, the best fitness and the row count. Generations must
/// start at 0 and be contiguous and non-decreasing; `Err` is a one-line reason with the line
/// number.
pub fn read_curve(path: &Path) -> Result<(Vec<f64>, f64, usize), String> {
    read_curve_counts(path).map(|(c, b, r, _)| (c, b, r))
}

/// [`read_curve`] plus the number of evaluations in each generation.
pub fn read_curve_counts(path: &Path) -> Result<(Vec<f64>, f64, usize, Vec<usize>), String> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .map_err(|e| format!("evaluations.csv unreadable: {e}"))?;
    let headers = rdr
        .headers()
        .map_err(|e| format!("evaluations.csv header unreadable: {e}"))?
        .clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h.trim() == name)
            .ok_or_else(|| format!("evaluations.csv has no {name} column"))
    };
    let (gcol, fcol) = (col("Generation")?, col("DistanceDifference")?);
    let mut sums: Vec<(f64, usize)> = Vec::new();
    let mut best = f64::NEG_INFINITY;
    let mut rows = 0;
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2; // 1-based, after the header
        let rec = rec.map_err(|e| format!("evaluations.csv line {line}: {e}"))?;
        let field = |c: usize| rec.get(c).unwrap_or("").trim().to_string();
        let g: usize = field(gcol).parse().map_err(|_| {
            format!(
                "evaluations.csv line {line}: Generation {:?} is not a whole number",
                field(gcol)
            )
        })?;
        let f: f64 = field(fcol)
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| {
                format!(
                    "evaluations.csv line {line}: DistanceDifference {:?} is not a finite number",
                    field(fcol)
                )
            })?;
        if g == sums.len() {
            sums.push((0.0, 0));
        } else if g + 1 != sums.len() {
            return Err(format!(
                "evaluations.csv line {line}: generation {g} follows generation {} \
                 (expected {} or {})",
                sums.len() as i64 - 1,
                sums.len().saturating_sub(1),
                sums.len()
            ));
        }
        let last = sums.len() - 1;
        sums[last].0 += f;
        sums[last].1 += 1;
        best = best.max(f);
        rows += 1;
    }
    if rows == 0 {
        return Err("evaluations.csv has no rows".into());
    }
    Ok((
        sums.iter().map(|(s, n)| s / *n as f64).collect(),
        best,
        rows,
        sums.iter().map(|(_, n)| *n).collect(),
    ))
}
