//! `raw` (and `weight-dct`): the pose history itself, vec(X) (row-major, in the run's layout).

use super::{Dims, InputEncoder};

/// The identity encoder: `out = vec(X)`.
pub struct RawEncoder {
    len: usize,
}

impl RawEncoder {
    /// vec(X) for X of shape `dims`.
    pub fn new(dims: Dims) -> Self {
        RawEncoder { len: dims.len() }
    }
}

impl InputEncoder for RawEncoder {
    fn len(&self) -> usize {
        self.len
    }

    fn encode(&mut self, x: &[f64], out: &mut [f64]) {
        out.copy_from_slice(x);
    }
}
