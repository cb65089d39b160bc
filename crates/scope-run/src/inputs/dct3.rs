//! `dct3`: the k1×k2×k3 low-frequency block of the orthonormal 3D DCT-II of the pose history as
//! a (leg × channel × time) tensor, `T[leg, c, t] = X[leg, 3J·t + c]` (t = 0 newest): the
//! paper's "3D DCT for tensor inputs", with legs, the frame's channels and the history each a
//! frequency axis (reference sheet §1). Flattened row-major (leg frequency slowest).

use scope_dct::Dct2Plan3d;

use super::{Dims, InputEncoder};
use crate::config::{Config, ConfigError, Layout};

/// The 3D DCT block encoder.
pub struct Dct3Encoder {
    plan: Dct2Plan3d,
    dims: Dims,
    layout: Layout,
    /// The tensor, row-major [legs][channels][frames] (= X in channel-major layout).
    tensor: Vec<f64>,
}

impl Dct3Encoder {
    /// The block `compression.block3d` for X of shape `dims` (its first entry clamped to the
    /// robot's legs, as `compression.k1` is).
    pub fn new(cfg: &Config, dims: Dims) -> Result<Self, ConfigError> {
        let mut b = cfg.compression.block3d;
        b[0] = b[0].min(dims.rows);
        let shape = [dims.rows, dims.frame_cols, dims.frames];
        for (k, (&bk, &n)) in b.iter().zip(&shape).enumerate() {
            if bk == 0 || bk > n {
                let what = ["legs", "channels per frame", "history frames"][k];
                return Err(ConfigError::Invalid {
                    field: "compression.block3d".into(),
                    value: format!("{b:?}"),
                    allowed: format!(
                        "entry {k} must be between 1 and {n} (the {what}); the tensor is {} x {} x {}",
                        shape[0], shape[1], shape[2]
                    ),
                });
            }
        }
        let plan = Dct2Plan3d::new(shape, b)
            .map_err(|e| ConfigError::Section(format!("compression.block3d: {e}")))?;
        Ok(Dct3Encoder {
            plan,
            dims,
            layout: cfg.compression.layout,
            tensor: vec![0.0; dims.len()],
        })
    }
}

impl InputEncoder for Dct3Encoder {
    fn len(&self) -> usize {
        self.plan.output_len()
    }

    fn encode(&mut self, x: &[f64], out: &mut [f64]) {
        let ok = match self.layout {
            // Channel-major X is the tensor already.
            Layout::ChannelMajor => self.plan.process(x, out),
            Layout::Interleaved => {
                self.dims.permute(Layout::ChannelMajor, x, &mut self.tensor);
                self.plan.process(&self.tensor, out)
            }
        };
        if ok.is_err() {
            out.fill(0.0);
        }
    }
}
