//! `haar`: the coarsest k1×k2 block of the orthonormal 2D Haar DWT of X (the standard,
//! separable decomposition: a full multi-level Haar transform along every row, then every
//! column, coarsest coefficients first; [`scope_dct::Haar2Plan`] pins the definition: levels,
//! odd lengths). The wavelet alternative the paper names.

use scope_dct::Haar2Plan;

use super::{Dims, InputEncoder};
use crate::config::{Config, ConfigError};

/// The Haar block encoder.
pub struct HaarEncoder {
    plan: Haar2Plan,
}

impl HaarEncoder {
    /// The k1×k2 block of `cfg.compression` for X of shape `dims`.
    pub fn new(cfg: &Config, dims: Dims) -> Result<Self, ConfigError> {
        let (k1, k2) = super::block(cfg, dims)?;
        let plan = Haar2Plan::new(dims.rows, dims.cols(), k1, k2)
            .map_err(|e| ConfigError::Section(format!("compression (haar): {e}")))?;
        Ok(HaarEncoder { plan })
    }
}

impl InputEncoder for HaarEncoder {
    fn len(&self) -> usize {
        self.plan.output_len()
    }

    fn encode(&mut self, x: &[f64], out: &mut [f64]) {
        if self.plan.process(x, out).is_err() {
            out.fill(0.0);
        }
    }
}
