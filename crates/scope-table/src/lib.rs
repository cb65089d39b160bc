//! A run folder or a run tree as one tidy Arrow table: every evaluation with its arm, run and
//! seed. `scope export` writes it as Parquet or CSV; Python's `scope.load_runs` hands it to
//! pyarrow through the Arrow C data interface, without a Python object per row.
//!
//! Three layouts are read ([`load`]):
//! - a **run folder** (it holds `evaluations.csv`, as `scope evolve --out DIR` writes it): one
//!   run; its arm is the parent folder's name and its run the `i` of `run-<i>` if the folder is
//!   named so, else the arm is the folder's own name and the run 0;
//! - an **arm folder** (it holds `run-<i>/` folders): one arm, named after the folder;
//! - a **run tree** `DIR/<arm>/run-<i>/` (`scope compare`, `scope experiment run`): an arm is
//!   any sub-folder holding at least one `run-<i>` folder.
//!
//! One row per row of each run's `evaluations.csv`, **unfinished runs included** (a run that is
//! still writing gives its rows up to its last complete line). Columns, in order:
//!
//! | column | type | from |
//! |---|---|---|
//! | `arm` | Utf8 | the arm (above) |
//! | `run` | UInt32 | the run (above) |
//! | `seed` | UInt64, nullable | `summary.json` `seed`, else `config.toml` `[run] seed` |
//! | `generation` | UInt64 | the CSV's `Generation` |
//! | `individual` | UInt64 | the CSV's `Individual` |
//! | `evaluation` | UInt64 | the CSV's `evaluation`, or the 1-based row number within the run if the CSV has no such column |
//! | `fitness` | Float64 | the CSV's `DistanceDifference` |
//!
//! then every other column of `evaluations.csv` under its own name (prefixed `csv_` if the name
//! is one of the seven above), in order of first appearance over the runs, typed over all runs
//! together: Boolean for the engine's flag columns ([`FLAG_COLUMNS`], `tipped_over`) if every
//! non-empty value is 0 or 1, else Int64 if every non-empty value is an integer, else Float64 if every non-empty value
//! is a number, else Utf8; all nullable, an empty cell (or a run without the column) is null.
//!
//! A run that cannot be read (no or unreadable `evaluations.csv`, missing required columns, a
//! ragged row, a non-numeric required value, no rows) is skipped and listed in
//! [`Table::skipped`]; it is an error only if nothing at all could be read. Each run is one
//! [`RecordBatch`] of the table's schema. The columns are typed over all runs before any is
//! built, so every run's CSV text is read first (once: both passes see the same rows) and
//! freed as its batch is built; peak memory is about the CSV text plus the table.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::builder::{BooleanBuilder, Float64Builder, Int64Builder, StringBuilder};
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array};
use arrow_schema::{ArrowError, DataType, Field, Schema, SchemaRef};
use serde::Deserialize;

use scope_run::run_folder::files;

/// The type of a column of `evaluations.csv` beyond the seven fixed ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ColumnType {
    /// One of the engine's flag columns ([`FLAG_COLUMNS`]) whose every non-empty value is 0 or 1.
    Boolean,
    /// Every non-empty value is an integer (i64).
    Int64,
    /// Every non-empty value is a number (f64), not all integers.
    Float64,
    /// Anything else, or a column with no non-empty value at all.
    Utf8,
}

impl ColumnType {
    /// The Arrow type of the column.
    pub fn arrow(self) -> DataType {
        match self {
            ColumnType::Boolean => DataType::Boolean,
            ColumnType::Int64 => DataType::Int64,
            ColumnType::Float64 => DataType::Float64,
            ColumnType::Utf8 => DataType::Utf8,
        }
    }
}

/// The seven columns every table starts with, in order.
pub const FIXED_COLUMNS: [&str; 7] = [
    "arm",
    "run",
    "seed",
    "generation",
    "individual",
    "evaluation",
    "fitness",
];

/// The engine's yes/no columns of `evaluations.csv`, written as 0/1: Boolean in the table when
/// every non-empty value is 0 or 1 (else typed like any other column).
pub const FLAG_COLUMNS: [&str; 1] = ["tipped_over"];

/// A run folder that was not read, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedRun {
    /// The run folder.
    pub path: PathBuf,
    /// Why (one line).
    pub reason: String,
}

/// Every evaluation of the runs found, one batch per run, all of [`Table::schema`].
#[derive(Debug, Clone)]
pub struct Table {
    /// The columns (module docs).
    pub schema: SchemaRef,
    /// One batch per run read, in order (arms by name, runs by index).
    pub batches: Vec<RecordBatch>,
    /// Arms with at least one run read.
    pub arms: usize,
    /// The columns after the seven [`FIXED_COLUMNS`], with their types.
    pub extra_columns: Vec<(String, ColumnType)>,
    /// Run folders left out (warn about each).
    pub skipped: Vec<SkippedRun>,
    /// Runs read with a remark, e.g. an incomplete last line that was dropped.
    pub notes: Vec<String>,
}

impl Table {
    /// Runs read.
    pub fn runs(&self) -> usize {
        self.batches.len()
    }

    /// Rows over all runs.
    pub fn rows(&self) -> usize {
        self.batches.iter().map(RecordBatch::num_rows).sum()
    }
}

/// Why nothing could be read.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The folder could not be listed.
    #[error("{path}: {source}")]
    Io {
        /// The folder.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A run's columns did not form a batch of the table's schema (a bug: they are built to it).
    #[error("{run}: building its table failed: {why}")]
    Build {
        /// The arm and run.
        run: String,
        /// What Arrow said.
        why: String,
    },
    /// No run of the folder could be read.
    #[error("{dir}: nothing to read: {why}")]
    Nothing {
        /// The folder given.
        dir: String,
        /// Why (what was found, the first skip reason).
        why: String,
    },
}

/// A run folder found.
struct RunDir {
    arm: String,
    run: u32,
    path: PathBuf,
}

/// A readable run: its CSV text (read once, so both passes see the same rows) and where the
/// columns are.
struct Scanned {
    arm: String,
    run: u32,
    seed: Option<u64>,
    text: Vec<u8>,
    rows: usize,
    generation: usize,
    individual: usize,
    fitness: usize,
    evaluation: Option<usize>,
    /// (CSV column, index into the table's extra columns).
    extras: Vec<(usize, usize)>,
}

/// The kind of one value, ordered so that the column type is the maximum over its values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Empty,
    /// 0 or 1.
    Bit,
    Int,
    Float,
    Text,
}

fn kind_of(s: &str) -> Kind {
    if s.is_empty() {
        Kind::Empty
    } else if s == "0" || s == "1" {
        Kind::Bit
    } else if s.parse::<i64>().is_ok() {
        Kind::Int
    } else if s.parse::<f64>().is_ok() {
        Kind::Float
    } else {
        Kind::Text
    }
}

fn column_type(name: &str, k: Kind) -> ColumnType {
    match k {
        Kind::Bit if FLAG_COLUMNS.contains(&name) => ColumnType::Boolean,
        Kind::Bit | Kind::Int => ColumnType::Int64,
        Kind::Float => ColumnType::Float64,
        // A column with no value at all has nothing to be a number.
        Kind::Empty | Kind::Text => ColumnType::Utf8,
    }
}

/// Reads every evaluation of every run under `dir` (a run folder, an arm folder or a run tree;
/// module docs). Unreadable runs are skipped and listed; the error cases are an unreadable
/// `dir` and no readable row at all.
pub fn load(dir: &Path) -> Result<Table, TableError> {
    let run_dirs = find_runs(dir)?;
    let mut skipped = Vec::new();
    let mut notes = Vec::new();
    let mut extra_names: Vec<String> = Vec::new();
    let mut extra_kinds: Vec<Kind> = Vec::new();
    let mut scanned = Vec::new();
    for rd in run_dirs {
        match scan_run(&rd, &mut notes) {
            Ok((mut s, kinds)) => {
                // Only now, with the whole run read, do its columns count towards the types.
                for ((_, slot), (name, kind)) in s.extras.iter_mut().zip(kinds) {
                    *slot = match extra_names.iter().position(|n| *n == name) {
                        Some(i) => {
                            extra_kinds[i] = extra_kinds[i].max(kind);
                            i
                        }
                        None => {
                            extra_names.push(name);
                            extra_kinds.push(kind);
                            extra_names.len() - 1
                        }
                    };
                }
                scanned.push(s);
            }
            Err(reason) => skipped.push(SkippedRun {
                path: rd.path,
                reason,
            }),
        }
    }
    if scanned.is_empty() {
        let why = match skipped.first() {
            None => "no evaluations.csv here, no run-<i> folder, and no arm folder holding one"
                .to_string(),
            Some(s) => format!(
                "all {} run folder(s) skipped, the first ({}): {}",
                skipped.len(),
                s.path.display(),
                s.reason
            ),
        };
        return Err(TableError::Nothing {
            dir: dir.display().to_string(),
            why,
        });
    }
    let types: Vec<ColumnType> = extra_names
        .iter()
        .zip(&extra_kinds)
        .map(|(n, &k)| column_type(n, k))
        .collect();
    let schema = schema(&extra_names, &types);
    let mut batches = Vec::with_capacity(scanned.len());
    for s in scanned.iter_mut() {
        let b = batch(s, &schema, &types).map_err(|e| TableError::Build {
            run: format!("{}/run-{}", s.arm, s.run),
            why: e.to_string(),
        })?;
        batches.push(b);
        // The text has been parsed; keep only one run's at a time.
        s.text = Vec::new();
    }
    let mut arms: Vec<&str> = scanned.iter().map(|s| s.arm.as_str()).collect();
    arms.dedup();
    Ok(Table {
        schema,
        arms: arms.len(),
        batches,
        extra_columns: extra_names.into_iter().zip(types).collect(),
        skipped,
        notes,
    })
}

fn run_index(name: &str) -> Option<u32> {
    name.strip_prefix("run-")
        .and_then(|s| s.parse::<u32>().ok())
}

/// A folder's name (`.` and `..` by what they resolve to).
fn folder_name(p: &Path) -> String {
    last_name(&fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf()))
}

/// A path's last component as it is (`run` if it has none).
fn last_name(p: &Path) -> String {
    p.file_name()
        .map_or_else(|| "run".to_string(), |n| n.to_string_lossy().into_owned())
}

/// The `run-<i>` folders directly under `dir`, by index.
fn run_folders(dir: &Path) -> Result<Vec<(u32, PathBuf)>, TableError> {
    let mut runs = Vec::new();
    for entry in fs::read_dir(dir).map_err(io(dir))? {
        let entry = entry.map_err(io(dir))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if let Some(i) = run_index(&name)
            && entry.path().is_dir()
        {
            runs.push((i, entry.path()));
        }
    }
    runs.sort();
    Ok(runs)
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> TableError + '_ {
    move |source| TableError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// The run folders of `dir`: itself (a run folder), its `run-<i>/` (an arm folder), or every
/// `<arm>/run-<i>/` (a run tree), arms by name, runs by index.
fn find_runs(dir: &Path) -> Result<Vec<RunDir>, TableError> {
    if dir.join(files::EVALUATIONS).is_file() {
        // `.` and `..` have no name of their own: name the folder by what it resolves to.
        let full = fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
        let own = last_name(&full);
        let (arm, run) = match run_index(&own) {
            Some(i) => (full.parent().map_or_else(|| "run".into(), last_name), i),
            None => (own, 0),
        };
        return Ok(vec![RunDir {
            arm,
            run,
            path: dir.to_path_buf(),
        }]);
    }
    let direct = run_folders(dir)?;
    if !direct.is_empty() {
        let arm = folder_name(dir);
        return Ok(direct
            .into_iter()
            .map(|(run, path)| RunDir {
                arm: arm.clone(),
                run,
                path,
            })
            .collect());
    }
    let mut arms = Vec::new();
    for entry in fs::read_dir(dir).map_err(io(dir))? {
        let entry = entry.map_err(io(dir))?;
        if entry.path().is_dir() {
            arms.push((
                entry.file_name().to_string_lossy().into_owned(),
                entry.path(),
            ));
        }
    }
    arms.sort();
    let mut out = Vec::new();
    for (arm, adir) in arms {
        out.extend(run_folders(&adir)?.into_iter().map(|(run, path)| RunDir {
            arm: arm.clone(),
            run,
            path,
        }));
    }
    Ok(out)
}

/// The run's seed: `summary.json` `seed`, else `config.toml` `[run] seed`, else none.
fn run_seed(dir: &Path) -> Option<u64> {
    #[derive(Deserialize)]
    struct Summary {
        seed: Option<u64>,
    }
    let from_summary = fs::read_to_string(dir.join(files::SUMMARY))
        .ok()
        .and_then(|t| serde_json::from_str::<Summary>(&t).ok())
        .and_then(|s| s.seed);
    from_summary.or_else(|| {
        let text = fs::read_to_string(dir.join(files::CONFIG)).ok()?;
        let v: toml::Table = text.parse().ok()?;
        u64::try_from(v.get("run")?.get("seed")?.as_integer()?).ok()
    })
}

fn csv_reader(text: &[u8]) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(text)
}

/// Reads and checks one run; `Err` is the one-line reason to skip it. Returns the run and, per
/// extra column, its table name and kind over this run.
fn scan_run(
    rd: &RunDir,
    notes: &mut Vec<String>,
) -> Result<(Scanned, Vec<(String, Kind)>), String> {
    let path = rd.path.join(files::EVALUATIONS);
    let mut text = match fs::read(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err("no evaluations.csv (not started?)".into());
        }
        Err(e) => return Err(format!("evaluations.csv unreadable: {e}")),
    };
    // A running run appends through a buffer, so its last line may be cut mid-record: a last
    // line without a line ending is dropped if it does not parse (below).
    let tail_start = if text.last() == Some(&b'\n') {
        text.len()
    } else {
        text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1)
    };
    let mut rdr = csv_reader(&text);
    let headers = rdr
        .headers()
        .map_err(|e| format!("evaluations.csv header unreadable: {e}"))?
        .clone();
    let names: Vec<&str> = headers.iter().collect();
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(format!("evaluations.csv has the column {n:?} twice"));
        }
    }
    let col = |name: &str| names.iter().position(|h| *h == name);
    let need =
        |name: &str| col(name).ok_or_else(|| format!("evaluations.csv has no {name} column"));
    let (generation, individual, fitness) = (
        need("Generation")?,
        need("Individual")?,
        need("DistanceDifference")?,
    );
    let evaluation = col("evaluation");
    let fixed = [
        Some(generation),
        Some(individual),
        Some(fitness),
        evaluation,
    ];
    let extra_cols: Vec<usize> = (0..names.len())
        .filter(|c| !fixed.contains(&Some(*c)))
        .collect();
    let mut kinds = vec![Kind::Empty; extra_cols.len()];
    let mut rows = 0;
    let mut end = text.len();
    let mut record = csv::StringRecord::new();
    loop {
        let line = rows + 2; // 1-based, after the header
        // Where this record starts: the reader stands just past the previous one.
        let start = rdr.position().byte() as usize;
        let checked = match rdr.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => check_row(&record, generation, individual, fitness, evaluation),
            Err(e) => Err(e.to_string()),
        };
        if let Err(reason) = checked {
            if tail_start < text.len() && start >= tail_start {
                notes.push(format!(
                    "{}: dropped the incomplete last line {line} of evaluations.csv (run still \
                     writing?)",
                    rd.path.display()
                ));
                end = tail_start;
                break;
            }
            return Err(format!("evaluations.csv line {line}: {reason}"));
        }
        for (k, &c) in kinds.iter_mut().zip(&extra_cols) {
            *k = (*k).max(kind_of(record.get(c).unwrap_or("")));
        }
        rows += 1;
    }
    if rows == 0 {
        return Err("evaluations.csv has no rows yet".into());
    }
    drop(rdr);
    text.truncate(end);
    let extras = extra_cols
        .iter()
        .zip(kinds)
        .map(|(&c, k)| {
            let name = names[c];
            let name = if FIXED_COLUMNS.contains(&name) {
                format!("csv_{name}")
            } else {
                name.to_string()
            };
            (name, k)
        })
        .collect();
    Ok((
        Scanned {
            arm: rd.arm.clone(),
            run: rd.run,
            seed: run_seed(&rd.path),
            text,
            rows,
            generation,
            individual,
            fitness,
            evaluation,
            extras: extra_cols.iter().map(|&c| (c, usize::MAX)).collect(),
        },
        extras,
    ))
}

/// Checks the required values of one row.
fn check_row(
    r: &csv::StringRecord,
    generation: usize,
    individual: usize,
    fitness: usize,
    evaluation: Option<usize>,
) -> Result<(), String> {
    let field = |c: usize| r.get(c).unwrap_or("");
    for (name, c) in [("Generation", generation), ("Individual", individual)]
        .into_iter()
        .chain(evaluation.map(|c| ("evaluation", c)))
    {
        if field(c).parse::<u64>().is_err() {
            return Err(format!(
                "{name} {:?} is not a non-negative whole number",
                field(c)
            ));
        }
    }
    if field(fitness).parse::<f64>().is_err() {
        return Err(format!(
            "DistanceDifference {:?} is not a number",
            field(fitness)
        ));
    }
    Ok(())
}

/// One extra column being built, typed by the column's type over all runs.
enum Builder {
    Bool(BooleanBuilder),
    Int(Int64Builder),
    Float(Float64Builder),
    Text(StringBuilder),
}

impl Builder {
    fn new(ty: ColumnType, rows: usize) -> Builder {
        match ty {
            ColumnType::Boolean => Builder::Bool(BooleanBuilder::with_capacity(rows)),
            ColumnType::Int64 => Builder::Int(Int64Builder::with_capacity(rows)),
            ColumnType::Float64 => Builder::Float(Float64Builder::with_capacity(rows)),
            ColumnType::Utf8 => Builder::Text(StringBuilder::with_capacity(rows, 8 * rows)),
        }
    }

    /// Appends one cell; an empty cell (or one that does not parse, which [`scan_run`]'s typing
    /// rules out) is null.
    fn push(&mut self, v: Option<&str>) {
        let v = v.filter(|t| !t.is_empty());
        match self {
            Builder::Bool(b) => b.append_option(v.map(|t| t == "1")),
            Builder::Int(b) => b.append_option(v.and_then(|t| t.parse().ok())),
            Builder::Float(b) => b.append_option(v.and_then(|t| t.parse().ok())),
            Builder::Text(b) => b.append_option(v),
        }
    }

    fn finish(self) -> ArrayRef {
        match self {
            Builder::Bool(mut b) => Arc::new(b.finish()),
            Builder::Int(mut b) => Arc::new(b.finish()),
            Builder::Float(mut b) => Arc::new(b.finish()),
            Builder::Text(mut b) => Arc::new(b.finish()),
        }
    }
}

/// One scanned run as a batch of `schema`; every value was checked by [`scan_run`], so a
/// failed parse here cannot happen and would give a null / 0 rather than a panic.
fn batch(s: &Scanned, schema: &SchemaRef, types: &[ColumnType]) -> Result<RecordBatch, ArrowError> {
    let n = s.rows;
    let mut generation: Vec<u64> = Vec::with_capacity(n);
    let mut individual: Vec<u64> = Vec::with_capacity(n);
    let mut evaluation: Vec<u64> = Vec::with_capacity(n);
    let mut fitness: Vec<f64> = Vec::with_capacity(n);
    let mut extras: Vec<Builder> = types.iter().map(|&t| Builder::new(t, n)).collect();
    let mut present = vec![None; types.len()];
    for &(c, slot) in &s.extras {
        present[slot] = Some(c);
    }
    let mut rdr = csv_reader(&s.text);
    let mut rec = csv::StringRecord::new();
    let mut i = 0;
    while i < n && rdr.read_record(&mut rec).unwrap_or(false) {
        let field = |c: usize| rec.get(c).unwrap_or("");
        generation.push(field(s.generation).parse().unwrap_or_default());
        individual.push(field(s.individual).parse().unwrap_or_default());
        evaluation.push(match s.evaluation {
            Some(c) => field(c).parse().unwrap_or_default(),
            None => i as u64 + 1,
        });
        fitness.push(field(s.fitness).parse().unwrap_or(f64::NAN));
        for (b, c) in extras.iter_mut().zip(&present) {
            b.push(c.map(field));
        }
        i += 1;
    }
    let n = generation.len();
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from(vec![s.arm.as_str(); n])),
        Arc::new(UInt32Array::from(vec![s.run; n])),
        Arc::new(UInt64Array::from(vec![s.seed; n])),
        Arc::new(UInt64Array::from(generation)),
        Arc::new(UInt64Array::from(individual)),
        Arc::new(UInt64Array::from(evaluation)),
        Arc::new(Float64Array::from(fitness)),
    ];
    cols.extend(extras.into_iter().map(Builder::finish));
    RecordBatch::try_new(schema.clone(), cols)
}

/// The table's Arrow schema.
fn schema(extra_names: &[String], types: &[ColumnType]) -> SchemaRef {
    let mut fields = vec![
        Field::new("arm", DataType::Utf8, false),
        Field::new("run", DataType::UInt32, false),
        Field::new("seed", DataType::UInt64, true),
        Field::new("generation", DataType::UInt64, false),
        Field::new("individual", DataType::UInt64, false),
        Field::new("evaluation", DataType::UInt64, false),
        Field::new("fitness", DataType::Float64, false),
    ];
    fields.extend(
        extra_names
            .iter()
            .zip(types)
            .map(|(n, t)| Field::new(n, t.arrow(), true)),
    );
    Arc::new(Schema::new(fields))
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::Array;
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float64Type, Int64Type, UInt32Type, UInt64Type};

    #[test]
    fn kinds_widen_int_to_float_to_text() {
        assert_eq!(kind_of(""), Kind::Empty);
        assert_eq!(kind_of("-3"), Kind::Int);
        assert_eq!(
            (kind_of("0"), kind_of("1"), kind_of("2")),
            (Kind::Bit, Kind::Bit, Kind::Int)
        );
        assert_eq!(column_type("tipped_over", Kind::Bit), ColumnType::Boolean);
        assert_eq!(column_type("tipped_over", Kind::Int), ColumnType::Int64);
        assert_eq!(column_type("rate_clamps", Kind::Bit), ColumnType::Int64);
        assert_eq!(kind_of("0.5"), Kind::Float);
        assert_eq!(kind_of("1e3"), Kind::Float);
        assert_eq!(kind_of("false"), Kind::Text);
        assert_eq!(
            column_type("x", Kind::Int.max(Kind::Float)),
            ColumnType::Float64
        );
        assert_eq!(
            column_type("x", Kind::Float.max(Kind::Text)),
            ColumnType::Utf8
        );
        assert_eq!(column_type("x", Kind::Empty), ColumnType::Utf8);
    }

    #[test]
    fn partial_last_line_of_a_running_run_is_dropped_but_a_complete_one_is_kept() {
        let tmp = tempfile::tempdir().unwrap();
        let run = tmp.path().join("a").join("run-0");
        fs::create_dir_all(&run).unwrap();
        let rd = RunDir {
            arm: "a".into(),
            run: 0,
            path: run.clone(),
        };
        let head = "Generation,Individual,DistanceDifference,x\n0,0,1.5,7\n0,1,2.5,8\n";
        // Cut mid-record, no line ending: dropped with a note.
        fs::write(run.join("evaluations.csv"), format!("{head}1,0,3")).unwrap();
        let mut notes = Vec::new();
        let (s, _) = scan_run(&rd, &mut notes).unwrap();
        assert_eq!(s.rows, 2);
        assert_eq!(notes.len(), 1, "{notes:?}");
        // Complete but without a final newline: kept, no note.
        fs::write(run.join("evaluations.csv"), format!("{head}1,0,3.5,9")).unwrap();
        let mut notes = Vec::new();
        let (s, _) = scan_run(&rd, &mut notes).unwrap();
        assert_eq!((s.rows, notes.len()), (3, 0));
        // The same broken line in the middle is a reason to skip the run.
        fs::write(
            run.join("evaluations.csv"),
            format!("{head}1,0,3\n1,1,4,5\n"),
        )
        .unwrap();
        let err = scan_run(&rd, &mut Vec::new()).err().unwrap();
        assert!(err.contains("line 4"), "{err}");
    }

    /// (arm, run, generation, fitness) of every row, in table order.
    fn rows(t: &Table) -> Vec<(String, u32, u64, f64)> {
        let mut out = Vec::new();
        for b in &t.batches {
            let arm = b.column(0).as_string::<i32>();
            let run = b.column(1).as_primitive::<UInt32Type>();
            let g = b.column(3).as_primitive::<UInt64Type>();
            let f = b.column(6).as_primitive::<Float64Type>();
            for i in 0..b.num_rows() {
                out.push((
                    arm.value(i).to_string(),
                    run.value(i),
                    g.value(i),
                    f.value(i),
                ));
            }
        }
        out
    }

    fn write_run(dir: &Path, csv: &str, seed: Option<u64>) {
        fs::create_dir_all(dir).unwrap();
        fs::write(dir.join("evaluations.csv"), csv).unwrap();
        if let Some(s) = seed {
            fs::write(dir.join("summary.json"), format!("{{\"seed\": {s}}}")).unwrap();
        }
    }

    #[test]
    fn a_run_folder_an_arm_folder_and_a_tree_give_the_same_rows_under_their_names() {
        let tmp = tempfile::tempdir().unwrap();
        let tree = tmp.path().join("tree");
        let a = "Generation,Individual,DistanceDifference\n0,0,1.5\n1,0,2.5\n";
        let b = "Generation,Individual,DistanceDifference\n0,0,-0.5\n";
        write_run(&tree.join("scope/run-0"), a, Some(7));
        write_run(&tree.join("scope/run-2"), b, None);
        write_run(&tree.join("raw/run-1"), b, Some(9));
        let whole = load(&tree).unwrap();
        assert_eq!(
            rows(&whole),
            [
                ("raw".into(), 1, 0, -0.5),
                ("scope".into(), 0, 0, 1.5),
                ("scope".into(), 0, 1, 2.5),
                ("scope".into(), 2, 0, -0.5),
            ]
        );
        assert_eq!((whole.arms, whole.runs(), whole.rows()), (2, 3, 4));
        // The arm folder alone: its runs, named after it.
        let arm = load(&tree.join("scope")).unwrap();
        assert_eq!(rows(&arm), rows(&whole)[1..]);
        // One run-<i> folder: its arm is the parent's name, its run the index.
        let one = load(&tree.join("scope/run-2")).unwrap();
        assert_eq!(rows(&one), rows(&whole)[3..]);
        // A run folder with any other name (`scope evolve --out r1`): arm r1, run 0.
        write_run(&tmp.path().join("r1"), a, Some(3));
        let r1 = load(&tmp.path().join("r1")).unwrap();
        assert_eq!(
            rows(&r1),
            [("r1".into(), 0, 0, 1.5), ("r1".into(), 0, 1, 2.5)]
        );
        let seed = r1.batches[0].column(2).as_primitive::<UInt64Type>();
        assert_eq!((seed.value(0), seed.null_count()), (3, 0));
        // A run without a seed anywhere has a null seed.
        assert_eq!(one.batches[0].column(2).null_count(), 1);
    }

    #[test]
    fn extra_columns_are_typed_over_all_runs_and_missing_cells_are_null() {
        let tmp = tempfile::tempdir().unwrap();
        write_run(
            &tmp.path().join("x/run-0"),
            "Generation,Individual,DistanceDifference,k,v,arm\n0,0,1,3,0.5,a\n0,1,2,,1,b\n",
            None,
        );
        // k is a float here, so k is Float64 over both runs; this run has no `v`.
        write_run(
            &tmp.path().join("x/run-1"),
            "Generation,Individual,DistanceDifference,k,arm\n0,0,1,2.5,c\n",
            None,
        );
        let t = load(tmp.path()).unwrap();
        assert_eq!(
            t.extra_columns,
            [
                ("k".to_string(), ColumnType::Float64),
                ("v".to_string(), ColumnType::Float64),
                ("csv_arm".to_string(), ColumnType::Utf8),
            ]
        );
        let k0 = t.batches[0].column(7).as_primitive::<Float64Type>();
        assert_eq!((k0.value(0), k0.is_null(1)), (3.0, true));
        let v1 = t.batches[1].column(8).as_primitive::<Float64Type>();
        assert!(v1.is_null(0));
        assert_eq!(t.batches[1].column(9).as_string::<i32>().value(0), "c");
        // The row number stands in for a missing `evaluation` column.
        let e = t.batches[0].column(5).as_primitive::<UInt64Type>();
        assert_eq!((e.value(0), e.value(1)), (1, 2));
        // An integer-only column stays Int64, 0/1 included unless it is a flag column; the
        // flag column is Boolean while it holds only 0/1 and empties.
        write_run(
            &tmp.path().join("y/run-0"),
            "Generation,Individual,DistanceDifference,n,tipped_over,b\n0,0,1,-4,1,1\n0,1,1,0,,0\n0,2,1,1,0,1\n",
            None,
        );
        let y = load(&tmp.path().join("y")).unwrap();
        let types: Vec<ColumnType> = y.extra_columns.iter().map(|c| c.1).collect();
        assert_eq!(
            types,
            [ColumnType::Int64, ColumnType::Boolean, ColumnType::Int64]
        );
        assert_eq!(
            y.batches[0].column(7).as_primitive::<Int64Type>().value(0),
            -4
        );
        let tipped = y.batches[0].column(8).as_boolean();
        assert_eq!(
            tipped.iter().collect::<Vec<_>>(),
            [Some(true), None, Some(false)]
        );
        write_run(
            &tmp.path().join("z/run-0"),
            "Generation,Individual,DistanceDifference,tipped_over\n0,0,1,2\n",
            None,
        );
        let z = load(&tmp.path().join("z")).unwrap();
        assert_eq!(z.extra_columns[0].1, ColumnType::Int64);
    }

    #[test]
    fn nothing_readable_is_one_error_naming_the_first_reason() {
        let tmp = tempfile::tempdir().unwrap();
        let err = load(tmp.path()).unwrap_err().to_string();
        assert!(err.contains("no evaluations.csv here"), "{err}");
        write_run(
            &tmp.path().join("a/run-0"),
            "Generation,Individual\n0,0\n",
            None,
        );
        let err = load(tmp.path()).unwrap_err().to_string();
        assert!(err.contains("no DistanceDifference column"), "{err}");
        assert!(load(&tmp.path().join("missing")).is_err());
    }
}
