//! `scope import authors`: the SCOPE authors' released run logs as run folders that
//! `scope report` (and `scope export`) read.
//!
//! The source is a folder of CSV files, one per run, in the authors' format
//! (SCOPE-reference.md §9): the header `Generation,Individual,DistanceDifference,StabilityRatio,
//! Fitness`; generation 0 holds the initial population (Individual 1–P), every later
//! generation its two children; `Fitness` equals `DistanceDifference`. The run's time stamp is
//! the `_YYMMDD_HHMMSS` at the end of the file name, optionally followed by a suffix
//! (`DCT-0_SC_DF_250526_194134 2.csv` is a run of its own, stamped 250526_194134).
//!
//! Each importable file becomes `OUT/<arm>/run-<i>/` with i in time-stamp order (ties by file
//! name), holding
//! - `evaluations.csv`: `Generation,Individual,DistanceDifference,evaluation` with Individual
//!   made 0-based (the authors' − 1), DistanceDifference = the authors' Fitness, and
//!   evaluation = the 1-based row number;
//! - `summary.json`: `finished: true`, `generations`, `generations_done` (both the last
//!   generation), `evaluations`, `final_mean` (mean of the last generation's rows),
//!   `best_so_far` (the largest Fitness), `method` (the arm), `source` (the file name),
//!   `stamp`, `genome_len` only if given (the logs do not record it), and no seed (nor do
//!   they).
//!
//! and `OUT/<arm>/import.json` lists every CSV file of the source with its stamp and whether it
//! was imported (as which run) or skipped, and why. A file that is empty, ragged, truncated
//! (no final line break, or a last generation with one child), non-numeric, of another format
//! (other columns), without a stamp, or whose generations do not start at 0 and follow each
//! other is skipped with its reason, never a panic.
//!
//! `latest: Some(n)` keeps only the n most recent importable files by stamp, the selection
//! the authors' statistics used (the 500 most recent of ~575 runs per method).

use std::fs;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::evolve::files;
use crate::io::write_atomic;

/// The header of the authors' run logs.
pub const AUTHORS_HEADER: [&str; 5] = [
    "Generation",
    "Individual",
    "DistanceDifference",
    "StabilityRatio",
    "Fitness",
];

/// The header of the `evaluations.csv` an import writes (the first columns of ours).
pub const IMPORTED_HEADER: [&str; 4] = [
    "Generation",
    "Individual",
    "DistanceDifference",
    "evaluation",
];

/// Children per generation after the initial population in the authors' steady-state GA.
pub const CHILDREN_PER_GENERATION: usize = 2;

/// Options of [`import_authors`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImportOptions {
    /// The arm (method folder) to create under the output folder; also the runs' `method`.
    pub arm: String,
    /// Keep only this many of the most recent importable files (by stamp).
    pub latest: Option<usize>,
    /// Genes per chromosome, written to each `summary.json` as `genome_len` if given.
    pub genes: Option<usize>,
}

/// What happened to one source file.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FileStatus {
    /// Written as `run-<i>`.
    Imported,
    /// Not importable; see the reason.
    Skipped,
    /// Importable, but older than the `latest` most recent.
    NotLatest,
}

/// One source file in `import.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileRecord {
    /// The file name.
    pub file: String,
    /// Its `YYMMDD_HHMMSS` stamp, if the name has one.
    pub stamp: Option<String>,
    /// Imported, skipped or not among the latest.
    pub status: FileStatus,
    /// The run index `i` of `run-<i>`, if imported.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub run: Option<u64>,
    /// Generations after the initial population, if the file is importable.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub generations: Option<u64>,
    /// Why it was not imported (one line).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// What [`import_authors`] did; also the content of `import.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImportReport {
    /// The source folder.
    pub source: String,
    /// The arm folder written (`OUT/<arm>`).
    pub arm_dir: PathBuf,
    /// The arm's name.
    pub arm: String,
    /// The `latest` option, if given.
    pub latest: Option<usize>,
    /// The `genes` option, if given.
    pub genes: Option<usize>,
    /// Files imported.
    pub imported: usize,
    /// Files skipped (not importable).
    pub skipped: usize,
    /// Importable files left out by `latest`.
    pub not_latest: usize,
    /// Every CSV file of the source, in stamp order (ties by name; unstamped last).
    pub files: Vec<FileRecord>,
}

/// Why an import failed as a whole.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// A folder or file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The arm name is not a plain folder name.
    #[error(
        "--arm {arm:?}: not a folder name (allowed: letters, digits, '-', '_' and '.', not \
         starting with '.')"
    )]
    BadArm {
        /// The name given.
        arm: String,
    },
    /// `latest` was 0.
    #[error("--latest 0: keep at least 1 file")]
    LatestZero,
    /// The arm folder already holds something.
    #[error(
        "{dir} already exists and is not empty; import into another --out or --arm, or remove it"
    )]
    NotEmpty {
        /// The arm folder.
        dir: String,
    },
    /// No file of the source could be imported.
    #[error("{src}: nothing to import: {why}")]
    Nothing {
        /// The source folder.
        src: String,
        /// What was found (and the first reason).
        why: String,
    },
}

/// One importable run log, parsed.
#[derive(Debug, Clone, PartialEq)]
struct RunLog {
    /// (generation, the authors' Individual, Fitness) per row.
    rows: Vec<(u64, u64, f64)>,
    generations: u64,
    final_mean: f64,
    best_so_far: f64,
}

/// The `YYMMDD_HHMMSS` stamp of an authors' file name: the last `_DDDDDD_DDDDDD` in the name
/// without `.csv`, not followed by another digit (a suffix such as ` 2` may follow), and a
/// valid date and time of day.
pub fn file_stamp(file_name: &str) -> Option<String> {
    let stem = file_name
        .strip_suffix(".csv")
        .or_else(|| file_name.strip_suffix(".CSV"))?;
    let b = stem.as_bytes();
    let digits = |r: std::ops::Range<usize>| b[r].iter().all(u8::is_ascii_digit);
    // `_` + 6 digits + `_` + 6 digits = 14 bytes, all ASCII, so slicing is on char boundaries.
    (0..b.len().saturating_sub(13)).rev().find_map(|i| {
        let ok = b[i] == b'_'
            && digits(i + 1..i + 7)
            && b[i + 7] == b'_'
            && digits(i + 8..i + 14)
            && b.get(i + 14).is_none_or(|c| !c.is_ascii_digit());
        if !ok {
            return None;
        }
        let s = &stem[i + 1..i + 14];
        let n = |r: std::ops::Range<usize>| s[r].parse::<u32>().unwrap_or(99);
        let valid = (1..=12).contains(&n(2..4))
            && (1..=31).contains(&n(4..6))
            && n(7..9) < 24
            && n(9..11) < 60
            && n(11..13) < 60;
        valid.then(|| s.to_string())
    })
}

/// Reads and checks one authors' run log; `Err` is the one-line reason to skip it.
fn parse_log(path: &Path) -> Result<RunLog, String> {
    let bytes = fs::read(path).map_err(|e| format!("unreadable: {e}"))?;
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err("empty file".into());
    }
    if bytes.last() != Some(&b'\n') {
        return Err("does not end with a line break (truncated?)".into());
    }
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(&bytes[..]);
    let header = rdr
        .headers()
        .map_err(|e| format!("header unreadable: {e}"))?
        .clone();
    let names: Vec<&str> = header
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}'))
        .collect();
    if names != AUTHORS_HEADER {
        return Err(format!(
            "not an authors' log: header {:?}, expected {:?}",
            names.join(","),
            AUTHORS_HEADER.join(",")
        ));
    }
    let mut rows = Vec::new();
    let mut last_count = 0usize;
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| format!("line {line}: {e}"))?;
        let at = |c: usize| rec.get(c).unwrap_or("");
        let whole = |c: usize| {
            at(c).parse::<u64>().map_err(|_| {
                format!(
                    "line {line}: {} {:?} is not a whole number",
                    AUTHORS_HEADER[c],
                    at(c)
                )
            })
        };
        let number = |c: usize| {
            at(c)
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "line {line}: {} {:?} is not a finite number",
                        AUTHORS_HEADER[c],
                        at(c)
                    )
                })
        };
        let (g, ind) = (whole(0)?, whole(1)?);
        let (dd, _stability, fit) = (number(2)?, number(3)?, number(4)?);
        if ind == 0 {
            return Err(format!(
                "line {line}: Individual 0 (the authors' numbering starts at 1)"
            ));
        }
        // Their Fitness is their distance; a file where they differ scores something else.
        if dd != fit {
            return Err(format!(
                "line {line}: Fitness {fit} differs from DistanceDifference {dd} (the released \
                 logs have them equal)"
            ));
        }
        let current = rows.last().map(|r: &(u64, u64, f64)| r.0);
        match current {
            None if g != 0 => {
                return Err(format!(
                    "line {line}: the first generation is {g}, expected 0"
                ));
            }
            Some(c) if g != c && g != c + 1 => {
                return Err(format!(
                    "line {line}: generation {g} follows generation {c} (expected {c} or {})",
                    c + 1
                ));
            }
            Some(c) if g == c + 1 && c > 0 && last_count != CHILDREN_PER_GENERATION => {
                return Err(format!(
                    "generation {c} has {last_count} rows, expected {CHILDREN_PER_GENERATION}"
                ));
            }
            _ => {}
        }
        last_count = if current == Some(g) {
            last_count + 1
        } else {
            1
        };
        if g > 0 && last_count > CHILDREN_PER_GENERATION {
            return Err(format!(
                "line {line}: generation {g} has more than {CHILDREN_PER_GENERATION} rows"
            ));
        }
        rows.push((g, ind, fit));
    }
    let Some(&(generations, _, _)) = rows.last() else {
        return Err("no rows after the header".into());
    };
    if generations > 0 && last_count != CHILDREN_PER_GENERATION {
        return Err(format!(
            "the last generation {generations} has {last_count} row(s), expected \
             {CHILDREN_PER_GENERATION} (truncated?)"
        ));
    }
    let last: Vec<f64> = rows
        .iter()
        .filter(|r| r.0 == generations)
        .map(|r| r.2)
        .collect();
    let final_mean = last.iter().sum::<f64>() / last.len() as f64;
    let best_so_far = rows.iter().map(|r| r.2).fold(f64::NEG_INFINITY, f64::max);
    Ok(RunLog {
        rows,
        generations,
        final_mean,
        best_so_far,
    })
}

fn valid_arm(arm: &str) -> bool {
    !arm.is_empty()
        && !arm.starts_with('.')
        && arm
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// Imports every `*.csv` authors' run log in `src` into `out/<arm>/run-<i>/` (see the module
/// docs), and writes `out/<arm>/import.json`. All files are written atomically, `import.json`
/// last. Errors: a bad arm name, `latest` of 0, an unreadable `src`, an arm folder that already
/// holds something, nothing importable, or a failed write.
pub fn import_authors(
    src: &Path,
    out: &Path,
    opts: &ImportOptions,
) -> Result<ImportReport, ImportError> {
    if !valid_arm(&opts.arm) {
        return Err(ImportError::BadArm {
            arm: opts.arm.clone(),
        });
    }
    if opts.latest == Some(0) {
        return Err(ImportError::LatestZero);
    }
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| ImportError::Io { path, source }
    };
    let arm_dir = out.join(&opts.arm);
    if fs::read_dir(&arm_dir).is_ok_and(|mut d| d.next().is_some()) {
        return Err(ImportError::NotEmpty {
            dir: arm_dir.display().to_string(),
        });
    }
    let mut names = Vec::new();
    for entry in fs::read_dir(src).map_err(io(src))? {
        let entry = entry.map_err(io(src))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_csv = name.to_ascii_lowercase().ends_with(".csv") && !name.starts_with('.');
        if is_csv && entry.path().is_file() {
            names.push(name);
        }
    }
    // Stamp order, ties by name; unstamped files (skipped) last.
    let mut files: Vec<(Option<String>, String)> =
        names.into_iter().map(|n| (file_stamp(&n), n)).collect();
    files.sort_by(|a, b| (a.0.is_none(), &a.0, &a.1).cmp(&(b.0.is_none(), &b.0, &b.1)));

    let mut records = Vec::new();
    let mut logs: Vec<(usize, RunLog)> = Vec::new();
    for (stamp, name) in &files {
        let parsed = match stamp {
            None => Err("no _YYMMDD_HHMMSS time stamp at the end of the file name".to_string()),
            Some(_) => parse_log(&src.join(name)),
        };
        let (status, generations, reason) = match parsed {
            Ok(log) => {
                let g = log.generations;
                logs.push((records.len(), log));
                (FileStatus::Imported, Some(g), None)
            }
            Err(why) => (FileStatus::Skipped, None, Some(why)),
        };
        records.push(FileRecord {
            file: name.clone(),
            stamp: stamp.clone(),
            status,
            run: None,
            generations,
            reason,
        });
    }
    if let Some(n) = opts.latest
        && logs.len() > n
    {
        // `logs` is in stamp order, so the most recent are at the end.
        let older = logs.len() - n;
        for (rec, _) in logs.drain(..older) {
            records[rec].status = FileStatus::NotLatest;
            records[rec].reason = Some(format!("not among the {n} most recent (--latest {n})"));
        }
    }
    if logs.is_empty() {
        let why = match records.iter().find(|r| r.status == FileStatus::Skipped) {
            None => "no *.csv file".to_string(),
            Some(r) => format!(
                "all {} *.csv file(s) skipped, the first ({}): {}",
                records.len(),
                r.file,
                r.reason.as_deref().unwrap_or("")
            ),
        };
        return Err(ImportError::Nothing {
            src: src.display().to_string(),
            why,
        });
    }
    for (i, (rec, log)) in logs.iter().enumerate() {
        let record = &mut records[*rec];
        record.run = Some(i as u64);
        let dir = arm_dir.join(format!("run-{i}"));
        fs::create_dir_all(&dir).map_err(io(&dir))?;
        write_run(&dir, log, record, opts)?;
    }
    let count = |s: FileStatus| records.iter().filter(|r| r.status == s).count();
    let report = ImportReport {
        source: src.display().to_string(),
        arm_dir: arm_dir.clone(),
        arm: opts.arm.clone(),
        latest: opts.latest,
        genes: opts.genes,
        imported: count(FileStatus::Imported),
        skipped: count(FileStatus::Skipped),
        not_latest: count(FileStatus::NotLatest),
        files: records,
    };
    let path = arm_dir.join("import.json");
    write_atomic(&path, &json_bytes(&report)).map_err(io(&path))?;
    Ok(report)
}

fn json_bytes<T: Serialize>(v: &T) -> Vec<u8> {
    // Plain data of our own always serialises; an empty object is a safe fallback.
    let mut s = serde_json::to_vec_pretty(v).unwrap_or_else(|_| b"{}".to_vec());
    s.push(b'\n');
    s
}

/// Writes one run folder: `evaluations.csv`, then `summary.json` (which marks it finished).
fn write_run(
    dir: &Path,
    log: &RunLog,
    record: &FileRecord,
    opts: &ImportOptions,
) -> Result<(), ImportError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| ImportError::Io { path, source }
    };
    let csv_path = dir.join(files::EVALUATIONS);
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| ImportError::Io {
        path: csv_path.display().to_string(),
        source: std::io::Error::other(e.to_string()),
    };
    w.write_record(IMPORTED_HEADER).map_err(csv_err)?;
    for (k, &(g, ind, fit)) in log.rows.iter().enumerate() {
        w.write_record([
            g.to_string(),
            (ind - 1).to_string(),
            fit.to_string(),
            (k + 1).to_string(),
        ])
        .map_err(csv_err)?;
    }
    let bytes = w.into_inner().map_err(|e| ImportError::Io {
        path: csv_path.display().to_string(),
        source: std::io::Error::other(e.to_string()),
    })?;
    write_atomic(&csv_path, &bytes).map_err(io(&csv_path))?;
    let mut summary = serde_json::json!({
        "method": opts.arm,
        "finished": true,
        "generations": log.generations,
        "generations_done": log.generations,
        "evaluations": log.rows.len(),
        "final_mean": log.final_mean,
        "best_so_far": log.best_so_far,
        "source": record.file,
        "stamp": record.stamp,
        "imported_by": format!("scope import authors {}", env!("CARGO_PKG_VERSION")),
    });
    if let Some(g) = opts.genes {
        summary["genome_len"] = g.into();
    }
    let path = dir.join(files::SUMMARY);
    write_atomic(&path, &json_bytes(&summary)).map_err(io(&path))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_from_file_names() {
        assert_eq!(
            file_stamp("DCT-0_SC_DF_250524_023546.csv").as_deref(),
            Some("250524_023546")
        );
        assert_eq!(
            file_stamp("DCT-0_SC_DF_250526_194134 2.csv").as_deref(),
            Some("250526_194134")
        );
        assert_eq!(file_stamp("run.csv"), None);
        assert_eq!(file_stamp("x_250524_0235461.csv"), None, "7 digits");
        assert_eq!(file_stamp("x_251324_023546.csv"), None, "month 13");
        assert_eq!(file_stamp("x_250524_023546.txt"), None);
        assert_eq!(
            file_stamp("_250524_023546.csv").as_deref(),
            Some("250524_023546")
        );
        assert_eq!(
            file_stamp("é_250524_023546.csv").as_deref(),
            Some("250524_023546")
        );
    }

    #[test]
    fn arm_names_are_plain_folder_names() {
        assert!(valid_arm("scope-authors_v1.2"));
        for bad in ["", ".", "..", ".hidden", "a/b", "a b", "ä"] {
            assert!(!valid_arm(bad), "{bad}");
        }
    }

    fn log(text: &str) -> Result<RunLog, String> {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x_250101_000000.csv");
        fs::write(&p, text).unwrap();
        parse_log(&p)
    }

    const HEAD: &str = "Generation,Individual,DistanceDifference,StabilityRatio,Fitness\n";

    #[test]
    fn a_small_log_parses_with_its_final_mean_and_best() {
        let text =
            format!("{HEAD}0,1,0.5,0,0.5\r\n0,2,3.0,0,3.0\r\n1,2,1.0,0.1,1.0\r\n1,1,2.0,0,2.0\r\n");
        let l = log(&text).unwrap();
        assert_eq!(l.generations, 1);
        assert_eq!(l.final_mean, 1.5);
        assert_eq!(l.best_so_far, 3.0);
        assert_eq!(l.rows[2], (1, 2, 1.0));
    }

    #[test]
    fn broken_logs_give_their_reason() {
        let cases = [
            ("", "empty"),
            (&format!("{HEAD}0,1,0.5,0,0.5") as &str, "line break"),
            (&format!("{HEAD}0,1,0.5,0\n"), "line 2"),
            (&format!("{HEAD}0,1,abc,0,abc\n"), "not a finite number"),
            ("a,b\n1,2\n", "not an authors' log"),
            (&format!("{HEAD}1,1,0.5,0,0.5\n"), "expected 0"),
            (
                &format!("{HEAD}0,1,0.5,0,0.5\n2,1,0.5,0,0.5\n"),
                "follows generation 0",
            ),
            (
                &format!("{HEAD}0,1,0.5,0,0.5\n1,1,0.5,0,0.5\n"),
                "truncated",
            ),
            (
                &format!("{HEAD}0,1,0.5,0,0.5\n1,1,0.5,0,0.5\n2,1,0.5,0,0.5\n"),
                "generation 1 has 1 rows",
            ),
            (&format!("{HEAD}0,1,0.5,0,0.6\n"), "differs"),
            (&format!("{HEAD}0,0,0.5,0,0.5\n"), "Individual 0"),
            (HEAD, "no rows"),
        ];
        for (text, want) in cases {
            let err = log(text).unwrap_err();
            assert!(err.contains(want), "{text:?}: {err}");
            assert!(!err.contains('\n'), "{err}");
        }
    }
}
