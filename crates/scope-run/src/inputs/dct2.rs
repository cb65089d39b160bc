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

/// The k2 that `compression.energy = threshold` chooses: the smallest k2 whose block (every
/// row, k1 = legs) keeps at least `threshold` of the energy of the pose history the run's first
/// control cycle sees, `ρ(legs, k2) ≥ threshold` (reference sheet §1), with that ρ. That history
/// does not depend on any genome (the first cycle's read step holds the keyframe), so a probe
/// simulator of the same config finds it exactly.
pub fn energy_k2(cfg: &Config, threshold: f64) -> Result<(usize, f64), ConfigError> {
    struct Capture(Option<Vec<f64>>);
    impl scope_sim::Controller for Capture {
        fn gait_params(&mut self, h: &scope_sim::PoseHistory, out: &mut [f64]) {
            self.0.get_or_insert_with(|| h.as_slice().to_vec());
            out.fill(0.0);
        }
    }
    let sim_err = |e: scope_sim::SimError| ConfigError::Section(e.to_string());
    let probe_cfg = scope_sim::SimConfig {
        trial_steps: cfg.sim.read_steps,
        ..cfg.sim.clone()
    };
    let mut sim = scope_sim::Simulator::new(&probe_cfg).map_err(sim_err)?;
    sim.seed_sensor_noise(super::sub_seed(cfg.run.seed, super::seeds::SENSOR_NOISE));
    let dims = Dims::of(cfg, sim.robot());
    let mut cap = Capture(None);
    sim.run_trial(&mut cap);
    let x = cap
        .0
        .ok_or_else(|| ConfigError::Section("compression.energy: the probe saw no frame".into()))?;
    let mut xl = vec![0.0; dims.len()];
    dims.permute(cfg.compression.layout, &x, &mut xl);
    let coeffs = scope_dct::dct2(&xl, dims.rows, dims.cols())
        .map_err(|e| ConfigError::Section(format!("compression.energy: {e}")))?;
    scope_dct::smallest_k2_for_ratio(&coeffs, dims.rows, dims.cols(), dims.rows, threshold)
        .map_err(|e| ConfigError::Section(format!("compression.energy = {threshold}: {e}")))
}
