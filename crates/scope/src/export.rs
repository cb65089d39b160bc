//! `scope export`: every evaluation of every run of a run tree as one tidy table, in Parquet or
//! CSV, for analysis in pandas / polars / R / DuckDB.
//!
//! The tree is the one `scope compare` writes, `DIR/<arm>/run-<i>/` (docs/design.md): an arm is
//! any sub-folder of `DIR` holding at least one `run-<i>` folder. One row per row of each run's
//! `evaluations.csv`, **unfinished runs included** (their rows so far: a run that is still
//! writing is exported up to its last complete line). Columns, in order:
//!
//! | column | type | from |
//! |---|---|---|
//! | `arm` | Utf8 | the arm folder's name |
//! | `run` | UInt32 | the `i` of `run-<i>` |
//! | `seed` | UInt64, nullable | `summary.json` `seed`, else `config.toml` `[run] seed` |
//! | `generation` | UInt64 | the CSV's `Generation` |
//! | `individual` | UInt64 | the CSV's `Individual` |
//! | `evaluation` | UInt64 | the CSV's `evaluation`, or the 1-based row number within the run if the CSV has no such column |
//! | `fitness` | Float64 | the CSV's `DistanceDifference` |
//!
//! then every other column of `evaluations.csv` under its own name (prefixed `csv_` if the name
//! is one of the seven above), in order of first appearance over the runs, typed over all runs
//! together: Int64 if every non-empty value is an integer, else Float64 if every non-empty value
//! is a number, else Utf8; all nullable, an empty cell (or a run without the column) is null.
//!
//! A run that cannot be read (no or unreadable `evaluations.csv`, missing required columns, a
//! ragged row, a non-numeric required value, no rows) is skipped and reported in
//! [`ExportSummary::skipped`]; it is an error only if nothing at all could be exported. The whole
//! table is built in memory and written atomically ([`crate::io::write_atomic`]), so memory use
//! is about the size of the inputs plus the output.

use std::fmt;
use std::fs;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Arc;

use arrow_array::{
    ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use serde::Deserialize;

use crate::evolve::files;
use crate::io::write_atomic;

/// Output format of [`export`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Apache Parquet, Snappy-compressed, one row group per ~1M rows.
    Parquet,
    /// CSV with a header row; nulls are empty fields.
    Csv,
}

impl Format {
    /// The name used on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Format::Parquet => "parquet",
            Format::Csv => "csv",
        }
    }

    /// The format named by a file's extension: `.parquet` or `.csv` (any case).
    pub fn from_extension(path: &Path) -> Result<Format, ExportError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("parquet") => Ok(Format::Parquet),
            Some("csv") => Ok(Format::Csv),
            other => Err(ExportError::UnknownFormat {
                path: path.display().to_string(),
                ext: other.map_or_else(|| "no extension".into(), |e| format!("`.{e}`")),
            }),
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Format {
    type Err = String;

    fn from_str(s: &str) -> Result<Format, String> {
        match s {
            "parquet" => Ok(Format::Parquet),
            "csv" => Ok(Format::Csv),
            _ => Err(format!("`{s}`: allowed are parquet, csv")),
        }
    }
}

/// The type of an exported column of `evaluations.csv` beyond the seven fixed ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ColumnType {
    /// Every non-empty value is an integer (i64).
    Int64,
    /// Every non-empty value is a number (f64), not all integers.
    Float64,
    /// Anything else, or a column with no non-empty value at all.
    Utf8,
}

impl ColumnType {
    fn arrow(self) -> DataType {
        match self {
            ColumnType::Int64 => DataType::Int64,
            ColumnType::Float64 => DataType::Float64,
            ColumnType::Utf8 => DataType::Utf8,
        }
    }
}

/// The seven columns every export starts with, in order.
pub const FIXED_COLUMNS: [&str; 7] = [
    "arm",
    "run",
    "seed",
    "generation",
    "individual",
    "evaluation",
    "fitness",
];

/// A run folder that was not exported, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedRun {
    /// The run folder.
    pub path: PathBuf,
    /// Why (one line).
    pub reason: String,
}

/// What [`export`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSummary {
    /// The file written.
    pub out: PathBuf,
    /// Its format.
    pub format: Format,
    /// Arms with at least one exported run.
    pub arms: usize,
    /// Runs exported.
    pub runs: usize,
    /// Rows written.
    pub rows: usize,
    /// The columns after the seven [`FIXED_COLUMNS`], with their types.
    pub extra_columns: Vec<(String, ColumnType)>,
    /// Run folders left out (warn about each).
    pub skipped: Vec<SkippedRun>,
    /// Runs exported with a remark, e.g. an incomplete last line that was dropped.
    pub notes: Vec<String>,
}

/// Why an export failed as a whole.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The run tree or the output could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The output's extension names no format and none was given.
    #[error(
        "--out {path}: cannot tell the format from {ext}; name the file *.parquet or *.csv, or \
         give --format parquet|csv"
    )]
    UnknownFormat {
        /// The output file.
        path: String,
        /// Its extension, described.
        ext: String,
    },
    /// No run of the tree could be exported.
    #[error("{dir}: nothing to export: {why}")]
    Nothing {
        /// The run tree.
        dir: String,
        /// Why (what was found, the first skip reason).
        why: String,
    },
    /// Encoding the output failed.
    #[error("writing {path}: {why}")]
    Encode {
        /// The output file.
        path: String,
        /// What the encoder said.
        why: String,
    },
}

/// A run folder found in the tree.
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
    /// (CSV column, index into the export's extra columns).
    extras: Vec<(usize, usize)>,
}

/// The kind of one value, ordered so that the column type is the maximum over its values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Empty,
    Int,
    Float,
    Text,
}

fn kind_of(s: &str) -> Kind {
    if s.is_empty() {
        Kind::Empty
    } else if s.parse::<i64>().is_ok() {
        Kind::Int
    } else if s.parse::<f64>().is_ok() {
        Kind::Float
    } else {
        Kind::Text
    }
}

fn column_type(k: Kind) -> ColumnType {
    match k {
        Kind::Int => ColumnType::Int64,
        Kind::Float => ColumnType::Float64,
        // A column with no value at all has nothing to be a number.
        Kind::Empty | Kind::Text => ColumnType::Utf8,
    }
}

/// Exports every evaluation of every run under `dir` (see the module docs for the columns) to
/// `out` in `format`, atomically. Unreadable runs are skipped and listed in the summary; the
/// error cases are an unreadable `dir`, no exportable row at all, and a failed write.
pub fn export(dir: &Path, out: &Path, format: Format) -> Result<ExportSummary, ExportError> {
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
            None => "no run-<i> folder under any arm folder".to_string(),
            Some(s) => format!(
                "all {} run folder(s) skipped, the first ({}): {}",
                skipped.len(),
                s.path.display(),
                s.reason
            ),
        };
        return Err(ExportError::Nothing {
            dir: dir.display().to_string(),
            why,
        });
    }
    let types: Vec<ColumnType> = extra_kinds.iter().map(|&k| column_type(k)).collect();
    let encode = |why: String| ExportError::Encode {
        path: out.display().to_string(),
        why,
    };
    let mut writer = match format {
        Format::Parquet => Sink::parquet(schema(&extra_names, &types)).map_err(encode)?,
        Format::Csv => Sink::csv(&extra_names).map_err(encode)?,
    };
    let mut rows = 0;
    for s in &scanned {
        let table = parse_rows(s, &types);
        rows += table.len();
        writer.write(s, &table, &types).map_err(encode)?;
    }
    let bytes = writer.finish().map_err(encode)?;
    write_atomic(out, &bytes).map_err(|source| ExportError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let mut arms: Vec<&str> = scanned.iter().map(|s| s.arm.as_str()).collect();
    arms.dedup();
    Ok(ExportSummary {
        out: out.to_path_buf(),
        format,
        arms: arms.len(),
        runs: scanned.len(),
        rows,
        extra_columns: extra_names.into_iter().zip(types).collect(),
        skipped,
        notes,
    })
}

/// Every `DIR/<arm>/run-<i>/` folder, arms by name, runs by index.
fn find_runs(dir: &Path) -> Result<Vec<RunDir>, ExportError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| ExportError::Io { path, source }
    };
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
        let mut runs = Vec::new();
        for entry in fs::read_dir(&adir).map_err(io(&adir))? {
            let entry = entry.map_err(io(&adir))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if let Some(i) = name
                .strip_prefix("run-")
                .and_then(|s| s.parse::<u32>().ok())
                && entry.path().is_dir()
            {
                runs.push((i, entry.path()));
            }
        }
        runs.sort();
        out.extend(runs.into_iter().map(|(run, path)| RunDir {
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
/// extra column, its export name and kind over this run.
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

/// One value of an extra column, typed by the column's type over all runs.
#[derive(Debug, Clone, PartialEq)]
enum Value {
    Null,
    Int(i64),
    Float(f64),
    Text(String),
}

/// The parsed rows of one run.
struct Rows {
    generation: Vec<u64>,
    individual: Vec<u64>,
    evaluation: Vec<u64>,
    fitness: Vec<f64>,
    /// Per extra column of the export (all of them, in export order).
    extras: Vec<Vec<Value>>,
}

impl Rows {
    fn len(&self) -> usize {
        self.generation.len()
    }
}

/// Parses a scanned run's rows; every value was checked by [`scan_run`], so a failed parse
/// here cannot happen and would give a null / 0 rather than a panic.
fn parse_rows(s: &Scanned, types: &[ColumnType]) -> Rows {
    let mut out = Rows {
        generation: Vec::with_capacity(s.rows),
        individual: Vec::with_capacity(s.rows),
        evaluation: Vec::with_capacity(s.rows),
        fitness: Vec::with_capacity(s.rows),
        extras: vec![Vec::new(); types.len()],
    };
    let mut present = vec![None; types.len()];
    for &(c, slot) in &s.extras {
        present[slot] = Some(c);
    }
    let mut rdr = csv_reader(&s.text);
    for (i, rec) in rdr.records().take(s.rows).enumerate() {
        let Ok(rec) = rec else { break };
        let field = |c: usize| rec.get(c).unwrap_or("");
        out.generation
            .push(field(s.generation).parse().unwrap_or_default());
        out.individual
            .push(field(s.individual).parse().unwrap_or_default());
        out.evaluation.push(match s.evaluation {
            Some(c) => field(c).parse().unwrap_or_default(),
            None => i as u64 + 1,
        });
        out.fitness
            .push(field(s.fitness).parse().unwrap_or(f64::NAN));
        for (slot, ty) in types.iter().enumerate() {
            let v = match present[slot].map(field) {
                None | Some("") => Value::Null,
                Some(t) => match ty {
                    ColumnType::Int64 => t.parse().map_or(Value::Null, Value::Int),
                    ColumnType::Float64 => t.parse().map_or(Value::Null, Value::Float),
                    ColumnType::Utf8 => Value::Text(t.to_string()),
                },
            };
            out.extras[slot].push(v);
        }
    }
    out
}

/// The Arrow schema of an export.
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

/// Where the rows go.
enum Sink {
    Parquet(Box<parquet::arrow::ArrowWriter<Vec<u8>>>, SchemaRef),
    Csv(Box<csv::Writer<Vec<u8>>>),
}

impl Sink {
    fn parquet(schema: SchemaRef) -> Result<Sink, String> {
        let props = parquet::file::properties::WriterProperties::builder()
            .set_compression(parquet::basic::Compression::SNAPPY)
            .build();
        let w = parquet::arrow::ArrowWriter::try_new(Vec::new(), schema.clone(), Some(props))
            .map_err(|e| e.to_string())?;
        Ok(Sink::Parquet(Box::new(w), schema))
    }

    fn csv(extra_names: &[String]) -> Result<Sink, String> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let header = FIXED_COLUMNS
            .iter()
            .copied()
            .chain(extra_names.iter().map(String::as_str));
        w.write_record(header).map_err(|e| e.to_string())?;
        Ok(Sink::Csv(Box::new(w)))
    }

    fn write(&mut self, s: &Scanned, rows: &Rows, types: &[ColumnType]) -> Result<(), String> {
        let n = rows.len();
        match self {
            Sink::Parquet(w, schema) => {
                let mut cols: Vec<ArrayRef> = vec![
                    Arc::new(StringArray::from(vec![s.arm.as_str(); n])),
                    Arc::new(UInt32Array::from(vec![s.run; n])),
                    Arc::new(UInt64Array::from(vec![s.seed; n])),
                    Arc::new(UInt64Array::from(rows.generation.clone())),
                    Arc::new(UInt64Array::from(rows.individual.clone())),
                    Arc::new(UInt64Array::from(rows.evaluation.clone())),
                    Arc::new(Float64Array::from(rows.fitness.clone())),
                ];
                for (vals, ty) in rows.extras.iter().zip(types) {
                    cols.push(match ty {
                        ColumnType::Int64 => {
                            Arc::new(Int64Array::from_iter(vals.iter().map(|v| match v {
                                Value::Int(i) => Some(*i),
                                _ => None,
                            })))
                        }
                        ColumnType::Float64 => {
                            Arc::new(Float64Array::from_iter(vals.iter().map(|v| match v {
                                Value::Float(f) => Some(*f),
                                _ => None,
                            })))
                        }
                        ColumnType::Utf8 => {
                            Arc::new(StringArray::from_iter(vals.iter().map(|v| match v {
                                Value::Text(t) => Some(t.as_str()),
                                _ => None,
                            })))
                        }
                    });
                }
                let batch =
                    RecordBatch::try_new(schema.clone(), cols).map_err(|e| e.to_string())?;
                w.write(&batch).map_err(|e| e.to_string())
            }
            Sink::Csv(w) => {
                let (arm, run) = (s.arm.as_str(), s.run.to_string());
                let seed = s.seed.map(|v| v.to_string()).unwrap_or_default();
                let mut record = Vec::with_capacity(FIXED_COLUMNS.len() + types.len());
                for i in 0..n {
                    record.clear();
                    record.extend([
                        arm.to_string(),
                        run.clone(),
                        seed.clone(),
                        rows.generation[i].to_string(),
                        rows.individual[i].to_string(),
                        rows.evaluation[i].to_string(),
                        rows.fitness[i].to_string(),
                    ]);
                    record.extend(rows.extras.iter().map(|col| match &col[i] {
                        Value::Null => String::new(),
                        Value::Int(v) => v.to_string(),
                        Value::Float(v) => v.to_string(),
                        Value::Text(t) => t.clone(),
                    }));
                    w.write_record(&record).map_err(|e| e.to_string())?;
                }
                Ok(())
            }
        }
    }

    fn finish(self) -> Result<Vec<u8>, String> {
        match self {
            // into_inner writes the Parquet footer.
            Sink::Parquet(w, _) => (*w).into_inner().map_err(|e| e.to_string()),
            Sink::Csv(w) => (*w).into_inner().map_err(|e| e.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_widen_int_to_float_to_text() {
        assert_eq!(kind_of(""), Kind::Empty);
        assert_eq!(kind_of("-3"), Kind::Int);
        assert_eq!(kind_of("0.5"), Kind::Float);
        assert_eq!(kind_of("1e3"), Kind::Float);
        assert_eq!(kind_of("false"), Kind::Text);
        assert_eq!(column_type(Kind::Int.max(Kind::Float)), ColumnType::Float64);
        assert_eq!(column_type(Kind::Float.max(Kind::Text)), ColumnType::Utf8);
        assert_eq!(column_type(Kind::Empty), ColumnType::Utf8);
    }

    #[test]
    fn format_from_extension() {
        assert_eq!(
            Format::from_extension(Path::new("a/b.PARQUET")).unwrap(),
            Format::Parquet
        );
        assert_eq!(
            Format::from_extension(Path::new("b.csv")).unwrap(),
            Format::Csv
        );
        let err = Format::from_extension(Path::new("b.txt")).unwrap_err();
        assert!(err.to_string().contains("`.txt`"), "{err}");
        assert!(Format::from_extension(Path::new("b")).is_err());
        assert!("xlsx".parse::<Format>().is_err());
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
}
