//! What the policy sees: flattening order, coefficient selection, and the [`Compressor`] that
//! combines them with a planned transform.

use std::cmp::Ordering;

use crate::error::DctError;
use crate::plan2d::{Dct2Plan, check_len};

/// How a `k1 × k2` block is flattened into the policy's input vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Order {
    /// `index = u·k2 + v` (numpy's default; the authors' release). With the paper's 6×9 block
    /// each leg's 9 values stay adjacent. Serde name `"row"`.
    #[default]
    #[cfg_attr(feature = "serde", serde(rename = "row"))]
    RowMajor,
    /// `index = v·k1 + u` (what the paper's text says). Serde name `"col"`.
    #[cfg_attr(feature = "serde", serde(rename = "col"))]
    ColMajor,
}

impl Order {
    /// Position of block entry `(u, v)` in the flattened vector of a `k1 × k2` block.
    pub fn position(self, u: usize, v: usize, k1: usize, k2: usize) -> usize {
        match self {
            Order::RowMajor => u * k2 + v,
            Order::ColMajor => v * k1 + u,
        }
    }

    /// Position in the flattened vector of the entry at row-major index `idx` of a
    /// `k1 × k2` block.
    pub fn position_of_index(self, idx: usize, k1: usize, k2: usize) -> usize {
        self.position(idx / k2, idx % k2, k1, k2)
    }

    /// Flattens a row-major `k1 × k2` block into `out` in this order. Both slices must have
    /// `k1·k2` values ([`DctError::LengthMismatch`] otherwise).
    pub fn flatten(
        self,
        block: &[f64],
        k1: usize,
        k2: usize,
        out: &mut [f64],
    ) -> Result<(), DctError> {
        check_len("block", k1 * k2, block.len())?;
        check_len("output", k1 * k2, out.len())?;
        match self {
            Order::RowMajor => out.copy_from_slice(block),
            Order::ColMajor => {
                for u in 0..k1 {
                    for v in 0..k2 {
                        out[v * k1 + u] = block[u * k2 + v];
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(feature = "serde")]
fn default_freeze() -> bool {
    true
}

/// Which coefficients of the `k1 × k2` block reach the policy.
///
/// Serde (feature `serde`): internally tagged by `mode`, e.g. `{ mode = "block" }`,
/// `{ mode = "topk", k = 20, freeze = true }` (`freeze` defaults to `true`),
/// `{ mode = "percentile", q = 50.0 }`; unknown fields are rejected.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "mode", rename_all = "lowercase", deny_unknown_fields)
)]
pub enum Selection {
    /// The whole top-left block, `k1·k2` values (the paper's method).
    #[default]
    Block,
    /// The `k` coefficients of largest magnitude `|C[u,v]|` inside the block (use `k1 = N`,
    /// `k2 = M` to choose from the whole matrix). Ties go to the lower row-major index, so the
    /// choice is deterministic. The output lists the chosen coefficients in the block's
    /// flattening order ([`Order`]); [`Compressor::mask`] tells which they are.
    TopK {
        /// How many coefficients, `1..=k1·k2`.
        k: usize,
        /// Choose the mask on the first call and keep it afterwards, so each policy input keeps
        /// its meaning over time. With `false` the mask is re-chosen on every call.
        #[cfg_attr(feature = "serde", serde(default = "default_freeze"))]
        freeze: bool,
    },
    /// Percentile sparsification: zero the `⌊q/100 · k1·k2⌋` smallest-magnitude coefficients of
    /// the block (ties: the higher row-major index is zeroed first, consistent with top-K),
    /// keeping the output length `k1·k2` and every input's position.
    Percentile {
        /// Percentage to zero, `0 <= q < 100`.
        q: f64,
    },
}

/// A planned transform plus selection and flattening: pose history in, policy input out.
///
/// ```
/// use scope_dct::{Compressor, Order, Selection};
/// let x: Vec<f64> = (0..6 * 450).map(|i| (i as f64 * 0.37).cos()).collect();
/// // The paper: 6×450 → 6×9 block, flattened row-major → 54 inputs.
/// let mut c = Compressor::new(6, 450, 6, 9, Selection::Block, Order::RowMajor)?;
/// let mut out = vec![0.0; c.output_len()];
/// c.compress(&x, &mut out)?;
/// assert_eq!(out.len(), 54);
/// // An ablation: the 20 largest of the 6×9 block, mask frozen after the first call.
/// let mut t = Compressor::new(6, 450, 6, 9, Selection::TopK { k: 20, freeze: true }, Order::RowMajor)?;
/// let mut out = vec![0.0; t.output_len()];
/// t.compress(&x, &mut out)?;
/// assert_eq!(t.mask().map(|m| m.len()), Some(20));
/// # Ok::<(), scope_dct::DctError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Compressor {
    plan: Dct2Plan,
    selection: Selection,
    order: Order,
    /// Last computed `k1 × k2` block, row-major, before selection.
    block: Vec<f64>,
    /// Index scratch for the selections.
    idx: Vec<usize>,
    /// Top-K: chosen row-major block indices, sorted by flattening position.
    mask: Vec<usize>,
    mask_set: bool,
    /// Percentile: how many coefficients are zeroed.
    zeroed: usize,
}

impl Compressor {
    /// Plans a compressor for `N × M` inputs keeping the `k1 × k2` block.
    ///
    /// Errors: those of [`Dct2Plan::new`], [`DctError::TopKOutOfRange`] unless
    /// `1 <= k <= k1·k2`, [`DctError::PercentileOutOfRange`] unless `0 <= q < 100`.
    pub fn new(
        n: usize,
        m: usize,
        k1: usize,
        k2: usize,
        selection: Selection,
        order: Order,
    ) -> Result<Self, DctError> {
        Self::with_plan(Dct2Plan::new(n, m, k1, k2)?, selection, order)
    }

    /// Builds a compressor around an existing plan (e.g. one with a forced path).
    pub fn with_plan(plan: Dct2Plan, selection: Selection, order: Order) -> Result<Self, DctError> {
        let len = plan.output_len();
        let mut zeroed = 0;
        match selection {
            Selection::Block => {}
            Selection::TopK { k, .. } => {
                if k == 0 || k > len {
                    return Err(DctError::TopKOutOfRange { k, max: len });
                }
            }
            Selection::Percentile { q } => {
                if !(0.0..100.0).contains(&q) {
                    return Err(DctError::PercentileOutOfRange { q });
                }
                zeroed = (((q / 100.0) * len as f64).floor() as usize).min(len - 1);
            }
        }
        let mask_cap = match selection {
            Selection::TopK { k, .. } => k,
            _ => 0,
        };
        Ok(Compressor {
            plan,
            selection,
            order,
            block: vec![0.0; len],
            idx: (0..len).collect(),
            mask: vec![0; mask_cap],
            mask_set: false,
            zeroed,
        })
    }

    /// Length of the compressed vector: `k1·k2` for [`Selection::Block`] and
    /// [`Selection::Percentile`], `k` for [`Selection::TopK`].
    pub fn output_len(&self) -> usize {
        match self.selection {
            Selection::TopK { k, .. } => k,
            _ => self.plan.output_len(),
        }
    }

    /// Input shape `(N, M)`.
    pub fn shape(&self) -> (usize, usize) {
        self.plan.shape()
    }

    /// Candidate block `(k1, k2)`.
    pub fn block_shape(&self) -> (usize, usize) {
        self.plan.block()
    }

    /// The selection mode.
    pub fn selection(&self) -> Selection {
        self.selection
    }

    /// The flattening order.
    pub fn order(&self) -> Order {
        self.order
    }

    /// The underlying transform plan.
    pub fn plan(&self) -> &Dct2Plan {
        &self.plan
    }

    /// The `k1 × k2` block (row-major, before selection) computed by the last successful
    /// [`Compressor::compress`]; zeros before the first.
    pub fn last_block(&self) -> &[f64] {
        &self.block
    }

    /// Top-K only: the chosen row-major indices into the `k1 × k2` block, listed in the order
    /// the output uses (the block's flattening order). `None` for other modes and before the
    /// first call. With `freeze = true` it stays fixed after the first call.
    pub fn mask(&self) -> Option<&[usize]> {
        match self.selection {
            Selection::TopK { .. } if self.mask_set => Some(&self.mask),
            _ => None,
        }
    }

    /// Top-K only: installs a mask (e.g. restored from a checkpoint) so that a frozen compressor
    /// continues with the same inputs. `mask` holds `k` distinct row-major block indices, in any
    /// order; they are re-sorted into flattening order. A compressor with `freeze = false`
    /// replaces it on the next call.
    ///
    /// Errors: [`DctError::InvalidMask`] for another mode, a wrong length, an index out of the
    /// block, or a repeated index.
    pub fn set_mask(&mut self, mask: &[usize]) -> Result<(), DctError> {
        let Selection::TopK { k, .. } = self.selection else {
            return Err(DctError::InvalidMask {
                reason: "the compressor does not use top-K selection".into(),
            });
        };
        let len = self.plan.output_len();
        if mask.len() != k {
            return Err(DctError::InvalidMask {
                reason: format!("{} indices given, expected k = {k}", mask.len()),
            });
        }
        if let Some(&bad) = mask.iter().find(|&&i| i >= len) {
            return Err(DctError::InvalidMask {
                reason: format!("index {bad} is outside the block (allowed 0..{len})"),
            });
        }
        let mut sorted = mask.to_vec();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(DctError::InvalidMask {
                reason: format!("index {} appears twice", w[0]),
            });
        }
        self.mask.copy_from_slice(mask);
        self.sort_mask();
        self.mask_set = true;
        Ok(())
    }

    /// Forgets the top-K mask; the next call chooses a new one.
    pub fn clear_mask(&mut self) {
        self.mask_set = false;
    }

    fn sort_mask(&mut self) {
        let (k1, k2) = self.plan.block();
        let order = self.order;
        self.mask
            .sort_unstable_by_key(|&i| order.position_of_index(i, k1, k2));
    }

    /// Compresses one input: `x` is the row-major `N × M` matrix, `out` (length
    /// [`Compressor::output_len`]) receives the selected coefficients, flattened. No allocation.
    ///
    /// Errors: [`DctError::LengthMismatch`], [`DctError::NonFinite`] naming the first bad value.
    pub fn compress(&mut self, x: &[f64], out: &mut [f64]) -> Result<(), DctError> {
        check_len("output", self.output_len(), out.len())?;
        self.plan.process(x, &mut self.block)?;
        let (k1, k2) = self.plan.block();
        let block = &self.block;
        // Rank by magnitude, larger first; equal magnitudes by lower index. A total order, so
        // the selection is the same whatever the sort algorithm does internally.
        let rank = |a: &usize, b: &usize| -> Ordering {
            block[*b].abs().total_cmp(&block[*a].abs()).then(a.cmp(b))
        };
        match self.selection {
            Selection::Block => self.order.flatten(block, k1, k2, out)?,
            Selection::TopK { k, freeze } => {
                if !(freeze && self.mask_set) {
                    reset_indices(&mut self.idx);
                    select_top(&mut self.idx, k, rank);
                    self.mask.copy_from_slice(&self.idx[..k]);
                    self.sort_mask();
                    self.mask_set = true;
                }
                for (o, &i) in out.iter_mut().zip(&self.mask) {
                    *o = self.block[i];
                }
            }
            Selection::Percentile { .. } => {
                self.order.flatten(block, k1, k2, out)?;
                if self.zeroed > 0 {
                    let keep = block.len() - self.zeroed;
                    reset_indices(&mut self.idx);
                    select_top(&mut self.idx, keep, rank);
                    for &i in &self.idx[keep..] {
                        out[self.order.position_of_index(i, k1, k2)] = 0.0;
                    }
                }
            }
        }
        Ok(())
    }
}

fn reset_indices(idx: &mut [usize]) {
    for (i, v) in idx.iter_mut().enumerate() {
        *v = i;
    }
}

/// Partitions `idx` so that its first `k` entries are the `k` best under `rank` (in no
/// particular order). `1 <= k <= idx.len()`.
fn select_top(idx: &mut [usize], k: usize, rank: impl FnMut(&usize, &usize) -> Ordering) {
    if k < idx.len() {
        idx.select_nth_unstable_by(k - 1, rank);
    }
}
