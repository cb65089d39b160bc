//! `weight-dct`: compressed weight space (Koutník, Gomez, Schmidhuber, "Evolving neural
//! networks in compressed weight space", GECCO 2010). The raw policy `y = W ⊙ X + B` reads every
//! one of the N×M raw inputs, but its weights and biases are not genes: they are the inverse
//! orthonormal 2D DCT of a low-frequency k1×k2 block of genes each (zero elsewhere),
//!
//! `W = D_Nᵀ · Ŵ · D_M`, `Ŵ[u, v] = g_w[k2·u + v]` for u < k1, v < k2 (0 otherwise),
//!
//! and likewise B from the next k1·k2 genes. The search space is as small as SCOPE's (2·k1·k2
//! genes, all active) while the policy sees the whole history; the outputs are reduced to the
//! gait by `policy.raw_reduction` = `mean` or `sum` over the frames of each (leg, channel)
//! (`first54` is refused: it would read only the first outputs).

use scope_dct::Idct2Plan;

use super::PolicyHead;
use super::linear::Reduction;
use crate::config::ConfigError;
use crate::inputs::Dims;

/// The compressed-weight head.
pub struct WeightDctHead {
    plan: Idct2Plan,
    block: usize,
    genome: Vec<f64>,
    weights: Vec<f64>,
    biases: Vec<f64>,
    reduction: Reduction,
}

impl WeightDctHead {
    /// Weights and biases over X of shape `dims` from k1×k2 blocks of genes.
    pub fn new(
        dims: Dims,
        k1: usize,
        k2: usize,
        reduction: Reduction,
    ) -> Result<Self, ConfigError> {
        let plan = Idct2Plan::new(dims.rows, dims.cols(), k1, k2)
            .map_err(|e| ConfigError::Section(format!("weight-dct: {e}")))?;
        Ok(WeightDctHead {
            plan,
            block: k1 * k2,
            genome: vec![0.0; 2 * k1 * k2],
            weights: vec![0.0; dims.len()],
            biases: vec![0.0; dims.len()],
            reduction,
        })
    }

    /// The decoded weights W (row-major N×M), for tests and inspection.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The decoded biases B.
    pub fn biases(&self) -> &[f64] {
        &self.biases
    }
}

impl PolicyHead for WeightDctHead {
    fn genome_len(&self) -> usize {
        2 * self.block
    }

    fn active_genes(&self) -> usize {
        2 * self.block
    }

    fn set_genome(&mut self, genome: &[f64]) {
        self.genome.copy_from_slice(genome);
        let (gw, gb) = self.genome.split_at(self.block);
        // Shapes were planned together; a failure would leave the previous decode in place.
        let _ = self.plan.process(gw, &mut self.weights);
        let _ = self.plan.process(gb, &mut self.biases);
    }

    fn act(&mut self, _c: &[f64], x: &[f64], out: &mut [f64]) {
        match &self.reduction {
            Reduction::Groups { group, scale } => {
                out.fill(0.0);
                for (i, &xi) in x.iter().enumerate() {
                    out[group[i]] += self.weights[i] * xi + self.biases[i];
                }
                if let Some(s) = scale {
                    out.iter_mut().for_each(|o| *o *= s);
                }
            }
            Reduction::First => {
                for (j, o) in out.iter_mut().enumerate() {
                    *o = self.weights[j] * x[j] + self.biases[j];
                }
            }
        }
    }
}
