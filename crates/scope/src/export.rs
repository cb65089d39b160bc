//! `scope export`: every evaluation of a run folder, an arm folder or a run tree as one tidy
//! table, in Parquet or CSV, for analysis in pandas / polars / R / DuckDB.
//!
//! What is read, and the columns, are [`scope_table`]'s (the same table Python's
//! `scope.load_runs` returns): one row per row of each run's `evaluations.csv`, unfinished runs
//! included, columns `arm, run, seed, generation, individual, evaluation, fitness` then the
//! other columns of `evaluations.csv`. This module only encodes that table: the whole file is
//! built in memory and written atomically ([`crate::io::write_atomic`]).

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type, UInt32Type, UInt64Type};
use arrow_array::{Array, ArrayRef, RecordBatch};
use arrow_schema::DataType;

pub use scope_table::{ColumnType, FIXED_COLUMNS, SkippedRun, TableError};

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
    /// The output could not be written.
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
    /// The runs could not be read (nothing readable, an unlistable folder).
    #[error(transparent)]
    Table(#[from] TableError),
    /// Encoding the output failed.
    #[error("writing {path}: {why}")]
    Encode {
        /// The output file.
        path: String,
        /// What the encoder said.
        why: String,
    },
}

/// Writes every evaluation under `dir` (a run folder, an arm folder or a run tree) to `out` in
/// `format`, atomically. Unreadable runs are skipped and listed in the summary; it is an error
/// only if nothing at all could be read.
pub fn export(dir: &Path, out: &Path, format: Format) -> Result<ExportSummary, ExportError> {
    let table = scope_table::load(dir)?;
    let encode = |why: String| ExportError::Encode {
        path: out.display().to_string(),
        why,
    };
    let bytes = match format {
        Format::Parquet => parquet_bytes(&table).map_err(encode)?,
        Format::Csv => csv_bytes(&table).map_err(encode)?,
    };
    write_atomic(out, &bytes).map_err(|source| ExportError::Io {
        path: out.display().to_string(),
        source,
    })?;
    Ok(ExportSummary {
        out: out.to_path_buf(),
        format,
        arms: table.arms,
        runs: table.runs(),
        rows: table.rows(),
        extra_columns: table.extra_columns,
        skipped: table.skipped,
        notes: table.notes,
    })
}

/// The table as Parquet: Snappy, one batch per run (the writer groups them into row groups).
fn parquet_bytes(table: &scope_table::Table) -> Result<Vec<u8>, String> {
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .build();
    let mut w = parquet::arrow::ArrowWriter::try_new(Vec::new(), table.schema.clone(), Some(props))
        .map_err(|e| e.to_string())?;
    for b in &table.batches {
        w.write(b).map_err(|e| e.to_string())?;
    }
    // into_inner writes the Parquet footer.
    w.into_inner().map_err(|e| e.to_string())
}

/// One cell as CSV text: integers and strings as they are, booleans `true` / `false`, floats by Rust's shortest
/// round-trip form (`f64::to_string`), nulls empty.
fn cell(col: &ArrayRef, i: usize) -> String {
    if col.is_null(i) {
        return String::new();
    }
    match col.data_type() {
        DataType::Utf8 => col.as_string::<i32>().value(i).to_string(),
        DataType::Boolean => col.as_boolean().value(i).to_string(),
        DataType::UInt32 => col.as_primitive::<UInt32Type>().value(i).to_string(),
        DataType::UInt64 => col.as_primitive::<UInt64Type>().value(i).to_string(),
        DataType::Int64 => col.as_primitive::<Int64Type>().value(i).to_string(),
        DataType::Float64 => col.as_primitive::<Float64Type>().value(i).to_string(),
        // The table has no other types (scope_table's schema).
        other => format!("<{other}>"),
    }
}

/// The table as CSV with a header row.
fn csv_bytes(table: &scope_table::Table) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(table.schema.fields().iter().map(|f| f.name()))
        .map_err(|e| e.to_string())?;
    let mut record = Vec::with_capacity(table.schema.fields().len());
    for b in &table.batches {
        write_batch(&mut w, b, &mut record)?;
    }
    w.into_inner().map_err(|e| e.to_string())
}

fn write_batch(
    w: &mut csv::Writer<Vec<u8>>,
    b: &RecordBatch,
    record: &mut Vec<String>,
) -> Result<(), String> {
    for i in 0..b.num_rows() {
        record.clear();
        record.extend(b.columns().iter().map(|c| cell(c, i)));
        w.write_record(&*record).map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn csv_keeps_every_cell_and_writes_nulls_empty() {
        let tmp = tempfile::tempdir().unwrap();
        let run = tmp.path().join("a/run-3");
        std::fs::create_dir_all(&run).unwrap();
        std::fs::write(
            run.join("evaluations.csv"),
            "Generation,Individual,DistanceDifference,k,note,tipped_over\n0,1,0.1,,x,1\n2,0,-1e-7,5,,0\n",
        )
        .unwrap();
        let out = tmp.path().join("t.csv");
        let s = export(tmp.path(), &out, Format::Csv).unwrap();
        assert_eq!((s.rows, s.runs, s.arms), (2, 1, 1));
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            "arm,run,seed,generation,individual,evaluation,fitness,k,note,tipped_over\n\
             a,3,,0,1,1,0.1,,x,true\n\
             a,3,,2,0,2,-0.0000001,5,,false\n"
        );
    }
}
