//! `random-projection`: a fixed Gaussian matrix R (k1·k2 × NM, entries N(0, 1/NM), seeded per
//! run) applied to vec(X): data-independent like the DCT, but not low-frequency
//! ([`scope_dct::RandomProjection`]). The matrix is saved with the run.

use scope_dct::RandomProjection;

use super::{EncoderState, InputEncoder};
use crate::config::ConfigError;

/// `out = R·vec(X)`.
pub struct ProjectionEncoder {
    r: RandomProjection,
}

impl ProjectionEncoder {
    /// A `features × inputs` projection drawn from `seed`.
    pub fn new(features: usize, inputs: usize, seed: u64) -> Result<Self, ConfigError> {
        let r = RandomProjection::new(features, inputs, seed)
            .map_err(|e| ConfigError::Section(format!("random projection: {e}")))?;
        Ok(ProjectionEncoder { r })
    }
}

impl InputEncoder for ProjectionEncoder {
    fn len(&self) -> usize {
        self.r.out_dim()
    }

    fn encode(&mut self, x: &[f64], out: &mut [f64]) {
        if self.r.project(x, out).is_err() {
            out.fill(0.0);
        }
    }

    fn state(&self) -> Option<EncoderState> {
        Some(EncoderState::Projection {
            matrix: self.r.clone(),
        })
    }

    fn set_state(&mut self, state: &EncoderState) -> Result<(), ConfigError> {
        match state {
            EncoderState::Projection { matrix }
                if (matrix.out_dim(), matrix.in_dim()) == (self.r.out_dim(), self.r.in_dim()) =>
            {
                self.r = matrix.clone();
                Ok(())
            }
            EncoderState::Projection { matrix } => Err(ConfigError::Section(format!(
                "inputs: a saved {}x{} projection does not fit this run's {}x{}",
                matrix.out_dim(),
                matrix.in_dim(),
                self.r.out_dim(),
                self.r.in_dim()
            ))),
            other => Err(ConfigError::Section(format!(
                "inputs: a saved {} does not fit the random projection",
                super::state_kind(other)
            ))),
        }
    }
}
