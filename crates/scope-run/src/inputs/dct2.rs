//! `scope` (and `conv`): the low-frequency block of the orthonormal 2D DCT-II of X, the SCOPE
//! method (reference sheet §1): `C = D_N · X · D_Mᵀ`, the top-left k1×k2 block, selected (block,
//! top-K with a frozen mask, percentile sparsification) and flattened row- or column-major by
//! [`scope_dct::Compressor`].

use scope_dct::Compressor;

use super::{Dims, EncoderState, InputEncoder};
use crate::config::{Config, ConfigError};

/// The SCOPE encoder.
pub struct Dct2Encoder {
    comp: Box<Compressor>,
}

impl Dct2Encoder {
    /// The block of `cfg.compression` (k1, k2, selection, order) for X of shape `dims`.
    pub fn new(cfg: &Config, dims: Dims) -> Result<Self, ConfigError> {
        let (k1, k2) = super::block(cfg, dims)?;
        let c = &cfg.compression;
        let comp = Compressor::new(dims.rows, dims.cols(), k1, k2, c.selection, c.order)
            .map_err(|e| ConfigError::Section(format!("compression: {e}")))?;
        Ok(Dct2Encoder {
            comp: Box::new(comp),
        })
    }
}

impl InputEncoder for Dct2Encoder {
    fn len(&self) -> usize {
        self.comp.output_len()
    }

    fn encode(&mut self, x: &[f64], out: &mut [f64]) {
        // The history always has the planned shape (both come from the same config); should the
        // compressor ever reject it, the policy sees zeros rather than aborting a run.
        if self.comp.compress(x, out).is_err() {
            out.fill(0.0);
        }
    }

    fn state(&self) -> Option<EncoderState> {
        self.comp
            .mask()
            .map(|m| EncoderState::TopK { mask: m.to_vec() })
    }

    fn set_state(&mut self, state: &EncoderState) -> Result<(), ConfigError> {
        match state {
            EncoderState::TopK { mask } => self
                .comp
                .set_mask(mask)
                .map_err(|e| ConfigError::Section(format!("top-K mask: {e}"))),
            other => Err(ConfigError::Section(format!(
                "inputs: a saved {} does not fit the DCT block encoder",
                super::state_kind(other)
            ))),
        }
    }
}
