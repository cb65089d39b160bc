//! Planned 2D transforms: [`Dct2Plan`] (forward, kept block) and [`Idct2Plan`] (reconstruction).

use rustdct::DctPlanner;

use crate::axis::{Axis, Kernel};
use crate::error::DctError;

/// Which algorithm a plan uses, as requested by the caller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Path {
    /// Pick, for each axis, the kernel the cost model says is faster (see the crate docs,
    /// "Choosing the path"), and the cheaper order of the two axis passes.
    #[default]
    Auto,
    /// rustdct's FFT-based DCT-II along both axes, then truncate.
    Fft,
    /// The direct partial product `D_N[:k1] · X · D_M[:k2]ᵀ` with precomputed basis rows.
    Partial,
}

/// Checks a 2D shape and returns its element count.
pub(crate) fn check_shape(dims: &[usize]) -> Result<usize, DctError> {
    let bad = || DctError::InvalidShape {
        shape: dims
            .iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>()
            .join("x"),
    };
    if dims.contains(&0) {
        return Err(bad());
    }
    dims.iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .ok_or_else(bad)
}

/// Checks that `1 <= k <= len`.
pub(crate) fn check_block(
    name: &'static str,
    k: usize,
    len: usize,
    axis: &'static str,
) -> Result<(), DctError> {
    if k == 0 || k > len {
        Err(DctError::BlockTooLarge { name, k, len, axis })
    } else {
        Ok(())
    }
}

/// Checks a slice length.
pub(crate) fn check_len(
    what: &'static str,
    expected: usize,
    actual: usize,
) -> Result<(), DctError> {
    if expected == actual {
        Ok(())
    } else {
        Err(DctError::LengthMismatch {
            what,
            expected,
            actual,
        })
    }
}

/// Index of the first NaN or infinity in `x`, if any.
///
/// Scans in blocks without an early exit inside a block, so the test vectorises (a plain
/// `position` loop costs about a cycle per element, a third of the whole 6×450 transform);
/// only a block known to hold a bad value is searched element by element.
pub(crate) fn first_non_finite(x: &[f64]) -> Option<usize> {
    const EXP: u64 = 0x7ff0_0000_0000_0000; // all exponent bits set <=> NaN or ±inf
    const BLOCK: usize = 256;
    for (b, chunk) in x.chunks(BLOCK).enumerate() {
        let bad = chunk
            .iter()
            .fold(0u64, |acc, v| acc | u64::from(v.to_bits() & EXP == EXP));
        if bad != 0 {
            return chunk
                .iter()
                .position(|v| !v.is_finite())
                .map(|i| b * BLOCK + i);
        }
    }
    None
}

/// Returns the first non-finite value of a row-major `rows × cols` matrix as an error.
pub(crate) fn check_finite(x: &[f64], cols: usize) -> Result<(), DctError> {
    match first_non_finite(x) {
        None => Ok(()),
        Some(i) => Err(DctError::NonFinite {
            row: i / cols,
            col: i % cols,
            value: x[i],
        }),
    }
}

fn kernels_for(path: Path, len: usize, k: usize) -> Kernel {
    match path {
        Path::Auto => Axis::auto_kernel(len, k),
        Path::Fft => Kernel::Fft,
        Path::Partial => Kernel::Direct,
    }
}

/// The two planned axes of an `N × M ↔ k1 × k2` transform and its work buffers, shared by the
/// forward and the inverse plan.
#[derive(Debug, Clone)]
struct Axes {
    rows: Axis,
    cols: Axis,
    /// The intermediate is `N × k2`: the forward transform contracts M first, the inverse
    /// expands N first. Otherwise it is `k1 × M`. The cost model picks the cheaper; both
    /// directions make the same choice, as their costs are the same sums.
    via_n_k2: bool,
    tmp: Vec<f64>,
    buf: Vec<f64>,
    scratch: Vec<f64>,
}

impl Axes {
    fn plan(
        n: usize,
        m: usize,
        k1: usize,
        k2: usize,
        path: Path,
        planner: &mut DctPlanner<f64>,
    ) -> Axes {
        let rows = Axis::new(n, k1, kernels_for(path, n, k1), planner);
        let cols = Axis::new(m, k2, kernels_for(path, m, k2), planner);
        // Do the pass that shrinks (or, inverse, keeps small) the data most on the small side.
        let cost_via_n_k2 = cols.cost(n) + rows.cost(k2);
        let cost_via_k1_m = rows.cost(m) + cols.cost(k1);
        let via_n_k2 = cost_via_n_k2 <= cost_via_k1_m;
        let tmp_len = if via_n_k2 { n * k2 } else { k1 * m };
        let scratch_len = rows.scratch_len().max(cols.scratch_len());
        Axes {
            rows,
            cols,
            via_n_k2,
            tmp: vec![0.0; tmp_len],
            buf: vec![0.0; n.max(m)],
            scratch: vec![0.0; scratch_len],
        }
    }
}

/// Planned orthonormal 2D DCT-II of an `N × M` row-major matrix, keeping the top-left
/// `k1 × k2` block:
///
/// ```text
/// C[u,v] = a(u) b(v) Σ_x Σ_y X[x,y] cos(π(2x+1)u / 2N) cos(π(2y+1)v / 2M),   u < k1, v < k2
/// a(0) = sqrt(1/N), a(u>0) = sqrt(2/N); b likewise with M
/// ```
///
/// i.e. `C = D_N[:k1] · X · D_M[:k2]ᵀ`, the same numbers as
/// `scipy.fft.dctn(X, norm="ortho")[:k1, :k2]` (checked to 1e-12 relative against a committed
/// scipy fixture). The transform is
/// orthonormal: the full block keeps the energy, `Σ C² = Σ X²`.
///
/// Planning allocates the basis rows / rustdct plans and all scratch space once;
/// [`Dct2Plan::process`] allocates nothing. Each axis is computed either by rustdct's FFT-based
/// DCT-II of the whole axis followed by truncation, or by dot products with the `k` kept basis
/// rows ("partial" path, `O(N·M·k2)`), whichever the cost model in the crate docs
/// ("Choosing the path") predicts to be faster; [`Dct2Plan::with_path`] forces one. For the
/// paper's 6×450 → 6×9 the partial path is chosen.
///
/// ```
/// use scope_dct::Dct2Plan;
/// let x: Vec<f64> = (0..6 * 450).map(|i| (i as f64 * 0.01).sin()).collect();
/// let mut plan = Dct2Plan::new(6, 450, 6, 9)?;
/// let mut c = vec![0.0; 6 * 9];
/// plan.process(&x, &mut c)?;
/// # Ok::<(), scope_dct::DctError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Dct2Plan {
    n: usize,
    m: usize,
    k1: usize,
    k2: usize,
    axes: Axes,
}

impl Dct2Plan {
    /// Plans `N × M → k1 × k2` with the automatic path choice.
    ///
    /// Errors: [`DctError::InvalidShape`] if `n` or `m` is 0, [`DctError::BlockTooLarge`] unless
    /// `1 <= k1 <= n` and `1 <= k2 <= m`.
    pub fn new(n: usize, m: usize, k1: usize, k2: usize) -> Result<Self, DctError> {
        Self::with_path(n, m, k1, k2, Path::Auto)
    }

    /// Plans `N × M → k1 × k2` with the given path (benchmarks and tests force one).
    pub fn with_path(
        n: usize,
        m: usize,
        k1: usize,
        k2: usize,
        path: Path,
    ) -> Result<Self, DctError> {
        Self::with_planner(n, m, k1, k2, path, &mut DctPlanner::new())
    }

    /// Like [`Dct2Plan::with_path`], reusing a rustdct planner (and its cached FFT plans).
    pub fn with_planner(
        n: usize,
        m: usize,
        k1: usize,
        k2: usize,
        path: Path,
        planner: &mut DctPlanner<f64>,
    ) -> Result<Self, DctError> {
        check_shape(&[n, m])?;
        check_block("k1", k1, n, "N (rows)")?;
        check_block("k2", k2, m, "M (columns)")?;
        let axes = Axes::plan(n, m, k1, k2, path, planner);
        Ok(Dct2Plan { n, m, k1, k2, axes })
    }

    /// Input shape `(N, M)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.n, self.m)
    }

    /// Kept block `(k1, k2)`.
    pub fn block(&self) -> (usize, usize) {
        (self.k1, self.k2)
    }

    /// Length of the input slice, `N · M`.
    pub fn input_len(&self) -> usize {
        self.n * self.m
    }

    /// Length of the output slice, `k1 · k2`.
    pub fn output_len(&self) -> usize {
        self.k1 * self.k2
    }

    /// The kernels chosen for the row axis (length N) and the column axis (length M).
    pub fn kernels(&self) -> (Kernel, Kernel) {
        (self.axes.rows.kernel, self.axes.cols.kernel)
    }

    /// Computes the kept block: `x` is the row-major `N × M` input, `out` receives the row-major
    /// `k1 × k2` block (`out[u·k2 + v] = C[u, v]`). No allocation.
    ///
    /// Errors: [`DctError::LengthMismatch`] for wrong slice lengths, [`DctError::NonFinite`]
    /// naming the first NaN/inf of `x` (nothing is written to `out` then).
    pub fn process(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), DctError> {
        check_len("input", self.n * self.m, x.len())?;
        check_len("output", self.k1 * self.k2, out.len())?;
        check_finite(x, self.m)?;
        self.process_finite(x, out);
        Ok(())
    }

    /// [`Dct2Plan::process`] without the checks (lengths and finiteness already verified).
    pub(crate) fn process_finite(&mut self, x: &[f64], out: &mut [f64]) {
        let Axes {
            rows,
            cols,
            via_n_k2,
            tmp,
            buf,
            scratch,
        } = &mut self.axes;
        if *via_n_k2 {
            cols.forward(x, self.n, 1, tmp, buf, scratch);
            rows.forward(tmp, 1, self.k2, out, buf, scratch);
        } else {
            rows.forward(x, 1, self.m, tmp, buf, scratch);
            cols.forward(tmp, self.k1, 1, out, buf, scratch);
        }
    }
}

/// Planned reconstruction from a kept block: the orthonormal 2D DCT-III (inverse DCT-II) of the
/// `k1 × k2` block zero-padded to `N × M`:
///
/// ```text
/// X̂[x,y] = Σ_{u<k1} Σ_{v<k2} a(u) b(v) C[u,v] cos(π(2x+1)u / 2N) cos(π(2y+1)v / 2M)
///        = (D_N[:k1]ᵀ · C · D_M[:k2])[x,y]
/// ```
///
/// (`scipy.fft.idctn(C_padded, norm="ortho")`). For the full block this inverts [`Dct2Plan`]
/// exactly (up to rounding); for a truncated block `X̂` is the least-squares projection of `X`
/// onto the kept basis images `d_u d_vᵀ`. No allocation per call.
#[derive(Debug, Clone)]
pub struct Idct2Plan {
    n: usize,
    m: usize,
    k1: usize,
    k2: usize,
    axes: Axes,
}

impl Idct2Plan {
    /// Plans `k1 × k2 → N × M` with the automatic kernel choice. Same errors as
    /// [`Dct2Plan::new`].
    pub fn new(n: usize, m: usize, k1: usize, k2: usize) -> Result<Self, DctError> {
        Self::with_path(n, m, k1, k2, Path::Auto)
    }

    /// Plans `k1 × k2 → N × M` with the given path.
    pub fn with_path(
        n: usize,
        m: usize,
        k1: usize,
        k2: usize,
        path: Path,
    ) -> Result<Self, DctError> {
        check_shape(&[n, m])?;
        check_block("k1", k1, n, "N (rows)")?;
        check_block("k2", k2, m, "M (columns)")?;
        let axes = Axes::plan(n, m, k1, k2, path, &mut DctPlanner::new());
        Ok(Idct2Plan { n, m, k1, k2, axes })
    }

    /// Output shape `(N, M)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.n, self.m)
    }

    /// Input block `(k1, k2)`.
    pub fn block(&self) -> (usize, usize) {
        (self.k1, self.k2)
    }

    /// Reconstructs: `block` is the row-major `k1 × k2` coefficient block, `out` receives the
    /// row-major `N × M` matrix. Errors: [`DctError::LengthMismatch`], [`DctError::NonFinite`]
    /// (position inside the block).
    pub fn process(&mut self, block: &[f64], out: &mut [f64]) -> Result<(), DctError> {
        check_len("coefficients", self.k1 * self.k2, block.len())?;
        check_len("output", self.n * self.m, out.len())?;
        check_finite(block, self.k2)?;
        let Axes {
            rows,
            cols,
            via_n_k2,
            tmp,
            buf,
            scratch,
        } = &mut self.axes;
        if *via_n_k2 {
            rows.inverse(block, 1, self.k2, tmp, buf, scratch);
            cols.inverse(tmp, self.n, 1, out, buf, scratch);
        } else {
            cols.inverse(block, self.k1, 1, tmp, buf, scratch);
            rows.inverse(tmp, 1, self.m, out, buf, scratch);
        }
        Ok(())
    }
}

/// One-shot full orthonormal 2D DCT-II of a row-major `N × M` matrix (allocates; plan with
/// [`Dct2Plan`] for repeated use). Returns the row-major `N × M` coefficients.
pub fn dct2(x: &[f64], n: usize, m: usize) -> Result<Vec<f64>, DctError> {
    let mut plan = Dct2Plan::new(n, m, n, m)?;
    let mut out = vec![0.0; n * m];
    plan.process(x, &mut out)?;
    Ok(out)
}

/// One-shot reconstruction of an `N × M` matrix from its top-left `k1 × k2` coefficient block
/// (row-major), zero-padding the rest (allocates; see [`Idct2Plan`]).
pub fn idct2(
    block: &[f64],
    k1: usize,
    k2: usize,
    n: usize,
    m: usize,
) -> Result<Vec<f64>, DctError> {
    let mut plan = Idct2Plan::new(n, m, k1, k2)?;
    let mut out = vec![0.0; n * m];
    plan.process(block, &mut out)?;
    Ok(out)
}
