//! The element-wise linear policies of the study, y = w ⊙ c + b, and the mapping of their
//! outputs to the 54 gait parameters (reference sheet §3).
//!
//! - **scope**: c = the compressed pose history (a [`scope_dct::Compressor`]; 6×9 block,
//!   row-major by default → 54 inputs → 108 genes).
//! - **raw**: c = vec(X), the 6×450 pose history flattened row-major (index 450·leg + 9·frame +
//!   column) → 2700 inputs → 5400 genes, reduced to 54 gait parameters by
//!   [`RawReduction`].
//!
//! A genome is laid out as `[w_0 … w_{L−1}, b_0 … b_{B−1}]`. For L ≥ 54 inputs, B = L and the
//! gait reads the first 54 outputs (or the raw reduction). For a compressed input with L < 54
//! values (a small block or top-K, the ablations), B = 54: gait parameter j is
//! y_j = w_j·c_j + b_j for j < L and y_j = b_j (open loop) for j ≥ L, so every gait parameter
//! stays evolvable.

use scope_dct::Compressor;
use scope_sim::{Controller, GAIT_PARAMS, LEGS, PoseHistory};

use crate::config::{Config, ConfigError, Method, RawReduction};

/// Number of policy inputs L for a config: k1·k2 (or K) for scope, 6·9·frames for raw.
pub fn input_len(cfg: &Config) -> Result<usize, ConfigError> {
    match cfg.run.method {
        Method::Scope => Ok(compressor(cfg)?.output_len()),
        Method::Raw => Ok(LEGS * scope_sim::FRAME_COLS * cfg.sim.history_frames),
    }
}

/// Genes per chromosome: L weights, then max(L, 54) biases for scope or L biases for raw.
pub fn genome_len(cfg: &Config) -> Result<usize, ConfigError> {
    let l = input_len(cfg)?;
    Ok(match cfg.run.method {
        Method::Scope => l + l.max(GAIT_PARAMS),
        Method::Raw => 2 * l,
    })
}

fn compressor(cfg: &Config) -> Result<Compressor, ConfigError> {
    let c = &cfg.compression;
    let m = scope_sim::FRAME_COLS * cfg.sim.history_frames;
    Compressor::new(LEGS, m, c.k1, c.k2, c.selection, c.order)
        .map_err(|e| ConfigError::Section(format!("compression: {e}")))
}

/// A linear policy with a genome loaded: a [`Controller`] for the simulator.
pub struct LinearPolicy {
    input: Input,
    weights: Vec<f64>,
    biases: Vec<f64>,
    /// Scratch: the policy inputs c, reused every control cycle.
    c: Vec<f64>,
}

enum Input {
    Compressed(Box<Compressor>),
    Raw {
        reduction: RawReduction,
        frames: usize,
    },
}

impl LinearPolicy {
    /// Builds the policy of `cfg.run.method` with no genome loaded (all genes zero).
    pub fn new(cfg: &Config) -> Result<LinearPolicy, ConfigError> {
        let (input, l) = match cfg.run.method {
            Method::Scope => {
                let comp = compressor(cfg)?;
                let l = comp.output_len();
                (Input::Compressed(Box::new(comp)), l)
            }
            Method::Raw => {
                let frames = cfg.sim.history_frames;
                let l = LEGS * scope_sim::FRAME_COLS * frames;
                let reduction = cfg.policy.raw_reduction;
                (Input::Raw { reduction, frames }, l)
            }
        };
        let b = genome_len(cfg)? - l;
        Ok(LinearPolicy {
            input,
            weights: vec![0.0; l],
            biases: vec![0.0; b],
            c: vec![0.0; l],
        })
    }

    /// Genes this policy takes.
    pub fn genome_len(&self) -> usize {
        self.weights.len() + self.biases.len()
    }

    /// Loads a genome `[w…, b…]`; its length must be [`LinearPolicy::genome_len`].
    pub fn set_genome(&mut self, genome: &[f64]) -> Result<(), ConfigError> {
        if genome.len() != self.genome_len() {
            return Err(ConfigError::Invalid {
                field: "genome".into(),
                value: format!("{} genes", genome.len()),
                allowed: format!("this policy takes {} genes", self.genome_len()),
            });
        }
        let (w, b) = genome.split_at(self.weights.len());
        self.weights.copy_from_slice(w);
        self.biases.copy_from_slice(b);
        Ok(())
    }
}

impl LinearPolicy {
    /// The frozen top-K mask of a `topk` compression, once chosen (by the first control cycle
    /// of the run); `None` for every other input. Checkpoints and `best.json` carry it, so a
    /// resumed run and a replay see the same inputs as the run did.
    pub fn mask(&self) -> Option<Vec<usize>> {
        match &self.input {
            Input::Compressed(c) => c.mask().map(<[usize]>::to_vec),
            Input::Raw { .. } => None,
        }
    }

    /// Restores a top-K mask recorded by [`LinearPolicy::mask`].
    pub fn set_mask(&mut self, mask: &[usize]) -> Result<(), ConfigError> {
        match &mut self.input {
            Input::Compressed(c) => c
                .set_mask(mask)
                .map_err(|e| ConfigError::Section(format!("top-K mask: {e}"))),
            Input::Raw { .. } => Err(ConfigError::Section(
                "top-K mask given for the raw method, which has none".into(),
            )),
        }
    }
}

impl Controller for LinearPolicy {
    fn gait_params(&mut self, history: &PoseHistory, out: &mut [f64; GAIT_PARAMS]) {
        let x = history.as_slice();
        match &mut self.input {
            Input::Compressed(comp) => {
                // The history always has the planned shape (both come from the same config);
                // should a compressor ever reject it, the policy falls back to its biases
                // (inputs zero) rather than aborting a run.
                if comp.compress(x, &mut self.c).is_err() {
                    self.c.fill(0.0);
                }
                out.fill(0.0);
                for (j, o) in out.iter_mut().enumerate() {
                    let wc = match (self.weights.get(j), self.c.get(j)) {
                        (Some(w), Some(c)) => w * c,
                        _ => 0.0,
                    };
                    *o = wc + self.biases[j];
                }
            }
            Input::Raw { reduction, frames } => {
                let frames = *frames;
                match reduction {
                    RawReduction::First54 => {
                        for (j, o) in out.iter_mut().enumerate() {
                            *o = self.weights[j] * x[j] + self.biases[j];
                        }
                    }
                    RawReduction::Mean | RawReduction::Sum => {
                        let row = scope_sim::FRAME_COLS * frames;
                        out.fill(0.0);
                        for (i, (&xi, (&w, &b))) in x
                            .iter()
                            .zip(self.weights.iter().zip(&self.biases))
                            .enumerate()
                        {
                            let leg = i / row;
                            let col = (i % row) % scope_sim::FRAME_COLS;
                            out[scope_sim::FRAME_COLS * leg + col] += w * xi + b;
                        }
                        if *reduction == RawReduction::Mean {
                            let inv = 1.0 / frames as f64;
                            out.iter_mut().for_each(|o| *o *= inv);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(method: Method) -> Config {
        let mut c = Config::default();
        c.run.method = method;
        c
    }

    /// A history whose entries are a known function of (leg, frame, column).
    fn scripted_history(frames: usize) -> PoseHistory {
        let mut h = PoseHistory::new(frames);
        // Pushed oldest first, so after all pushes frame f (newest first) holds value tag f.
        for age in (0..frames).rev() {
            let mut frame = [0.0; LEGS * scope_sim::FRAME_COLS];
            for leg in 0..LEGS {
                for col in 0..scope_sim::FRAME_COLS {
                    frame[leg * scope_sim::FRAME_COLS + col] =
                        (leg * 1000 + age * 10 + col) as f64 * 1e-3;
                }
            }
            h.push_frame(&frame);
        }
        h
    }

    #[test]
    fn genome_lengths_match_the_paper() {
        assert_eq!(genome_len(&cfg(Method::Scope)).unwrap(), 108);
        assert_eq!(genome_len(&cfg(Method::Raw)).unwrap(), 5400);
        let mut small = cfg(Method::Scope);
        small.compression.k2 = 4; // 24 inputs: 24 weights + 54 biases
        assert_eq!(genome_len(&small).unwrap(), 78);
    }

    #[test]
    fn scope_policy_is_elementwise_linear_in_the_dct_block() {
        let c = cfg(Method::Scope);
        let mut p = LinearPolicy::new(&c).unwrap();
        let genome: Vec<f64> = (0..108).map(|i| (i as f64 * 0.37).sin()).collect();
        p.set_genome(&genome).unwrap();
        let h = scripted_history(50);
        let mut out = [0.0; GAIT_PARAMS];
        p.gait_params(&h, &mut out);
        // Independent reference: the naive DCT formula of the 6×9 block, row-major.
        let (n, m) = (LEGS, 450);
        let x = h.as_slice();
        for u in 0..6 {
            for v in 0..9 {
                let mut s = 0.0;
                for i in 0..n {
                    for k in 0..m {
                        s += x[i * m + k]
                            * (std::f64::consts::PI * (2 * i + 1) as f64 * u as f64
                                / (2 * n) as f64)
                                .cos()
                            * (std::f64::consts::PI * (2 * k + 1) as f64 * v as f64
                                / (2 * m) as f64)
                                .cos();
                    }
                }
                let a = if u == 0 {
                    (1.0 / n as f64).sqrt()
                } else {
                    (2.0 / n as f64).sqrt()
                };
                let b = if v == 0 {
                    (1.0 / m as f64).sqrt()
                } else {
                    (2.0 / m as f64).sqrt()
                };
                let coef = a * b * s;
                let j = 9 * u + v;
                let want = genome[j] * coef + genome[54 + j];
                assert!((out[j] - want).abs() < 1e-9, "j={j}: {} vs {want}", out[j]);
            }
        }
    }

    #[test]
    fn small_blocks_leave_the_tail_to_the_biases() {
        let mut c = cfg(Method::Scope);
        c.compression.k2 = 4;
        let mut p = LinearPolicy::new(&c).unwrap();
        let mut genome = vec![0.0; 78];
        for (j, g) in genome[24..].iter_mut().enumerate() {
            *g = j as f64;
        }
        p.set_genome(&genome).unwrap();
        let mut out = [0.0; GAIT_PARAMS];
        p.gait_params(&scripted_history(50), &mut out);
        for (j, o) in out.iter().enumerate() {
            assert_eq!(*o, j as f64);
        }
    }

    #[test]
    fn raw_reductions_follow_their_formulas() {
        let h = scripted_history(50);
        let x = h.as_slice().to_vec();
        let genome: Vec<f64> = (0..5400).map(|i| ((i % 97) as f64) * 0.01 - 0.3).collect();
        let (w, b) = genome.split_at(2700);
        for red in [RawReduction::First54, RawReduction::Mean, RawReduction::Sum] {
            let mut c = cfg(Method::Raw);
            c.policy.raw_reduction = red;
            let mut p = LinearPolicy::new(&c).unwrap();
            p.set_genome(&genome).unwrap();
            let mut out = [0.0; GAIT_PARAMS];
            p.gait_params(&h, &mut out);
            for leg in 0..6 {
                for col in 0..9 {
                    let j = 9 * leg + col;
                    let want = match red {
                        RawReduction::First54 => w[j] * x[j] + b[j],
                        _ => {
                            let s: f64 = (0..50)
                                .map(|f| {
                                    let i = 450 * leg + 9 * f + col;
                                    w[i] * x[i] + b[i]
                                })
                                .sum();
                            if red == RawReduction::Mean {
                                s / 50.0
                            } else {
                                s
                            }
                        }
                    };
                    assert!((out[j] - want).abs() < 1e-9, "{red:?} j={j}");
                }
            }
        }
    }

    #[test]
    fn wrong_genome_length_is_an_error() {
        let mut p = LinearPolicy::new(&cfg(Method::Scope)).unwrap();
        let msg = p.set_genome(&[0.0; 5]).unwrap_err().to_string();
        assert!(msg.contains("5 genes") && msg.contains("108"), "{msg}");
    }
}
