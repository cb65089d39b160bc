//! The one-dimensional building block: a truncated orthonormal DCT-II (and its inverse) applied
//! along one axis of a row-major tensor.
//!
//! Every plan of the crate (2D, 3D, forward, inverse) is a sequence of these axis passes, because
//! the orthonormal DCT is separable: `C = D_N · X · D_Mᵀ` is "transform the rows, then the
//! columns". A tensor is viewed as `(outer, len, inner)`: `len` is the axis being transformed,
//! `outer` the product of the dimensions before it and `inner` the product of those after it.

use std::sync::Arc;

use rustdct::{DctPlanner, TransformType2And3};

/// How one axis of a plan is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// rustdct's FFT-based DCT-II of the whole axis (`O(len log len)` per fiber), then the first
    /// `k` outputs are kept.
    Fft,
    /// Dot products with the `k` precomputed orthonormal basis rows (`O(k · len)` per fiber):
    /// cheaper when only a few low frequencies are kept.
    Direct,
}

/// Orthonormal DCT-II scale factor of frequency `u` on an axis of length `len`:
/// `a(0) = sqrt(1/len)`, `a(u > 0) = sqrt(2/len)`.
pub(crate) fn ortho_scale(len: usize, u: usize) -> f64 {
    if u == 0 {
        (1.0 / len as f64).sqrt()
    } else {
        (2.0 / len as f64).sqrt()
    }
}

/// `cos(π (2x+1) u / (2 len))`, with the argument reduced exactly in integers first so that the
/// basis stays accurate to an ulp even for high frequencies on long axes.
pub(crate) fn dct_cos(len: usize, x: usize, u: usize) -> f64 {
    let period = 4 * len as u128; // cos(π r / (2 len)) has period 4 len in r
    let mut r = ((2 * x as u128 + 1) * u as u128) % period;
    let half = 2 * len as u128;
    if r > half {
        r = period - r; // cos(2π - a) = cos(a)
    }
    // Now r in [0, 2 len], angle in [0, π]; fold to [0, π/2] so cos is evaluated where it is best.
    let (r, sign) = if r > len as u128 {
        (half - r, -1.0)
    } else {
        (r, 1.0)
    };
    sign * (std::f64::consts::PI * r as f64 / half as f64).cos()
}

/// Orthonormal DCT-II basis row `u` of length `len`: `d_u[x] = a(u) cos(π (2x+1) u / (2 len))`.
/// The rows `0..len` form the orthogonal matrix `D_len`.
pub fn basis_row(len: usize, u: usize) -> Vec<f64> {
    let s = ortho_scale(len, u);
    (0..len).map(|x| s * dct_cos(len, x, u)).collect()
}

/// Sum of products, with eight independent partial sums so that the compiler can keep several
/// vector registers busy (a single running sum would serialise on the add latency).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for i in 0..8 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        tail += x * y;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// `y += a · x`, element-wise.
#[inline]
pub(crate) fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Relative cost of one multiply-add of the direct kernel, in the units of [`FFT_COST`].
/// Calibrated with `cargo bench -p scope-dct -- axis` (see the crate docs, "Choosing the path").
const DIRECT_COST: f64 = 1.0;
/// Cost of the FFT kernel per `len · log2(len)`, relative to one direct multiply-add.
const FFT_COST: f64 = 3.0;
/// Fixed cost of one FFT call plus copying the fiber in and out, per element.
const FFT_COPY_COST: f64 = 4.0;

/// One axis of a plan: length, kept count, kernel and what the kernel needs.
#[derive(Clone)]
pub(crate) struct Axis {
    pub(crate) len: usize,
    pub(crate) k: usize,
    pub(crate) kernel: Kernel,
    /// `k × len` row-major orthonormal basis rows (empty unless `kernel == Direct`).
    basis: Vec<f64>,
    /// rustdct plan of length `len` (only if `kernel == Fft`).
    fft: Option<Arc<dyn TransformType2And3<f64>>>,
    /// `a(0)` and `a(u > 0)`.
    s0: f64,
    s1: f64,
}

impl std::fmt::Debug for Axis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Axis")
            .field("len", &self.len)
            .field("k", &self.k)
            .field("kernel", &self.kernel)
            .finish()
    }
}

impl Axis {
    /// The kernel the cost model prefers for `fibers` transforms of length `len` keeping `k`.
    pub(crate) fn auto_kernel(len: usize, k: usize) -> Kernel {
        if Self::estimate(len, k, Kernel::Direct) <= Self::estimate(len, k, Kernel::Fft) {
            Kernel::Direct
        } else {
            Kernel::Fft
        }
    }

    /// Estimated cost of one fiber, in direct multiply-adds.
    pub(crate) fn estimate(len: usize, k: usize, kernel: Kernel) -> f64 {
        let l = len as f64;
        match kernel {
            Kernel::Direct => DIRECT_COST * l * k as f64,
            Kernel::Fft => FFT_COST * l * l.log2().max(1.0) + FFT_COPY_COST * l,
        }
    }

    pub(crate) fn new(len: usize, k: usize, kernel: Kernel, planner: &mut DctPlanner<f64>) -> Self {
        let (basis, fft) = match kernel {
            Kernel::Direct => {
                let mut b = Vec::with_capacity(k * len);
                for u in 0..k {
                    b.extend(basis_row(len, u));
                }
                (b, None)
            }
            Kernel::Fft => (Vec::new(), Some(planner.plan_dct2(len))),
        };
        Axis {
            len,
            k,
            kernel,
            basis,
            fft,
            s0: ortho_scale(len, 0),
            s1: if len > 1 { ortho_scale(len, 1) } else { 0.0 },
        }
    }

    /// Scratch length the FFT kernel needs (0 for the direct kernel).
    pub(crate) fn scratch_len(&self) -> usize {
        self.fft.as_ref().map_or(0, |p| p.get_scratch_len())
    }

    /// Estimated cost of transforming `fibers` fibers.
    pub(crate) fn cost(&self, fibers: usize) -> f64 {
        fibers as f64 * Self::estimate(self.len, self.k, self.kernel)
    }

    #[inline]
    fn scale(&self, u: usize) -> f64 {
        if u == 0 { self.s0 } else { self.s1 }
    }

    /// Forward pass: `src` has shape `(outer, len, inner)`, `dst` gets `(outer, k, inner)` with
    /// `dst[o, u, j] = Σ_x d_u[x] · src[o, x, j]` for `u < k`.
    ///
    /// `buf` needs at least `len` values and `scratch` at least [`Axis::scratch_len`]. The caller
    /// guarantees the slice lengths; this is internal.
    pub(crate) fn forward(
        &self,
        src: &[f64],
        outer: usize,
        inner: usize,
        dst: &mut [f64],
        buf: &mut [f64],
        scratch: &mut [f64],
    ) {
        let (len, k) = (self.len, self.k);
        debug_assert!(src.len() >= outer * len * inner && dst.len() >= outer * k * inner);
        match (&self.fft, inner) {
            (None, 1) => {
                for (row, out) in src
                    .chunks_exact(len)
                    .zip(dst.chunks_exact_mut(k))
                    .take(outer)
                {
                    for (o, b) in out.iter_mut().zip(self.basis.chunks_exact(len)) {
                        *o = dot(row, b);
                    }
                }
            }
            (None, _) => {
                for o in 0..outer {
                    let s = &src[o * len * inner..(o + 1) * len * inner];
                    let d = &mut dst[o * k * inner..(o + 1) * k * inner];
                    for (drow, b) in d.chunks_exact_mut(inner).zip(self.basis.chunks_exact(len)) {
                        drow.fill(0.0);
                        for (srow, &bx) in s.chunks_exact(inner).zip(b) {
                            axpy(drow, bx, srow);
                        }
                    }
                }
            }
            (Some(plan), _) => {
                let buf = &mut buf[..len];
                let scratch = &mut scratch[..plan.get_scratch_len()];
                for o in 0..outer {
                    for j in 0..inner {
                        let base = o * len * inner + j;
                        for (x, v) in buf.iter_mut().enumerate() {
                            *v = src[base + x * inner];
                        }
                        plan.process_dct2_with_scratch(buf, scratch);
                        let base = o * k * inner + j;
                        for (u, v) in buf.iter().take(k).enumerate() {
                            dst[base + u * inner] = v * self.scale(u);
                        }
                    }
                }
            }
        }
    }

    /// Inverse pass (orthonormal DCT-III of the zero-padded coefficients): `src` has shape
    /// `(outer, k, inner)`, `dst` gets `(outer, len, inner)` with
    /// `dst[o, x, j] = Σ_{u<k} d_u[x] · src[o, u, j]`.
    pub(crate) fn inverse(
        &self,
        src: &[f64],
        outer: usize,
        inner: usize,
        dst: &mut [f64],
        buf: &mut [f64],
        scratch: &mut [f64],
    ) {
        let (len, k) = (self.len, self.k);
        debug_assert!(src.len() >= outer * k * inner && dst.len() >= outer * len * inner);
        match (&self.fft, inner) {
            (None, 1) => {
                for (c, out) in src
                    .chunks_exact(k)
                    .zip(dst.chunks_exact_mut(len))
                    .take(outer)
                {
                    out.fill(0.0);
                    for (&cu, b) in c.iter().zip(self.basis.chunks_exact(len)) {
                        axpy(out, cu, b);
                    }
                }
            }
            (None, _) => {
                for o in 0..outer {
                    let s = &src[o * k * inner..(o + 1) * k * inner];
                    let d = &mut dst[o * len * inner..(o + 1) * len * inner];
                    for (x, drow) in d.chunks_exact_mut(inner).enumerate() {
                        drow.fill(0.0);
                        for (u, srow) in s.chunks_exact(inner).enumerate() {
                            axpy(drow, self.basis[u * len + x], srow);
                        }
                    }
                }
            }
            (Some(plan), _) => {
                let buf = &mut buf[..len];
                let scratch = &mut scratch[..plan.get_scratch_len()];
                for o in 0..outer {
                    for j in 0..inner {
                        buf.fill(0.0);
                        let base = o * k * inner + j;
                        for (u, v) in buf.iter_mut().take(k).enumerate() {
                            // rustdct's DCT-III halves the first input: y0/2 + Σ y_u cos(..).
                            let f = if u == 0 { 2.0 * self.s0 } else { self.s1 };
                            *v = src[base + u * inner] * f;
                        }
                        plan.process_dct3_with_scratch(buf, scratch);
                        let base = o * len * inner + j;
                        for (x, v) in buf.iter().enumerate() {
                            dst[base + x * inner] = *v;
                        }
                    }
                }
            }
        }
    }
}
