//! Policies: an input encoder ([`crate::inputs`]) and a head that maps its features (and, for
//! some heads, the raw history) to the robot's gait parameters, 3 per motor (54 for the Mantis).
//! A [`Policy`] is a [`Controller`] for the simulator.
//!
//! The heads, one file each:
//! - [`linear`]: the paper's element-wise linear policy y = w ⊙ c + b (every method but the two
//!   below), with the SCOPE tail rule for fewer features than gait parameters and the raw
//!   baseline's reductions for more.
//! - [`weight_dct`]: Koutník et al.'s compressed weight space: the raw policy's weights and
//!   biases are inverse DCTs of a small block of genes.
//! - [`conv`]: a small convolution over the DCT block.
//!
//! A genome's length and how many of its genes can affect the gait ("active": raw `first54`
//! reads 54 outputs, so 108 of its 5400 genes act) are properties of the head.

pub mod conv;
pub mod linear;
pub mod weight_dct;

#[cfg(test)]
mod tests;

use scope_sim::{Controller, PoseHistory, RobotLayout};

use crate::config::{Config, ConfigError, Layout, Method, RawReduction};
use crate::inputs::{self, Dims, EncoderState, InputEncoder};

/// Features + raw history → gait parameters, for a loaded genome.
pub trait PolicyHead: Send {
    /// Genes the head takes.
    fn genome_len(&self) -> usize;

    /// Genes that can change the gait parameters (the rest are inert).
    fn active_genes(&self) -> usize;

    /// Loads a genome of [`PolicyHead::genome_len`] genes (checked by the caller).
    fn set_genome(&mut self, genome: &[f64]);

    /// The gait parameters for features `c` and the history `x` (in the run's layout).
    fn act(&mut self, c: &[f64], x: &[f64], out: &mut [f64]);
}

/// Sizes of a config's policy: what `scope experiment show` prints and `summary.json` records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct PolicySize {
    /// Features the encoder produces per control cycle.
    pub inputs: usize,
    /// Genes per genome.
    pub genes: usize,
    /// Genes that can affect the gait.
    pub active_genes: usize,
    /// Gait parameters (3 per motor).
    pub gait_params: usize,
}

/// A policy with a genome loaded: a [`Controller`] for the simulator.
pub struct Policy {
    encoder: Box<dyn InputEncoder>,
    head: Box<dyn PolicyHead>,
    dims: Dims,
    layout: Layout,
    gait: usize,
    /// Scratch: X in the run's layout (unused for the interleaved layout) and the features.
    x: Vec<f64>,
    c: Vec<f64>,
}

/// The head of `cfg.run.method` for `features` features of X of shape `dims`.
fn head(
    cfg: &Config,
    dims: Dims,
    features: usize,
    gait: usize,
) -> Result<Box<dyn PolicyHead>, ConfigError> {
    let red = cfg.policy.raw_reduction;
    Ok(match cfg.run.method {
        Method::WeightDct => {
            if red == RawReduction::First54 {
                return Err(ConfigError::Invalid {
                    field: "policy.raw_reduction".into(),
                    value: "first54".into(),
                    allowed: "weight-dct reads every raw input, but first54 would act through only the first outputs; use mean or sum".into(),
                });
            }
            let (k1, k2) = inputs::block(cfg, dims)?;
            Box::new(weight_dct::WeightDctHead::new(
                dims,
                k1,
                k2,
                linear::Reduction::groups(dims, cfg.compression.layout, red, gait),
            )?)
        }
        Method::Conv => {
            let (k1, k2) = inputs::block(cfg, dims)?;
            if features != k1 * k2 {
                return Err(ConfigError::Invalid {
                    field: "compression.selection".into(),
                    value: format!("{} of the {k1}x{k2} block", features),
                    allowed: "conv convolves the whole block: use mode = \"block\" (or percentile)"
                        .into(),
                });
            }
            Box::new(conv::ConvHead::new(k1, k2, gait))
        }
        Method::Raw => Box::new(linear::LinearHead::new(
            features,
            gait,
            linear::Reduction::groups(dims, cfg.compression.layout, red, gait),
        )),
        _ => Box::new(linear::LinearHead::new(
            features,
            gait,
            linear::Reduction::First,
        )),
    })
}

impl Policy {
    /// The policy of `cfg` for `robot`, with no genome loaded (all genes zero). Checks the
    /// compression and policy fields for this robot; errors name the field.
    pub fn new(cfg: &Config, robot: &RobotLayout) -> Result<Policy, ConfigError> {
        let dims = Dims::of(cfg, robot);
        let encoder = inputs::build(cfg, dims)?;
        let features = encoder.len();
        let mut head = head(cfg, dims, features, robot.gait_params())?;
        head.set_genome(&vec![0.0; head.genome_len()]);
        let layout = cfg.compression.layout;
        Ok(Policy {
            encoder,
            head,
            dims,
            layout,
            gait: robot.gait_params(),
            x: if layout == Layout::Interleaved {
                Vec::new()
            } else {
                vec![0.0; dims.len()]
            },
            c: vec![0.0; features],
        })
    }

    /// Sizes: features, genes, active genes, gait parameters.
    pub fn size(&self) -> PolicySize {
        PolicySize {
            inputs: self.encoder.len(),
            genes: self.head.genome_len(),
            active_genes: self.head.active_genes(),
            gait_params: self.gait,
        }
    }

    /// Genes this policy takes.
    pub fn genome_len(&self) -> usize {
        self.head.genome_len()
    }

    /// Loads a genome; its length must be [`Policy::genome_len`].
    pub fn set_genome(&mut self, genome: &[f64]) -> Result<(), ConfigError> {
        if genome.len() != self.genome_len() {
            return Err(ConfigError::Invalid {
                field: "genome".into(),
                value: format!("{} genes", genome.len()),
                allowed: format!("this policy takes {} genes", self.genome_len()),
            });
        }
        self.head.set_genome(genome);
        Ok(())
    }

    /// Tells the encoder a batch of evaluations ended (PCA fits after the first).
    pub fn end_batch(&mut self) -> Result<(), ConfigError> {
        self.encoder.end_batch()
    }

    /// The encoder's fitted or drawn state (top-K mask, projection, PCA basis, noise stream),
    /// once there is one.
    pub fn encoder_state(&self) -> Option<EncoderState> {
        self.encoder.state()
    }

    /// Restores a state recorded by [`Policy::encoder_state`].
    pub fn set_encoder_state(&mut self, s: &EncoderState) -> Result<(), ConfigError> {
        self.encoder.set_state(s)
    }

    /// The shape of X the policy reads.
    pub fn dims(&self) -> Dims {
        self.dims
    }
}

impl Policy {
    /// Fills the encoder's features from `history` (permuting it first unless the layout is
    /// the history's own); `true` when the permuted copy is what the head reads.
    fn fill_features(&mut self, history: &PoseHistory) -> bool {
        let raw = history.as_slice();
        if self.layout == Layout::Interleaved {
            self.encoder.encode(raw, &mut self.c);
            false
        } else {
            self.dims.permute(self.layout, raw, &mut self.x);
            self.encoder.encode(&self.x, &mut self.c);
            true
        }
    }

    /// The policy's inputs for `history`: what its encoder makes of the pose history (54 DCT
    /// coefficients for SCOPE's 6×9 block), before the head. A Gymnasium environment's
    /// observation.
    pub fn encode(&mut self, history: &PoseHistory) -> &[f64] {
        self.fill_features(history);
        &self.c
    }
}

impl Controller for Policy {
    fn gait_params(&mut self, history: &PoseHistory, out: &mut [f64]) {
        let permuted = self.fill_features(history);
        let x: &[f64] = if permuted {
            &self.x
        } else {
            history.as_slice()
        };
        self.head.act(&self.c, x, out);
    }
}
