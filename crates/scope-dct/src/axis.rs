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

/// Number of independent partial sums per dot product: one AVX register of f64.
const LANES: usize = 4;

/// `R × V` dot products of `R` data rows with `V` basis rows at once (all of the same length).
///
/// Each dot product uses [`LANES`] partial sums (lane `l` takes the terms `y ≡ l mod LANES`),
/// combined as `(s0 + s2) + (s1 + s3)` plus the tail: a fixed order, so every kernel returns
/// bit-identical results whatever the blocking or the instruction set. Loading a chunk of every row once and using it
/// `V` (or `R`) times is what makes the partial path fast: a plain dot product does two loads
/// per multiply-add and is bound by load bandwidth.
#[inline(always)]
fn dots<const R: usize, const V: usize>(x: [&[f64]; R], b: [&[f64]; V]) -> [[f64; V]; R] {
    let len = b[0].len();
    let body = len - len % LANES;
    let mut acc = [[[0.0f64; LANES]; V]; R];
    let mut y = 0;
    while y < body {
        let bc: [[f64; LANES]; V] = std::array::from_fn(|v| {
            let c = &b[v][y..y + LANES];
            [c[0], c[1], c[2], c[3]]
        });
        for r in 0..R {
            let c = &x[r][y..y + LANES];
            let xc = [c[0], c[1], c[2], c[3]];
            for v in 0..V {
                for l in 0..LANES {
                    acc[r][v][l] += xc[l] * bc[v][l];
                }
            }
        }
        y += LANES;
    }
    let mut out = [[0.0; V]; R];
    for r in 0..R {
        for v in 0..V {
            let a = &acc[r][v];
            let mut tail = 0.0;
            for t in body..len {
                tail += x[r][t] * b[v][t];
            }
            out[r][v] = ((a[0] + a[2]) + (a[1] + a[3])) + tail;
        }
    }
    out
}

/// An `R × V` block of dot products ([`dots`] or its AVX build).
trait DotsKernel: Copy {
    fn run<const R: usize, const V: usize>(self, x: [&[f64]; R], b: [&[f64]; V]) -> [[f64; V]; R];
}

/// The portable kernel, [`dots`].
#[derive(Clone, Copy)]
struct Portable;

impl DotsKernel for Portable {
    #[inline(always)]
    fn run<const R: usize, const V: usize>(self, x: [&[f64]; R], b: [&[f64]; V]) -> [[f64; V]; R] {
        dots(x, b)
    }
}

/// The AVX kernel, [`dots_avx`]; only constructed inside [`forward_rows_avx`].
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx;

#[cfg(target_arch = "x86_64")]
impl DotsKernel for Avx {
    #[inline(always)]
    fn run<const R: usize, const V: usize>(self, x: [&[f64]; R], b: [&[f64]; V]) -> [[f64; V]; R] {
        // SAFETY: `Avx` values exist only in `forward_rows_avx`, which runs after runtime
        // detection of AVX.
        unsafe { dots_avx(x, b) }
    }
}

/// `dst[o·k + u] = dot(src row o, basis row u)` for all `outer` rows and `k` basis rows, in
/// blocks of 4 rows × 2 basis rows.
#[inline(always)]
fn forward_rows_generic(
    src: &[f64],
    outer: usize,
    len: usize,
    basis: &[f64],
    k: usize,
    dst: &mut [f64],
) {
    forward_rows_with(src, outer, len, basis, k, dst, Portable)
}

/// The 4 × 2 blocking of [`forward_rows_generic`], over a given block kernel.
#[inline(always)]
fn forward_rows_with(
    src: &[f64],
    outer: usize,
    len: usize,
    basis: &[f64],
    k: usize,
    dst: &mut [f64],
    kernel: impl DotsKernel,
) {
    macro_rules! block {
        ($r:literal, $v:literal, $o:expr, $u:expr) => {{
            let xs: [&[f64]; $r] =
                std::array::from_fn(|i| &src[($o + i) * len..($o + i + 1) * len]);
            let bs: [&[f64]; $v] =
                std::array::from_fn(|j| &basis[($u + j) * len..($u + j + 1) * len]);
            let res = kernel.run::<$r, $v>(xs, bs);
            for i in 0..$r {
                for j in 0..$v {
                    dst[($o + i) * k + $u + j] = res[i][j];
                }
            }
        }};
    }
    let mut o = 0;
    while o < outer {
        let rr = (outer - o).min(4);
        let mut u = 0;
        while u < k {
            let vv = (k - u).min(2);
            match (rr, vv) {
                (4, 2) => block!(4, 2, o, u),
                (4, _) => block!(4, 1, o, u),
                (3, 2) => block!(3, 2, o, u),
                (3, _) => block!(3, 1, o, u),
                (2, 2) => block!(2, 2, o, u),
                (2, _) => block!(2, 1, o, u),
                (_, 2) => block!(1, 2, o, u),
                _ => block!(1, 1, o, u),
            }
            u += vv;
        }
        o += rr;
    }
}

/// The AVX build of [`dots`]: the same lanes, the same order of operations (separate multiply
/// and add, never fused), so the results are bit-identical to the portable version; only the
/// four lanes live in one 256-bit register instead of being left to the auto-vectoriser.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn dots_avx<const R: usize, const V: usize>(x: [&[f64]; R], b: [&[f64]; V]) -> [[f64; V]; R] {
    use std::arch::x86_64::*;
    let len = b[0].len();
    // The loads below read x[r][y..y+4] and b[v][y..y+4] for y + 4 <= body <= len.
    assert!(x.iter().chain(b.iter()).all(|s| s.len() >= len));
    let body = len - len % LANES;
    let mut acc = [[_mm256_setzero_pd(); V]; R];
    let mut y = 0;
    while y < body {
        // SAFETY: y + LANES <= body <= every slice's length (asserted above).
        let bc: [__m256d; V] =
            std::array::from_fn(|v| unsafe { _mm256_loadu_pd(b[v].as_ptr().add(y)) });
        for r in 0..R {
            // SAFETY: as above.
            let xc = unsafe { _mm256_loadu_pd(x[r].as_ptr().add(y)) };
            for v in 0..V {
                acc[r][v] = _mm256_add_pd(acc[r][v], _mm256_mul_pd(xc, bc[v]));
            }
        }
        y += LANES;
    }
    let mut out = [[0.0; V]; R];
    for r in 0..R {
        for v in 0..V {
            let mut a = [0.0f64; LANES];
            // SAFETY: `a` has room for 4 f64.
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), acc[r][v]) };
            let mut tail = 0.0;
            for t in body..len {
                tail += x[r][t] * b[v][t];
            }
            out[r][v] = ((a[0] + a[2]) + (a[1] + a[3])) + tail;
        }
    }
    out
}

/// [`forward_rows_generic`] with the AVX kernel.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn forward_rows_avx(
    src: &[f64],
    outer: usize,
    len: usize,
    basis: &[f64],
    k: usize,
    dst: &mut [f64],
) {
    forward_rows_with(src, outer, len, basis, k, dst, Avx)
}

/// Whether the CPU running this process has AVX (checked once per plan).
fn has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `y += a · x`, element-wise.
#[inline]
pub(crate) fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Cost of one multiply-add of the direct kernel: the unit of the cost model.
const DIRECT_COST: f64 = 1.0;
/// Cost of the FFT kernel per `len · log2(len)`, in direct multiply-adds.
const FFT_COST: f64 = 2.0;
/// Cost of the FFT kernel per element independent of `log2(len)`: the call, the copies of the
/// fiber in and out, the scaling.
///
/// With these constants the direct kernel wins when `k <= 2·log2(len) + 32` (44 at len 64, 49
/// at 450, 54 at 2048). Calibrated with `cargo bench -p scope-dct -- crossover` (N = 6): the
/// measured crossover was at k2 ≈ 40–48 for M = 64 and M = 450 and above 64 for M = 2048,
/// i.e. rustdct's cost per element barely grows with the length in this range.
const FFT_COPY_COST: f64 = 32.0;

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
    /// The direct kernel may use its AVX build (detected at plan time).
    avx: bool,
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
    /// The kernel the cost model prefers for transforms of length `len` keeping `k`.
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
            avx: has_avx(),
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
                #[cfg(target_arch = "x86_64")]
                if self.avx {
                    // SAFETY: `avx` is only set after runtime detection of the feature.
                    unsafe { forward_rows_avx(src, outer, len, &self.basis, k, dst) };
                    return;
                }
                forward_rows_generic(src, outer, len, &self.basis, k, dst);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX build must give exactly the portable results (same lanes, no fused
    /// multiply-add), or results would depend on the machine.
    #[test]
    fn avx_and_portable_kernels_are_bit_identical() {
        let (outer, len, k) = (7, 453, 11); // odd sizes: every block shape and a tail
        let src: Vec<f64> = (0..outer * len)
            .map(|i| ((i * 37 % 101) as f64 - 50.0) / 7.0)
            .collect();
        let basis: Vec<f64> = (0..k).flat_map(|u| basis_row(len, u)).collect();
        let mut a = vec![0.0; outer * k];
        forward_rows_generic(&src, outer, len, &basis, k, &mut a);
        // An independent plain dot product, for the values (not the bits).
        for o in 0..outer {
            for u in 0..k {
                let plain: f64 = (0..len)
                    .map(|y| src[o * len + y] * basis[u * len + y])
                    .sum();
                assert!((a[o * k + u] - plain).abs() < 1e-12, "({o}, {u})");
            }
        }
        #[cfg(target_arch = "x86_64")]
        if has_avx() {
            let mut b = vec![0.0; outer * k];
            // SAFETY: AVX was detected just above.
            unsafe { forward_rows_avx(&src, outer, len, &basis, k, &mut b) };
            assert_eq!(a, b);
        }
    }

    #[test]
    fn reduced_cosine_matches_the_plain_formula() {
        for len in [1, 2, 7, 450, 1000] {
            for u in [0, 1, len / 2, len - 1] {
                for x in [0, len / 3, len - 1] {
                    let plain =
                        (std::f64::consts::PI * ((2 * x + 1) * u) as f64 / (2 * len) as f64).cos();
                    assert!((dct_cos(len, x, u) - plain).abs() < 1e-12, "{len} {x} {u}");
                }
            }
        }
    }

    #[test]
    fn cost_model_picks_direct_for_few_frequencies_only() {
        assert_eq!(Axis::auto_kernel(450, 9), Kernel::Direct);
        assert_eq!(Axis::auto_kernel(450, 49), Kernel::Direct);
        assert_eq!(Axis::auto_kernel(450, 60), Kernel::Fft);
        assert_eq!(Axis::auto_kernel(6, 6), Kernel::Direct);
        assert_eq!(Axis::auto_kernel(4096, 450), Kernel::Fft);
    }
}
