//! Planned 3D transforms for tensor inputs, the extension the SCOPE paper names.

use rustdct::DctPlanner;

use crate::axis::{Axis, Kernel};
use crate::error::DctError;
use crate::plan2d::{Path, check_block, check_len, check_shape, first_non_finite};

fn kernel(path: Path, len: usize, k: usize) -> Kernel {
    match path {
        Path::Auto => Axis::auto_kernel(len, k),
        Path::Fft => Kernel::Fft,
        Path::Partial => Kernel::Direct,
    }
}

fn check_finite3(x: &[f64], m: usize, p: usize) -> Result<(), DctError> {
    match first_non_finite(x) {
        None => Ok(()),
        Some(idx) => Err(DctError::NonFinite3d {
            i: idx / (m * p),
            j: (idx / p) % m,
            l: idx % p,
            value: x[idx],
        }),
    }
}

fn axes(dims: [usize; 3], block: [usize; 3], path: Path) -> Result<[Axis; 3], DctError> {
    check_shape(&dims)?;
    check_block("k1", block[0], dims[0], "N (first axis)")?;
    check_block("k2", block[1], dims[1], "M (second axis)")?;
    check_block("k3", block[2], dims[2], "P (third axis)")?;
    let mut planner = DctPlanner::new();
    Ok([0, 1, 2].map(|a| {
        Axis::new(
            dims[a],
            block[a],
            kernel(path, dims[a], block[a]),
            &mut planner,
        )
    }))
}

/// Planned orthonormal 3D DCT-II of an `N × M × P` row-major tensor (index `(i·M + j)·P + l`),
/// keeping the `k1 × k2 × k3` low-frequency corner:
///
/// ```text
/// C[u,v,w] = a(u) b(v) c(w) Σ_i Σ_j Σ_l X[i,j,l]
///            cos(π(2i+1)u / 2N) cos(π(2j+1)v / 2M) cos(π(2l+1)w / 2P)
/// ```
///
/// with the orthonormal factors of [`crate::Dct2Plan`] on each axis
/// (`= scipy.fft.dctn(X, norm="ortho")[:k1, :k2, :k3]`). Computed separably, one axis pass at a
/// time (P, then M, then N), each pass truncating to its kept count so the later passes work
/// on less data. No allocation per call.
#[derive(Debug, Clone)]
pub struct Dct2Plan3d {
    dims: [usize; 3],
    block: [usize; 3],
    axes: [Axis; 3],
    tmp_a: Vec<f64>,
    tmp_b: Vec<f64>,
    buf: Vec<f64>,
    scratch: Vec<f64>,
}

impl Dct2Plan3d {
    /// Plans `N × M × P → k1 × k2 × k3` with the automatic kernel choice per axis.
    ///
    /// Errors: [`DctError::InvalidShape`] for a zero dimension, [`DctError::BlockTooLarge`]
    /// unless `1 <= k_a <= dim_a` on every axis.
    pub fn new(dims: [usize; 3], block: [usize; 3]) -> Result<Self, DctError> {
        Self::with_path(dims, block, Path::Auto)
    }

    /// Plans with the given path for all three axes.
    pub fn with_path(dims: [usize; 3], block: [usize; 3], path: Path) -> Result<Self, DctError> {
        let axes = axes(dims, block, path)?;
        let [n, m, p] = dims;
        let [_, k2, k3] = block;
        let scratch = axes.iter().map(Axis::scratch_len).max().unwrap_or(0);
        Ok(Dct2Plan3d {
            dims,
            block,
            axes,
            tmp_a: vec![0.0; n * m * k3],
            tmp_b: vec![0.0; n * k2 * k3],
            buf: vec![0.0; n.max(m).max(p)],
            scratch: vec![0.0; scratch],
        })
    }

    /// Input shape `[N, M, P]`.
    pub fn shape(&self) -> [usize; 3] {
        self.dims
    }

    /// Kept block `[k1, k2, k3]`.
    pub fn block(&self) -> [usize; 3] {
        self.block
    }

    /// Output length `k1 · k2 · k3`.
    pub fn output_len(&self) -> usize {
        self.block.iter().product()
    }

    /// Computes the kept block, row-major (`out[(u·k2 + v)·k3 + w] = C[u,v,w]`).
    ///
    /// Errors: [`DctError::LengthMismatch`], [`DctError::NonFinite3d`] naming the first bad
    /// value.
    pub fn process(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), DctError> {
        let [n, m, p] = self.dims;
        let [_, k2, k3] = self.block;
        check_len("input", n * m * p, x.len())?;
        check_len("output", self.output_len(), out.len())?;
        check_finite3(x, m, p)?;
        let (buf, scratch) = (&mut self.buf[..], &mut self.scratch[..]);
        let [ax_n, ax_m, ax_p] = &self.axes;
        ax_p.forward(x, n * m, 1, &mut self.tmp_a, buf, scratch);
        ax_m.forward(&self.tmp_a, n, k3, &mut self.tmp_b, buf, scratch);
        ax_n.forward(&self.tmp_b, 1, k2 * k3, out, buf, scratch);
        Ok(())
    }
}

/// Planned reconstruction of an `N × M × P` tensor from its `k1 × k2 × k3` block (orthonormal
/// 3D DCT-III of the zero-padded block), the inverse of [`Dct2Plan3d`].
#[derive(Debug, Clone)]
pub struct Idct2Plan3d {
    dims: [usize; 3],
    block: [usize; 3],
    axes: [Axis; 3],
    tmp_a: Vec<f64>,
    tmp_b: Vec<f64>,
    buf: Vec<f64>,
    scratch: Vec<f64>,
}

impl Idct2Plan3d {
    /// Plans `k1 × k2 × k3 → N × M × P`. Same errors as [`Dct2Plan3d::new`].
    pub fn new(dims: [usize; 3], block: [usize; 3]) -> Result<Self, DctError> {
        let axes = axes(dims, block, Path::Auto)?;
        let [n, m, p] = dims;
        let [_, k2, k3] = block;
        let scratch = axes.iter().map(Axis::scratch_len).max().unwrap_or(0);
        Ok(Idct2Plan3d {
            dims,
            block,
            axes,
            tmp_a: vec![0.0; n * k2 * k3],
            tmp_b: vec![0.0; n * m * k3],
            buf: vec![0.0; n.max(m).max(p)],
            scratch: vec![0.0; scratch],
        })
    }

    /// Reconstructs: `block` row-major `k1 × k2 × k3`, `out` row-major `N × M × P`.
    pub fn process(&mut self, block: &[f64], out: &mut [f64]) -> Result<(), DctError> {
        let [n, m, p] = self.dims;
        let [k1, k2, k3] = self.block;
        check_len("coefficients", k1 * k2 * k3, block.len())?;
        check_len("output", n * m * p, out.len())?;
        check_finite3(block, k2, k3)?;
        let (buf, scratch) = (&mut self.buf[..], &mut self.scratch[..]);
        let [ax_n, ax_m, ax_p] = &self.axes;
        ax_n.inverse(block, 1, k2 * k3, &mut self.tmp_a, buf, scratch);
        ax_m.inverse(&self.tmp_a, n, k3, &mut self.tmp_b, buf, scratch);
        ax_p.inverse(&self.tmp_b, n * m, 1, out, buf, scratch);
        Ok(())
    }
}
