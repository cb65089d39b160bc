//! Numeric CSV matrices: the input and output format of `scope dct` and friends.
//!
//! Format: no header, one matrix row per line, cells separated by commas, each cell a number
//! as Rust's `f64` parser reads it (`1`, `-2.5`, `3e-7`, `NaN`, `inf`). Spaces around a cell
//! and a trailing newline or `\r\n` line ends are accepted; blank lines at the end of the file
//! are ignored. Everything else — ragged rows, empty cells, text, blank lines in the middle —
//! is a [`MatrixError`] naming the 1-based row and column, so the user can find it in an editor.
//!
//! Writing uses Rust's shortest round-trip formatting of `f64` (`{}`, or `{:e}` for very small
//! or very large magnitudes), so reading a written file gives back the very same doubles.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A dense row-major matrix of `f64`.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    /// Number of rows (≥ 1 for a matrix read from a file).
    pub rows: usize,
    /// Number of columns (≥ 1 for a matrix read from a file).
    pub cols: usize,
    /// `rows · cols` values, row-major: entry `(r, c)` is `data[r · cols + c]`.
    pub data: Vec<f64>,
}

impl Matrix {
    /// Wraps row-major data. Errors if `data.len() != rows · cols`.
    pub fn new(rows: usize, cols: usize, data: Vec<f64>) -> Result<Self, MatrixError> {
        if rows.checked_mul(cols) != Some(data.len()) {
            return Err(MatrixError::Shape {
                rows,
                cols,
                len: data.len(),
            });
        }
        Ok(Matrix { rows, cols, data })
    }

    /// Row `r` (0-based) as a slice.
    pub fn row(&self, r: usize) -> &[f64] {
        &self.data[r * self.cols..(r + 1) * self.cols]
    }

    /// The matrix as CSV text: one line per row, cells in shortest round-trip form.
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(self.data.len() * 24);
        for r in 0..self.rows {
            for (c, v) in self.row(r).iter().enumerate() {
                if c > 0 {
                    s.push(',');
                }
                push_f64(&mut s, *v);
            }
            s.push('\n');
        }
        s
    }
}

/// Appends `v` in shortest round-trip form: plain decimal for magnitudes in `[1e-5, 1e16)`,
/// scientific notation otherwise (plain `{}` would spell 1e-300 with 300 zeros).
fn push_f64(s: &mut String, v: f64) {
    let a = v.abs();
    // `write!` into a String cannot fail.
    let _ = if a == 0.0 || (1e-5..1e16).contains(&a) || !a.is_finite() {
        write!(s, "{v}")
    } else {
        write!(s, "{v:e}")
    };
}

/// What can be wrong with a CSV matrix. Rows and columns are 1-based, as an editor shows them.
#[derive(Debug, thiserror::Error)]
pub enum MatrixError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// No rows at all.
    #[error("the matrix is empty (no rows)")]
    Empty,
    /// A row has a different number of cells than the first row.
    #[error("row {row} has {found} columns, expected {expected} like row 1")]
    Ragged {
        /// 1-based row.
        row: usize,
        /// Cells in row 1.
        expected: usize,
        /// Cells in this row.
        found: usize,
    },
    /// A cell is empty (or only spaces), e.g. `1,,3` or a trailing comma.
    #[error("row {row}, column {col}: empty cell")]
    EmptyCell {
        /// 1-based row.
        row: usize,
        /// 1-based column.
        col: usize,
    },
    /// A whole line is empty in the middle of the file.
    #[error("row {row} is empty")]
    EmptyRow {
        /// 1-based row.
        row: usize,
    },
    /// A cell is not a number.
    #[error("row {row}, column {col}: {text:?} is not a number")]
    NotNumeric {
        /// 1-based row.
        row: usize,
        /// 1-based column.
        col: usize,
        /// The cell's text (truncated to 40 characters).
        text: String,
    },
    /// [`Matrix::new`] with data of the wrong length.
    #[error("{len} values do not make a {rows}x{cols} matrix")]
    Shape {
        /// Rows asked for.
        rows: usize,
        /// Columns asked for.
        cols: usize,
        /// Values given.
        len: usize,
    },
}

/// Parses CSV text into a matrix (see the module docs for the format).
pub fn parse_csv(text: &str) -> Result<Matrix, MatrixError> {
    let lines: Vec<&str> = text.lines().collect();
    // Blank lines at the end (an editor's extra newline) are not rows.
    let used = lines
        .iter()
        .rposition(|l| !l.trim().is_empty())
        .map_or(0, |i| i + 1);
    if used == 0 {
        return Err(MatrixError::Empty);
    }
    let mut data = Vec::new();
    let mut cols = 0;
    for (r, line) in lines[..used].iter().enumerate() {
        let row = r + 1;
        if line.trim().is_empty() {
            return Err(MatrixError::EmptyRow { row });
        }
        let mut n = 0;
        for (c, cell) in line.split(',').enumerate() {
            let col = c + 1;
            let cell = cell.trim();
            if cell.is_empty() {
                return Err(MatrixError::EmptyCell { row, col });
            }
            let v: f64 = cell.parse().map_err(|_| MatrixError::NotNumeric {
                row,
                col,
                text: cell.chars().take(40).collect(),
            })?;
            data.push(v);
            n += 1;
        }
        if r == 0 {
            cols = n;
        } else if n != cols {
            return Err(MatrixError::Ragged {
                row,
                expected: cols,
                found: n,
            });
        }
    }
    Ok(Matrix {
        rows: used,
        cols,
        data,
    })
}

/// Reads a CSV matrix from a file.
pub fn read_csv(path: &Path) -> Result<Matrix, MatrixError> {
    let text = std::fs::read_to_string(path).map_err(|source| MatrixError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_csv(&text)
}

/// Writes a matrix as CSV, atomically ([`crate::io::write_atomic`]).
pub fn write_csv(path: &Path, m: &Matrix) -> Result<(), MatrixError> {
    crate::io::write_atomic(path, m.to_csv().as_bytes()).map_err(|source| MatrixError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_plain_matrix_with_spaces_and_crlf() {
        let m = parse_csv("1, 2,3\r\n-4.5,5e-3 , 6\n\n\n").unwrap();
        assert_eq!((m.rows, m.cols), (2, 3));
        assert_eq!(m.data, vec![1.0, 2.0, 3.0, -4.5, 5e-3, 6.0]);
        assert_eq!(m.row(1), &[-4.5, 5e-3, 6.0]);
    }

    #[test]
    fn errors_name_the_one_based_row_and_column() {
        let e = parse_csv("1,2,3\n4,x5,6\n").unwrap_err();
        assert!(
            matches!(e, MatrixError::NotNumeric { row: 2, col: 2, .. }),
            "{e:?}"
        );
        assert_eq!(e.to_string(), "row 2, column 2: \"x5\" is not a number");
        let e = parse_csv("1,2,3\n4,5\n").unwrap_err();
        assert!(matches!(
            e,
            MatrixError::Ragged {
                row: 2,
                expected: 3,
                found: 2
            }
        ));
        let e = parse_csv("1,2,3\n4,5,6,7\n").unwrap_err();
        assert!(matches!(
            e,
            MatrixError::Ragged {
                row: 2,
                found: 4,
                ..
            }
        ));
        let e = parse_csv("1,2,3\n4,,6\n").unwrap_err();
        assert!(matches!(e, MatrixError::EmptyCell { row: 2, col: 2 }));
        let e = parse_csv("1,2,\n").unwrap_err();
        assert!(matches!(e, MatrixError::EmptyCell { row: 1, col: 3 }));
        let e = parse_csv("1,2\n\n3,4\n").unwrap_err();
        assert!(matches!(e, MatrixError::EmptyRow { row: 2 }));
        assert!(matches!(parse_csv(""), Err(MatrixError::Empty)));
        assert!(matches!(parse_csv("\n \n"), Err(MatrixError::Empty)));
        for e in [
            parse_csv("1,2\n3,a\n").unwrap_err(),
            parse_csv("1\n2,3\n").unwrap_err(),
        ] {
            assert!(!e.to_string().contains('\n'));
        }
    }

    #[test]
    fn writing_round_trips_every_double_exactly() {
        let vals = vec![
            0.1,
            -0.0,
            1.0 / 3.0,
            1e-300,
            -2.5e300,
            f64::MIN_POSITIVE,
            5e-324,
            123456789.125,
            1e16,
            1e16 - 2.0, // the largest double below 1e16: still plain notation
            std::f64::consts::PI,
            -1e-5,
            0.0,
            f64::MAX,
        ];
        let m = Matrix::new(2, 7, vals.clone()).unwrap();
        let text = m.to_csv();
        let back = parse_csv(&text).unwrap();
        assert_eq!((back.rows, back.cols), (2, 7));
        for (a, b) in back.data.iter().zip(&vals) {
            assert_eq!(a.to_bits(), b.to_bits(), "{b} -> {text}");
        }
        assert!(text.contains("1e-300") && !text.contains("0.000000"));
    }

    #[test]
    fn file_io_round_trips_and_reports_missing_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.csv");
        let m = Matrix::new(1, 3, vec![1.5, -2.0, 3e-9]).unwrap();
        write_csv(&p, &m).unwrap();
        assert_eq!(read_csv(&p).unwrap(), m);
        let e = read_csv(&dir.path().join("nope.csv")).unwrap_err();
        assert!(matches!(e, MatrixError::Io { .. }));
        assert!(e.to_string().contains("nope.csv"));
        assert!(Matrix::new(2, 2, vec![0.0; 3]).is_err());
    }
}
