//! The element-wise linear head of the SCOPE paper (reference sheet §3): `y = w ⊙ c + b`, no
//! squashing (the outputs are radians), for L features and G gait parameters.
//!
//! The genome is `[w_0 … w_{L−1}, b_0 … b_{B−1}]` with `B = max(L, G)`:
//! - **L < G** (a small block, top-K, open loop with L = 0): gait parameter `j` is
//!   `y_j = w_j·c_j + b_j` for `j < L` and `y_j = b_j` for `j ≥ L` (open loop), so every gait
//!   parameter stays evolvable. Genes: L + G, all active.
//! - **L ≥ G**, [`Reduction::First`]: the gait reads the first G outputs (the authors' release;
//!   for raw inputs `first54`, the newest frames of the first leg). Genes: 2L; active: 2G.
//! - **L ≥ G**, [`Reduction::Groups`] (the raw baseline's `mean` / `sum`): gait parameter
//!   `g = 3J·leg + channel` is `Σ_{i ∈ group g} (w_i x_i + b_i)`, times `1/F` for the mean over the
//!   F frames. Genes: 2L, all active.

use super::PolicyHead;
use crate::config::{Layout, RawReduction};
use crate::inputs::Dims;

/// How L ≥ G outputs become G gait parameters.
#[derive(Clone, Debug, PartialEq)]
pub enum Reduction {
    /// The first G outputs.
    First,
    /// Output `i` is added to gait parameter `group[i]`; the sums are scaled by `scale`
    /// (`1/F` for the mean, 1 for the sum).
    Groups {
        /// The gait parameter of each output.
        group: Vec<usize>,
        /// Factor applied to each sum.
        scale: Option<f64>,
    },
}

impl Reduction {
    /// The raw baseline's reduction `red` over X of shape `dims` in `layout`: `first54`
    /// ([`Reduction::First`]) or the (leg, channel) groups of `mean` / `sum`. If the frame's
    /// values do not match the gait parameters one to one (a robot whose legs × 3J ≠ 3·motors
    /// cannot happen, but a custom history could), `First` is used.
    pub fn groups(dims: Dims, layout: Layout, red: RawReduction, gait: usize) -> Reduction {
        if dims.rows * dims.frame_cols != gait {
            return Reduction::First;
        }
        match red {
            RawReduction::First54 => Reduction::First,
            RawReduction::Mean => Reduction::Groups {
                group: dims.channel_groups(layout),
                scale: Some(1.0 / dims.frames as f64),
            },
            RawReduction::Sum => Reduction::Groups {
                group: dims.channel_groups(layout),
                scale: None,
            },
        }
    }
}

/// `y = w ⊙ c + b`, mapped to the gait as the module docs say.
pub struct LinearHead {
    weights: Vec<f64>,
    biases: Vec<f64>,
    gait: usize,
    reduction: Reduction,
}

impl LinearHead {
    /// A head for `features` inputs and `gait` parameters.
    pub fn new(features: usize, gait: usize, reduction: Reduction) -> Self {
        LinearHead {
            weights: vec![0.0; features],
            biases: vec![0.0; features.max(gait)],
            gait,
            reduction,
        }
    }
}

impl PolicyHead for LinearHead {
    fn genome_len(&self) -> usize {
        self.weights.len() + self.biases.len()
    }

    fn active_genes(&self) -> usize {
        let l = self.weights.len();
        if l < self.gait || matches!(self.reduction, Reduction::Groups { .. }) {
            self.genome_len()
        } else {
            2 * self.gait
        }
    }

    fn set_genome(&mut self, genome: &[f64]) {
        let (w, b) = genome.split_at(self.weights.len());
        self.weights.copy_from_slice(w);
        self.biases.copy_from_slice(b);
    }

    fn act(&mut self, c: &[f64], _x: &[f64], out: &mut [f64]) {
        let l = self.weights.len();
        match &self.reduction {
            Reduction::Groups { group, scale } if l >= out.len() => {
                out.fill(0.0);
                for (i, (&xi, (&w, &b))) in c
                    .iter()
                    .zip(self.weights.iter().zip(&self.biases))
                    .enumerate()
                {
                    out[group[i]] += w * xi + b;
                }
                if let Some(s) = scale {
                    out.iter_mut().for_each(|o| *o *= s);
                }
            }
            _ => {
                for (j, o) in out.iter_mut().enumerate() {
                    *o = if j < l {
                        self.weights[j] * c[j] + self.biases[j]
                    } else {
                        // 0 + b, as the first reproduction computed it (bit for bit).
                        0.0 + self.biases[j]
                    };
                }
            }
        }
    }
}
