//! `open-loop`: no inputs at all. The policy's genome is then the gait parameters themselves
//! (biases only): the control for "do the inputs matter at all?".

use super::InputEncoder;

/// The encoder of no features.
pub struct NoInputs;

impl InputEncoder for NoInputs {
    fn len(&self) -> usize {
        0
    }

    fn encode(&mut self, _x: &[f64], _out: &mut [f64]) {}
}
