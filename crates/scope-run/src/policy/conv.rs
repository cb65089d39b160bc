//! `conv`: a small convolution over the SCOPE coefficient block (the paper's suggested
//! extension). For the k1×k2 DCT block C (rows u = leg frequency, columns v = temporal
//! frequency), each output column v has its own 3×3 kernel K_v, shared by all rows (a
//! convolution along the leg-frequency axis, "same" size, zero padding):
//!
//! `y[u, v] = Σ_{a=−1..1} Σ_{b=−1..1} K_v[a+1, b+1] · C[u+a, v+b] + β[k2·u + v]`, with
//! `C[·, ·] = 0` outside the block,
//!
//! and gait parameter `j = k2·u + v` reads `y[u, v]` (the row-major order SCOPE uses), with the
//! SCOPE tail rule for a block smaller than the gait (`y_j = β_j` beyond it). Genome:
//! `[K_0 (9 taps, row-major), …, K_{k2−1}, β_0 … β_{B−1}]`, B = max(k1·k2, G): 9·k2 + B genes
//! (135 for the Mantis's 6×9 block), all active. SCOPE itself is the special case where each
//! kernel has only its centre tap and that tap may differ per row.

use super::PolicyHead;

/// The convolutional head.
pub struct ConvHead {
    k1: usize,
    k2: usize,
    gait: usize,
    kernels: Vec<f64>,
    biases: Vec<f64>,
}

impl ConvHead {
    /// A head over a k1×k2 block for `gait` parameters.
    pub fn new(k1: usize, k2: usize, gait: usize) -> Self {
        ConvHead {
            k1,
            k2,
            gait,
            kernels: vec![0.0; 9 * k2],
            biases: vec![0.0; (k1 * k2).max(gait)],
        }
    }
}

impl PolicyHead for ConvHead {
    fn genome_len(&self) -> usize {
        self.kernels.len() + self.biases.len()
    }

    fn active_genes(&self) -> usize {
        // Biases beyond the gait (a block larger than it) never reach it; every kernel does.
        self.kernels.len() + self.biases.len().min(self.gait)
    }

    fn set_genome(&mut self, genome: &[f64]) {
        let (k, b) = genome.split_at(self.kernels.len());
        self.kernels.copy_from_slice(k);
        self.biases.copy_from_slice(b);
    }

    fn act(&mut self, c: &[f64], _x: &[f64], out: &mut [f64]) {
        let (k1, k2) = (self.k1 as isize, self.k2 as isize);
        for (j, o) in out.iter_mut().enumerate() {
            if j >= self.k1 * self.k2 {
                *o = self.biases[j];
                continue;
            }
            let (u, v) = ((j / self.k2) as isize, (j % self.k2) as isize);
            let kern = &self.kernels[9 * v as usize..][..9];
            let mut s = 0.0;
            for a in -1..=1 {
                for b in -1..=1 {
                    let (r, q) = (u + a, v + b);
                    if (0..k1).contains(&r) && (0..k2).contains(&q) {
                        s += kern[(3 * (a + 1) + (b + 1)) as usize] * c[(r * k2 + q) as usize];
                    }
                }
            }
            *o = s + self.biases[j];
        }
    }
}
