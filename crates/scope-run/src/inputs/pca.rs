//! `pca`: the top k1·k2 principal directions of vec(X), fitted on the pose histories the policy
//! sees while the run's first batch (the GA's initial population) is evaluated, then frozen:
//! the data-adaptive alternative the paper contrasts the DCT with ([`scope_dct::Pca`], an SVD
//! by nalgebra). **Until it is fitted the policy sees zeros** (so the first batch is evaluated
//! on the genomes' biases alone). The basis is saved with the run.

use scope_dct::Pca;

use super::{EncoderState, InputEncoder};
use crate::config::ConfigError;

/// PCA features `out_j = v_jᵀ (vec(X) − μ)`.
pub struct PcaEncoder {
    components: usize,
    dim: usize,
    pca: Option<Pca>,
    /// The histories seen before the fit, row-major.
    samples: Vec<f64>,
}

impl PcaEncoder {
    /// `components` directions of `dim`-dimensional histories, not fitted yet.
    pub fn new(components: usize, dim: usize) -> Self {
        PcaEncoder {
            components,
            dim,
            pca: None,
            samples: Vec::new(),
        }
    }
}

impl InputEncoder for PcaEncoder {
    fn len(&self) -> usize {
        self.components
    }

    fn encode(&mut self, x: &[f64], out: &mut [f64]) {
        match &self.pca {
            Some(p) => {
                if p.transform(x, out).is_err() {
                    out.fill(0.0);
                }
            }
            None => {
                self.samples.extend_from_slice(x);
                out.fill(0.0);
            }
        }
    }

    fn end_batch(&mut self) -> Result<(), ConfigError> {
        if self.pca.is_some() {
            return Ok(());
        }
        let n = self.samples.len() / self.dim.max(1);
        let pca = Pca::fit(&self.samples, n, self.dim, self.components).map_err(|e| {
            ConfigError::Invalid {
                field: "compression.k1 x compression.k2".into(),
                value: format!("{} PCA components", self.components),
                allowed: format!(
                    "the first batch gave {n} pose histories to fit on ({e}); use fewer components or a larger first batch"
                ),
            }
        })?;
        self.pca = Some(pca);
        self.samples = Vec::new();
        Ok(())
    }

    fn state(&self) -> Option<EncoderState> {
        self.pca.clone().map(|pca| EncoderState::Pca { pca })
    }

    fn set_state(&mut self, state: &EncoderState) -> Result<(), ConfigError> {
        match state {
            EncoderState::Pca { pca }
                if (pca.n_components(), pca.dim()) == (self.components, self.dim) =>
            {
                self.pca = Some(pca.clone());
                self.samples = Vec::new();
                Ok(())
            }
            EncoderState::Pca { pca } => Err(ConfigError::Section(format!(
                "inputs: a saved PCA basis of {} components x {} dimensions does not fit this run's {} x {}",
                pca.n_components(),
                pca.dim(),
                self.components,
                self.dim
            ))),
            other => Err(ConfigError::Section(format!(
                "inputs: a saved {} does not fit PCA",
                super::state_kind(other)
            ))),
        }
    }
}
