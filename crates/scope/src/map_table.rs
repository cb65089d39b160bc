//! `archive.parquet`: a gait map's elites as one table, for pandas / polars / DuckDB.
//!
//! Written beside `archive.json` (which the run engine writes and `scope adapt` reads) by
//! `scope evolve` and `scope experiment run` once a MAP-Elites run has finished. One row per elite, in the order the cells were first
//! filled. Columns:
//!
//! | column | type | what |
//! |---|---|---|
//! | `cell` | UInt64 | the row-major cell index over the grid (a CVT: the centroid's index) |
//! | `bin_<leg>` | UInt32, one per descriptor dimension (a grid only) | the cell's bin in that dimension |
//! | `descriptor_<leg>` | Float64, one per dimension | the elite's duty factor of that leg |
//! | `fitness` | Float64 | its distance (m) |
//! | `genome` | List\<Float64\> | its genes |
//!
//! The file-level metadata holds `bins` and `ranges` as JSON, so a reader can rebuild the grid,
//! and for a CVT map `centroids` (a JSON list of points, cell i at position i).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::builder::{Float64Builder, ListBuilder};
use arrow_array::{ArrayRef, Float64Array, RecordBatch, UInt32Array, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::file::metadata::KeyValue;

use crate::export::ExportError;
use crate::io::write_atomic;
use crate::run_folder::{ArchiveFile, files};

/// The file name, beside `archive.json`.
pub const ARCHIVE_PARQUET: &str = "archive.parquet";

/// The bins of `cell` per dimension (row-major: the last dimension varies fastest).
pub fn cell_bins(cell: usize, bins: &[usize]) -> Vec<usize> {
    let mut out = vec![0; bins.len()];
    let mut rest = cell;
    for (o, &b) in out.iter_mut().zip(bins).rev() {
        *o = rest % b;
        rest /= b;
    }
    out
}

/// The nested 2-D layout of a grid (Cully et al. 2015, Fig. 3): dimensions 0, 2, 4, … nest
/// along x and 1, 3, 5, … along y, the first of each the outermost. With bins `b_k` and bin
/// `i_k` of the cell, `x = (…(i_0·b_2 + i_2)·b_4 + i_4…)` and `y` likewise over the odd
/// dimensions; 6 dimensions of 5 bins give a 125 × 125 image.
pub fn nested_xy(bins: &[usize], cell: usize) -> (usize, usize) {
    let b = cell_bins(cell, bins);
    let (mut x, mut y) = (0, 0);
    for (k, (&i, &n)) in b.iter().zip(bins).enumerate() {
        if k % 2 == 0 {
            x = x * n + i;
        } else {
            y = y * n + i;
        }
    }
    (x, y)
}

/// The nested layout's size (columns, rows) and its outermost blocks (columns, rows per block).
pub fn nested_size(bins: &[usize]) -> ((usize, usize), (usize, usize)) {
    let xs: Vec<usize> = bins.iter().step_by(2).copied().collect();
    let ys: Vec<usize> = bins.iter().skip(1).step_by(2).copied().collect();
    let p = |v: &[usize]| v.iter().product::<usize>();
    let block = |v: &[usize]| if v.len() > 1 { p(&v[1..]) } else { 0 };
    ((p(&xs), p(&ys).max(1)), (block(&xs), block(&ys)))
}

/// Writes `archive` as Parquet (Snappy) to `out`, atomically; returns the rows written.
pub fn write_archive_parquet(archive: &ArchiveFile, out: &Path) -> Result<usize, ExportError> {
    let enc = |why: String| ExportError::Encode {
        path: out.display().to_string(),
        why,
    };
    let d = archive.ranges.len();
    // A CVT has no bins: no bin columns.
    let nb = archive.bins.len();
    let names: Vec<String> = (0..d)
        .map(|k| {
            archive
                .legs
                .get(k)
                .cloned()
                .unwrap_or_else(|| k.to_string())
        })
        .collect();
    let mut fields = vec![Field::new("cell", DataType::UInt64, false)];
    fields.extend(
        names[..nb]
            .iter()
            .map(|n| Field::new(format!("bin_{n}"), DataType::UInt32, false)),
    );
    fields.extend(
        names
            .iter()
            .map(|n| Field::new(format!("descriptor_{n}"), DataType::Float64, false)),
    );
    fields.push(Field::new("fitness", DataType::Float64, false));
    let item = Field::new("item", DataType::Float64, false);
    fields.push(Field::new(
        "genome",
        DataType::List(Arc::new(item.clone())),
        false,
    ));
    let schema = Arc::new(Schema::new(fields));

    let e = &archive.elites;
    let bins: Vec<Vec<usize>> = e.iter().map(|x| cell_bins(x.cell, &archive.bins)).collect();
    let mut cols: Vec<ArrayRef> = vec![Arc::new(UInt64Array::from_iter_values(
        e.iter().map(|x| x.cell as u64),
    ))];
    for k in 0..nb {
        cols.push(Arc::new(UInt32Array::from_iter_values(
            bins.iter().map(|b| b[k] as u32),
        )));
    }
    for k in 0..d {
        cols.push(Arc::new(Float64Array::from_iter_values(
            e.iter()
                .map(|x| x.descriptor.get(k).copied().unwrap_or(f64::NAN)),
        )));
    }
    cols.push(Arc::new(Float64Array::from_iter_values(
        e.iter().map(|x| x.fitness),
    )));
    let mut genome = ListBuilder::new(Float64Builder::new()).with_field(item);
    for x in e {
        genome.values().append_slice(&x.genome);
        genome.append(true);
    }
    cols.push(Arc::new(genome.finish()));
    let batch = RecordBatch::try_new(schema.clone(), cols).map_err(|e| enc(e.to_string()))?;

    let meta = |k: &str, v: String| KeyValue::new(k.to_string(), v);
    let json = |v: serde_json::Result<String>| v.map_err(|e| enc(e.to_string()));
    let mut kv = vec![
        meta("bins", json(serde_json::to_string(&archive.bins))?),
        meta("ranges", json(serde_json::to_string(&archive.ranges))?),
    ];
    if archive.is_cvt() {
        kv.push(meta(
            "centroids",
            json(serde_json::to_string(&archive.centroids))?,
        ));
    }
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .set_key_value_metadata(Some(kv))
        .build();
    let mut w = parquet::arrow::ArrowWriter::try_new(Vec::new(), schema, Some(props))
        .map_err(|e| enc(e.to_string()))?;
    w.write(&batch).map_err(|e| enc(e.to_string()))?;
    let bytes = w.into_inner().map_err(|e| enc(e.to_string()))?;
    write_atomic(out, &bytes).map_err(|source| ExportError::Io {
        path: out.display().to_string(),
        source,
    })?;
    Ok(e.len())
}

/// Writes `archive.parquet` for the finished gait map in `run_dir` (from its `archive.json`);
/// `None` if the folder holds no map.
pub fn convert_run(run_dir: &Path) -> Result<Option<PathBuf>, ExportError> {
    let json = run_dir.join(files::ARCHIVE);
    if !json.is_file() {
        return Ok(None);
    }
    let io = |source| ExportError::Io {
        path: json.display().to_string(),
        source,
    };
    let text = std::fs::read_to_string(&json).map_err(io)?;
    let archive = ArchiveFile::parse(&text).map_err(|why| ExportError::Encode {
        path: json.display().to_string(),
        why,
    })?;
    let out = run_dir.join(ARCHIVE_PARQUET);
    write_archive_parquet(&archive, &out)?;
    Ok(Some(out))
}

/// [`convert_run`] for every `DIR/<arm>/run-<i>/` whose `archive.parquet` is missing or older
/// than its `archive.json`; returns the files written.
pub fn convert_tree(dir: &Path) -> Result<Vec<PathBuf>, ExportError> {
    let io = |p: &Path| {
        let path = p.display().to_string();
        move |source| ExportError::Io { path, source }
    };
    let mut written = Vec::new();
    let mut arms: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io(dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    arms.sort();
    for arm in arms {
        let Ok(entries) = std::fs::read_dir(&arm) else {
            continue;
        };
        let mut runs: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("run-"))
            })
            .collect();
        runs.sort();
        for run in runs {
            let (json, pq) = (run.join(files::ARCHIVE), run.join(ARCHIVE_PARQUET));
            let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
            let stale = match (modified(&json), modified(&pq)) {
                (None, _) => false,
                (Some(_), None) => true,
                (Some(j), Some(p)) => p < j,
            };
            if stale && let Some(p) = convert_run(&run)? {
                written.push(p);
            }
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::{Array, ListArray};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    use scope_evo::Elite;

    #[test]
    fn cell_bins_inverts_the_row_major_index() {
        let bins = [5, 3, 4];
        for cell in 0..60 {
            let b = cell_bins(cell, &bins);
            assert_eq!((b[0] * 3 + b[1]) * 4 + b[2], cell);
            assert!(b.iter().zip(&bins).all(|(x, n)| x < n));
        }
    }

    #[test]
    fn the_nested_layout_is_a_bijection_onto_its_rectangle() {
        for bins in [vec![5; 6], vec![3, 4], vec![7], vec![2, 3, 4]] {
            let ((w, h), _) = nested_size(&bins);
            let cells: usize = bins.iter().product();
            assert_eq!(w * h, cells, "{bins:?}");
            let mut seen = vec![false; cells];
            for c in 0..cells {
                let (x, y) = nested_xy(&bins, c);
                assert!(x < w && y < h);
                assert!(
                    !std::mem::replace(&mut seen[y * w + x], true),
                    "{bins:?} {c}"
                );
            }
        }
        assert_eq!(nested_size(&[5; 6]), ((125, 125), (25, 25)));
        // 2-D: x is the first dimension, y the second.
        assert_eq!(nested_xy(&[3, 4], 4 + 3), (1, 3));
    }

    #[test]
    fn the_table_round_trips_through_a_parquet_reader() {
        let elites = vec![
            Elite {
                cell: 7,
                fitness: 1.5,
                descriptor: vec![0.45, 0.9],
                genome: vec![0.1, -0.2, 0.3],
            },
            Elite {
                cell: 2,
                fitness: -0.25,
                descriptor: vec![0.1, 0.55],
                genome: vec![1.0, 0.0, -1.0],
            },
        ];
        let a = ArchiveFile {
            bins: vec![3, 3],
            ranges: vec![[0.0, 1.0]; 2],
            centroids: vec![],
            legs: vec!["RP".into(), "LP".into()],
            stats: crate::run_folder::QdRow {
                batch: 0,
                evaluations: 2,
                elites: 2,
                coverage: 2.0 / 9.0,
                qd_score: 1.25,
                qd_offset: 0.0,
                max_fitness: 1.5,
                mean_fitness: 0.625,
            },
            elites,
        };
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join(ARCHIVE_PARQUET);
        assert_eq!(write_archive_parquet(&a, &p).unwrap(), 2);
        let f = std::fs::File::open(&p).unwrap();
        let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
        let kv = b
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .unwrap()
            .clone();
        assert!(
            kv.iter()
                .any(|k| k.key == "bins" && k.value.as_deref() == Some("[3,3]"))
        );
        let batch = b.build().unwrap().next().unwrap().unwrap();
        let names: Vec<String> = batch
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        assert_eq!(
            names,
            [
                "cell",
                "bin_RP",
                "bin_LP",
                "descriptor_RP",
                "descriptor_LP",
                "fitness",
                "genome"
            ]
        );
        let u32s = |i: usize| {
            batch
                .column(i)
                .as_any()
                .downcast_ref::<UInt32Array>()
                .unwrap()
                .values()
                .to_vec()
        };
        // Cell 7 of a 3×3 grid is bins (2, 1); cell 2 is (0, 2).
        assert_eq!((u32s(1), u32s(2)), (vec![2, 0], vec![1, 2]));
        let fit = batch
            .column(5)
            .as_any()
            .downcast_ref::<Float64Array>()
            .unwrap();
        assert_eq!(fit.values().to_vec(), vec![1.5, -0.25]);
        let g = batch
            .column(6)
            .as_any()
            .downcast_ref::<ListArray>()
            .unwrap();
        let g1 = g.value(1);
        let g1 = g1.as_any().downcast_ref::<Float64Array>().unwrap();
        assert_eq!((g.len(), g1.values().to_vec()), (2, vec![1.0, 0.0, -1.0]));
    }
}
