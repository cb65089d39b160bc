//! `scope dct`: compress a numeric CSV matrix with the orthonormal 2D DCT-II and keep a
//! low-frequency block.
//!
//! ```text
//! scope dct --input X.csv (--keep K1xK2 | --energy R [--rows K1] | --full)
//!           [--order row|col] [--out C.csv]
//! ```
//!
//! Exactly one of `--keep`, `--energy` and `--full` chooses the block: there is no silent
//! default, because the right block depends on the data (the paper's 6x9 only makes sense for
//! its 6x450 pose histories; `make demo` passes `--keep 6x9`). The kept coefficients go to
//! `--out` (written atomically) or stdout as CSV in shortest round-trip form; the retained-energy
//! ratio ρ and, with `--energy`, the chosen k2 go to stderr.
//!
//! `--order` is the flattening order of the policy input, and the file is laid out so that
//! reading it row by row gives the coefficients in that order: `row` (default) writes the
//! `k1 × k2` block as it is (`C[u, v]` on line `u + 1`), `col` writes its transpose (`k2` lines
//! of `k1` values, `C[u, v]` on line `v + 1`).
//!
//! Arguments are taken as text (hyphens allowed, so `--keep -1x2` reaches the check) and checked
//! here rather than by clap, so that every bad input gives one line of error (clap's own
//! messages span several lines).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use scope::matrix::{self, Matrix};
use scope_dct::{Dct2Plan, DctError, Order};

/// Arguments of `scope dct`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input matrix (required): numeric CSV, no header, one matrix row per line.
    #[arg(long, value_name = "X.csv")]
    pub input: Option<PathBuf>,
    /// Keep the top-left K1xK2 block, e.g. 6x9 (1 <= K1 <= rows, 1 <= K2 <= columns).
    #[arg(long, value_name = "K1xK2", allow_hyphen_values = true)]
    pub keep: Option<String>,
    /// Keep the smallest block whose retained-energy ratio is at least R (0 <= R <= 1): all rows
    /// (or --rows) and the smallest such number of columns K2.
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub energy: Option<String>,
    /// With --energy: the number of rows K1 to keep (default: all).
    #[arg(long, value_name = "K1", allow_hyphen_values = true)]
    pub rows: Option<String>,
    /// Keep the whole transform (all rows and columns).
    #[arg(long)]
    pub full: bool,
    /// Flattening order, `row` (default; the authors' release) or `col` (the paper's text):
    /// the output read row by row lists the coefficients in this order (`col` writes the
    /// block transposed).
    #[arg(long, value_name = "row|col", allow_hyphen_values = true)]
    pub order: Option<String>,
    /// Output CSV file (default: stdout).
    #[arg(long, value_name = "C.csv")]
    pub out: Option<PathBuf>,
}

/// How the block is chosen.
enum BlockChoice {
    Keep(usize, usize),
    Energy { ratio: f64, rows: Option<usize> },
    Full,
}

/// Parses `K1xK2` (`x` or `X`).
fn parse_keep(s: &str) -> anyhow::Result<(usize, usize)> {
    let bad =
        || anyhow::anyhow!("--keep {s:?}: expected K1xK2 with two positive integers, e.g. 6x9");
    let (a, b) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let k1 = a.trim().parse::<usize>().map_err(|_| bad())?;
    let k2 = b.trim().parse::<usize>().map_err(|_| bad())?;
    Ok((k1, k2))
}

fn parse_choice(args: &Args) -> anyhow::Result<BlockChoice> {
    let given = [args.keep.is_some(), args.energy.is_some(), args.full]
        .iter()
        .filter(|g| **g)
        .count();
    if given == 0 {
        bail!("choose the block: --keep K1xK2 (e.g. 6x9), --energy R (e.g. 0.95) or --full");
    }
    if given > 1 {
        bail!("--keep, --energy and --full are mutually exclusive; give exactly one");
    }
    if args.rows.is_some() && args.energy.is_none() {
        bail!("--rows only applies with --energy");
    }
    if let Some(k) = &args.keep {
        let (k1, k2) = parse_keep(k)?;
        return Ok(BlockChoice::Keep(k1, k2));
    }
    if let Some(r) = &args.energy {
        let ratio: f64 = r
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| (0.0..=1.0).contains(v))
            .with_context(|| format!("--energy {r:?}: expected a number in 0..=1, e.g. 0.95"))?;
        let rows = match &args.rows {
            None => None,
            Some(s) => Some(
                s.trim()
                    .parse::<usize>()
                    .ok()
                    .filter(|k| *k >= 1)
                    .with_context(|| format!("--rows {s:?}: expected a positive integer"))?,
            ),
        };
        return Ok(BlockChoice::Energy { ratio, rows });
    }
    Ok(BlockChoice::Full)
}

fn parse_order(s: Option<&str>) -> anyhow::Result<Order> {
    match s.map(str::trim) {
        None | Some("row") => Ok(Order::RowMajor),
        Some("col") => Ok(Order::ColMajor),
        Some(other) => bail!("--order {other:?}: expected row or col"),
    }
}

/// Turns a transform error into a one-line message in the user's terms (1-based positions).
fn dct_error(path: &Path, e: DctError) -> anyhow::Error {
    match e {
        DctError::NonFinite { row, col, value } => anyhow::anyhow!(
            "{}: row {}, column {}: value {value} is not finite",
            path.display(),
            row + 1,
            col + 1
        ),
        other => anyhow::anyhow!("{}: {other}", path.display()),
    }
}

/// Runs `scope dct`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Some(input) = args.input.clone() else {
        bail!("--input X.csv is required");
    };
    let choice = parse_choice(&args)?;
    let order = parse_order(args.order.as_deref())?;

    let x = matrix::read_csv(&input).map_err(|e| match e {
        e @ matrix::MatrixError::Io { .. } => anyhow::anyhow!("{e}"),
        e => anyhow::anyhow!("{}: {e}", input.display()),
    })?;
    let (n, m) = (x.rows, x.cols);
    // The full transform gives the energy ratio for any block (and the block itself for --full).
    let full = scope_dct::dct2(&x.data, n, m).map_err(|e| dct_error(&input, e))?;

    let (k1, k2) = match choice {
        BlockChoice::Keep(k1, k2) => {
            for (name, k, len, what) in [("K1", k1, n, "rows"), ("K2", k2, m, "columns")] {
                if k == 0 || k > len {
                    bail!(
                        "--keep {k1}x{k2}: {name} = {k} is out of range for a {n}x{m} input: allowed 1..={len} ({what})"
                    );
                }
            }
            (k1, k2)
        }
        BlockChoice::Energy { ratio, rows } => {
            let k1 = rows.unwrap_or(n);
            if k1 > n {
                bail!("--rows {k1}: out of range for a {n}x{m} input: allowed 1..={n}");
            }
            let (k2, rho) =
                scope_dct::smallest_k2_for_ratio(&full, n, m, k1, ratio).map_err(|e| match e {
                    DctError::ThresholdUnreachable { best, .. } => anyhow::anyhow!(
                        "--energy {ratio}: not reachable with {k1} of {n} rows (at most {best:.6}); use more --rows"
                    ),
                    e => dct_error(&input, e),
                })?;
            eprintln!(
                "--energy {ratio}: chose k2 = {k2}, the smallest with rho >= {ratio} for k1 = {k1} rows (rho = {rho:.6})"
            );
            (k1, k2)
        }
        BlockChoice::Full => (n, m),
    };

    let block = if (k1, k2) == (n, m) {
        full.clone()
    } else {
        // The same planned transform (and the same numbers) a policy's Compressor uses.
        let mut plan = Dct2Plan::new(n, m, k1, k2).map_err(|e| dct_error(&input, e))?;
        let mut b = vec![0.0; k1 * k2];
        plan.process(&x.data, &mut b)
            .map_err(|e| dct_error(&input, e))?;
        b
    };
    let rho =
        scope_dct::retained_energy_ratio(&full, n, m, k1, k2).map_err(|e| dct_error(&input, e))?;

    let out = match order {
        Order::RowMajor => Matrix::new(k1, k2, block)?,
        Order::ColMajor => {
            let mut t = vec![0.0; k1 * k2];
            order.flatten(&block, k1, k2, &mut t)?;
            Matrix::new(k2, k1, t)?
        }
    };
    match &args.out {
        Some(path) => matrix::write_csv(path, &out)?,
        None => {
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(out.to_csv().as_bytes())
                .and_then(|()| stdout.flush())
                .context("writing to stdout")?;
        }
    }
    eprintln!(
        "kept {k1}x{k2} of {n}x{m} coefficients ({} of {}, {:.2}%); retained energy ratio rho = {rho:.6}",
        k1 * k2,
        n * m,
        100.0 * (k1 * k2) as f64 / (n * m) as f64
    );
    Ok(())
}
