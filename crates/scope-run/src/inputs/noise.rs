//! `noise-inputs`: seeded i.i.d. N(0, 1) values in place of the coefficients, fresh every
//! control cycle, with the same genome as SCOPE: the control for "does the information in the
//! inputs matter, or only that something varies?".

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::{EncoderState, InputEncoder};
use crate::config::ConfigError;

/// `out_j ~ N(0, 1)`, i.i.d. over features and control cycles, from one ChaCha8 stream.
pub struct NoiseEncoder {
    len: usize,
    rng: ChaCha8Rng,
}

impl NoiseEncoder {
    /// `len` features from the stream of `seed`.
    pub fn new(len: usize, seed: u64) -> Self {
        NoiseEncoder {
            len,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl InputEncoder for NoiseEncoder {
    fn len(&self) -> usize {
        self.len
    }

    fn encode(&mut self, _x: &[f64], out: &mut [f64]) {
        for o in out.iter_mut() {
            *o = StandardNormal.sample(&mut self.rng);
        }
    }

    fn state(&self) -> Option<EncoderState> {
        Some(EncoderState::Noise {
            rng: Box::new(self.rng.clone()),
        })
    }

    fn set_state(&mut self, state: &EncoderState) -> Result<(), ConfigError> {
        match state {
            EncoderState::Noise { rng } => {
                self.rng = (**rng).clone();
                Ok(())
            }
            other => Err(ConfigError::Section(format!(
                "inputs: a saved {} does not fit the noise inputs",
                super::state_kind(other)
            ))),
        }
    }
}
