//! Input encoders: the pose history X → the features a policy reads, one file per kind.
//!
//! Every kind implements [`InputEncoder`] (scikit-learn's transformer shape: an optional fit,
//! then `transform`, with the fitted or drawn state as plain serialisable data, so a run saves
//! it in its checkpoints and `best.json`, and resumes and replays see the run's inputs). The
//! encoder of a run follows from its config ([`build`]); `run.method` names the kind, and the
//! feature count is `compression.k1 × k2` (the SCOPE block) unless the kind says otherwise.
//!
//! | method | encoder | features (Mantis, 6×9) |
//! |---|---|---|
//! | `scope`, `conv` | [`dct2::Dct2Encoder`]: the k1×k2 block of the orthonormal 2D DCT-II of X | 54 |
//! | `raw`, `weight-dct` | [`raw::RawEncoder`]: vec(X) | 2700 |
//! | `dct3` | [`dct3::Dct3Encoder`]: a block of the 3D DCT-II of the (leg × channel × time) tensor | 54 (6×3×3) |
//! | `open-loop` | [`none::NoInputs`] | 0 |
//! | `noise-inputs` | [`noise::NoiseEncoder`]: seeded i.i.d. N(0, 1) | 54 |
//! | `random-projection` | [`projection::ProjectionEncoder`]: R·vec(X), R seeded | 54 |
//! | `pca` | [`pca::PcaEncoder`]: top principal directions of vec(X), fitted on the first batch | 54 |
//! | `haar` | [`haar::HaarEncoder`]: the coarsest k1×k2 block of the 2D Haar DWT | 54 |
//!
//! Every encoder reads X in the layout of `compression.layout` ([`Dims::permute`]): the
//! paper's frame-interleaved columns or channel-major ones.

pub mod dct2;
pub mod dct3;
pub mod haar;
pub mod noise;
pub mod none;
pub mod pca;
pub mod projection;
pub mod raw;

use serde::{Deserialize, Serialize};

use crate::config::{Config, ConfigError, Layout, Method};

/// The shape of the pose history X: `rows` legs × `frame_cols · frames` columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    /// Legs (rows of X).
    pub rows: usize,
    /// Values per leg and frame: 3 per joint (the Mantis: 9).
    pub frame_cols: usize,
    /// Frames in the history (the paper: 50).
    pub frames: usize,
}

impl Dims {
    /// The dimensions of a config's robot and history.
    pub fn of(cfg: &Config, robot: &scope_sim::RobotLayout) -> Dims {
        Dims {
            rows: robot.legs.len(),
            frame_cols: robot.frame_cols(),
            frames: cfg.sim.history_frames,
        }
    }

    /// Columns of X.
    pub fn cols(&self) -> usize {
        self.frame_cols * self.frames
    }

    /// Entries of X.
    pub fn len(&self) -> usize {
        self.rows * self.cols()
    }

    /// Whether X is empty (never, for a valid robot).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes X (interleaved, as the simulator holds it) in `layout` into `out`. Interleaved:
    /// a copy. Channel-major: `out[leg, F·c + t] = x[leg, 3J·t + c]` for channel c of frame t
    /// (t = 0 newest, F frames).
    pub fn permute(&self, layout: Layout, x: &[f64], out: &mut [f64]) {
        match layout {
            Layout::Interleaved => out.copy_from_slice(x),
            Layout::ChannelMajor => {
                let (cols, fc, f) = (self.cols(), self.frame_cols, self.frames);
                for leg in 0..self.rows {
                    let (src, dst) = (&x[leg * cols..][..cols], &mut out[leg * cols..][..cols]);
                    for t in 0..f {
                        for c in 0..fc {
                            dst[f * c + t] = src[fc * t + c];
                        }
                    }
                }
            }
        }
    }

    /// For each entry `i` of vec(X) in `layout`, the (leg, channel) it belongs to as
    /// `frame_cols · leg + channel`: the gait parameter a raw reduction (`mean`, `sum`) adds it
    /// to.
    pub fn channel_groups(&self, layout: Layout) -> Vec<usize> {
        let (cols, fc, f) = (self.cols(), self.frame_cols, self.frames);
        (0..self.len())
            .map(|i| {
                let (leg, col) = (i / cols, i % cols);
                let channel = match layout {
                    Layout::Interleaved => col % fc,
                    Layout::ChannelMajor => col / f,
                };
                fc * leg + channel
            })
            .collect()
    }
}

/// The fitted or drawn state of an encoder, saved with a run (checkpoints, `best.json`).
///
/// Externally tagged (`{"noise": {…}}`): an internally tagged enum would go through serde's
/// buffered content, which cannot hold the noise stream's 128-bit word position.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub enum EncoderState {
    /// The frozen top-K mask of a DCT block (chosen at the run's first control cycle).
    TopK {
        /// Row-major block indices, in flattening order.
        mask: Vec<usize>,
    },
    /// The noise stream of `noise-inputs` (where it is in its sequence).
    Noise {
        /// The stream.
        rng: Box<rand_chacha::ChaCha8Rng>,
    },
    /// The random projection matrix.
    Projection {
        /// The matrix and its shape.
        matrix: scope_dct::RandomProjection,
    },
    /// The fitted PCA basis.
    Pca {
        /// Mean, components, variances.
        pca: scope_dct::Pca,
    },
}

/// History → features. `encode` is called once per control cycle with X in the run's layout.
pub trait InputEncoder: Send {
    /// Features produced per call.
    fn len(&self) -> usize;

    /// Whether the encoder produces no features (the open-loop control).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes the features of `x` (row-major X in the run's layout) into `out` (`len()`
    /// values). Must not fail: an encoder that cannot produce features writes zeros.
    fn encode(&mut self, x: &[f64], out: &mut [f64]);

    /// Called after every batch of evaluations; an encoder fitted on data fits here (PCA,
    /// after the first batch).
    fn end_batch(&mut self) -> Result<(), ConfigError> {
        Ok(())
    }

    /// The fitted or drawn state to save with the run, once there is one.
    fn state(&self) -> Option<EncoderState> {
        None
    }

    /// Restores a state saved by [`InputEncoder::state`].
    fn set_state(&mut self, state: &EncoderState) -> Result<(), ConfigError> {
        Err(ConfigError::Section(format!(
            "inputs: a saved {} state does not fit this run's encoder",
            state_kind(state)
        )))
    }
}

/// The kind name of a saved state, for messages.
pub fn state_kind(s: &EncoderState) -> &'static str {
    match s {
        EncoderState::TopK { .. } => "top-K mask",
        EncoderState::Noise { .. } => "noise stream",
        EncoderState::Projection { .. } => "random projection",
        EncoderState::Pca { .. } => "PCA basis",
    }
}

/// A seed for purpose `k` of a run, derived from its seed by SplitMix64, so that each drawn
/// thing (the projection, the noise inputs, the sensor noise) has its own stream and adding one
/// does not shift the others.
pub fn sub_seed(seed: u64, k: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15_u64.wrapping_mul(k + 1));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Purposes of [`sub_seed`].
pub mod seeds {
    /// The random projection matrix.
    pub const PROJECTION: u64 = 1;
    /// The noise inputs' stream.
    pub const NOISE_INPUTS: u64 = 2;
    /// The simulator's sensor noise.
    pub const SENSOR_NOISE: u64 = 3;
    /// The simulator's conditions (random push directions).
    pub const CONDITIONS: u64 = 4;
}

/// The block size k1·k2 most kinds use as their feature count, checked against X: `k1` at
/// least 1 and clamped to the legs (so the default 6 × 9 block is 4 × 9 on a quadruped), `k2`
/// between 1 and the columns.
pub(crate) fn block(cfg: &Config, dims: Dims) -> Result<(usize, usize), ConfigError> {
    let c = &cfg.compression;
    if c.k1 == 0 {
        return Err(ConfigError::Invalid {
            field: "compression.k1".into(),
            value: c.k1.to_string(),
            allowed: format!(
                "must be at least 1 (values above the robot's {} legs are clamped to them)",
                dims.rows
            ),
        });
    }
    let k1 = c.k1.min(dims.rows);
    if c.k2 == 0 || c.k2 > dims.cols() {
        return Err(ConfigError::Invalid {
            field: "compression.k2".into(),
            value: c.k2.to_string(),
            allowed: format!(
                "must be between 1 and {} ({} values per frame x sim.history_frames = {})",
                dims.cols(),
                dims.frame_cols,
                dims.frames
            ),
        });
    }
    Ok((k1, c.k2))
}

/// The encoder of `cfg` for a robot of shape `dims`, seeded from `cfg.run.seed`. The config's
/// compression fields are checked here; errors name the field.
pub fn build(cfg: &Config, dims: Dims) -> Result<Box<dyn InputEncoder>, ConfigError> {
    let seed = cfg.run.seed;
    Ok(match cfg.run.method {
        Method::Scope | Method::Conv => Box::new(dct2::Dct2Encoder::new(cfg, dims)?),
        Method::Raw | Method::WeightDct => Box::new(raw::RawEncoder::new(dims)),
        Method::Dct3 => Box::new(dct3::Dct3Encoder::new(cfg, dims)?),
        Method::OpenLoop => Box::new(none::NoInputs),
        Method::NoiseInputs => {
            let (k1, k2) = block(cfg, dims)?;
            Box::new(noise::NoiseEncoder::new(
                k1 * k2,
                sub_seed(seed, seeds::NOISE_INPUTS),
            ))
        }
        Method::RandomProjection => {
            let (k1, k2) = block(cfg, dims)?;
            Box::new(projection::ProjectionEncoder::new(
                k1 * k2,
                dims.len(),
                sub_seed(seed, seeds::PROJECTION),
            )?)
        }
        Method::Pca => {
            let (k1, k2) = block(cfg, dims)?;
            Box::new(pca::PcaEncoder::new(k1 * k2, dims.len()))
        }
        Method::Haar => Box::new(haar::HaarEncoder::new(cfg, dims)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dims() -> Dims {
        Dims {
            rows: 2,
            frame_cols: 3,
            frames: 4,
        }
    }

    #[test]
    fn channel_major_puts_each_channel_along_time() {
        let d = dims();
        // x[leg, 3t + c] = 100·leg + 10·c + t.
        let mut x = vec![0.0; d.len()];
        for leg in 0..2 {
            for t in 0..4 {
                for c in 0..3 {
                    x[leg * 12 + 3 * t + c] = (100 * leg + 10 * c + t) as f64;
                }
            }
        }
        let mut out = vec![0.0; d.len()];
        d.permute(Layout::ChannelMajor, &x, &mut out);
        for leg in 0..2 {
            for c in 0..3 {
                for t in 0..4 {
                    assert_eq!(out[leg * 12 + 4 * c + t], (100 * leg + 10 * c + t) as f64);
                }
            }
        }
        d.permute(Layout::Interleaved, &x, &mut out);
        assert_eq!(out, x);
        // The reduction groups follow the channel in both layouts.
        for layout in [Layout::Interleaved, Layout::ChannelMajor] {
            let g = d.channel_groups(layout);
            let mut p = vec![0.0; d.len()];
            d.permute(layout, &x, &mut p);
            for (i, &gi) in g.iter().enumerate() {
                let (leg, c) = (gi / 3, gi % 3);
                assert_eq!((p[i] as usize) / 100, leg);
                assert_eq!((p[i] as usize % 100) / 10, c);
            }
        }
    }

    #[test]
    fn sub_seeds_differ_by_purpose_and_seed() {
        let a = [1, 2, 3].map(|k| sub_seed(7, k));
        assert!(a[0] != a[1] && a[1] != a[2]);
        assert_ne!(sub_seed(7, 1), sub_seed(8, 1));
    }
}
