//! The pose sensor and the pose history it fills (reference sheet §2).

use serde::{Deserialize, Serialize};

use crate::HistoryLayout;

/// The pose-history matrix X: one row per leg × `frame_cols · frames` columns, row-major,
/// newest frame first: `X = [frame_t, frame_t-1, …, frame_t-(frames-1)]`.
///
/// Row = leg (the robot's leg order; the Mantis: RP, RM, RA, LP, LM, LA); within a frame the
/// `frame_cols = 3·J` columns are `[angle, velocity, acceleration]` of each of the leg's J joints,
/// root to tip (the Mantis: coxa, femur, tibia: 9 columns), so entry `X[leg, frame_cols·k + c]`
/// is column `c` of the frame taken `k` cycles ago. It starts as zeros; in continuous mode it is
/// never cleared (a new controller sees its predecessor's frames), in reset mode it is cleared
/// at the start of every trial.
///
/// With [`HistoryLayout::Release`] the slots hold what the release's `SCOPE.py` builds instead:
/// `X = [frame_t, frame_t, frame_t-1, …, frame_t-(frames-2)]`, the newest frame twice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseHistory {
    rows: usize,
    frame_cols: usize,
    frames: usize,
    data: Vec<f64>,
    #[serde(default, skip_serializing_if = "is_fifty")]
    layout: HistoryLayout,
}

fn is_fifty(l: &HistoryLayout) -> bool {
    *l == HistoryLayout::Fifty
}

impl PoseHistory {
    /// An all-zero history of `rows` legs, `frame_cols` values per leg and frame, and `frames`
    /// frames (each at least 1).
    pub fn new(rows: usize, frame_cols: usize, frames: usize) -> Self {
        let (rows, frame_cols, frames) = (rows.max(1), frame_cols.max(1), frames.max(1));
        PoseHistory {
            rows,
            frame_cols,
            frames,
            data: vec![0.0; rows * frame_cols * frames],
            layout: HistoryLayout::Fifty,
        }
    }

    /// An all-zero history like [`PoseHistory::new`]'s, laid out as `layout` says.
    pub fn with_layout(
        rows: usize,
        frame_cols: usize,
        frames: usize,
        layout: HistoryLayout,
    ) -> Self {
        PoseHistory {
            layout,
            ..PoseHistory::new(rows, frame_cols, frames)
        }
    }

    /// How the frames are laid out.
    pub fn layout(&self) -> HistoryLayout {
        self.layout
    }

    /// Rows of X: the legs.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Values per leg in one frame: 3 per joint (9 for the Mantis).
    pub fn frame_cols(&self) -> usize {
        self.frame_cols
    }

    /// Columns of X: `frame_cols · frames` (450 in the paper).
    pub fn cols(&self) -> usize {
        self.frame_cols * self.frames
    }

    /// Frames held.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// X as a row-major slice of `rows() · cols()` values.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// `X[row, col]`.
    pub fn get(&self, row: usize, col: usize) -> f64 {
        self.data[row * self.cols() + col]
    }

    /// Puts `frame` (row-major `rows × frame_cols`) in front and drops the oldest frame. In
    /// the release's layout slot 0 and slot 1 both take the new frame and slots 1.. move back
    /// one (the release prepends the frame to a 49-frame queue that already starts with it).
    pub fn push_frame(&mut self, frame: &[f64]) {
        let (cols, fc) = (self.cols(), self.frame_cols);
        let dup = self.layout == HistoryLayout::Release && self.frames >= 2;
        for (leg, row) in self.data.chunks_exact_mut(cols).enumerate() {
            let f = &frame[leg * fc..(leg + 1) * fc];
            if dup {
                row.copy_within(fc..cols - fc, 2 * fc);
                row[fc..2 * fc].copy_from_slice(f);
            } else {
                row.copy_within(0..cols - fc, fc);
            }
            row[..fc].copy_from_slice(f);
        }
    }

    /// Resets X to zeros (a fresh simulator, and the start of every reset-mode trial).
    pub(crate) fn clear(&mut self) {
        self.data.fill(0.0);
    }
}

/// Turns joint angles sampled once per control cycle into frames (one row per leg, 3 values per
/// joint): `vel = (pos − prev pos) / dt`, `acc = (vel − prev vel) / dt`, with `dt` the simulated
/// time between the two frames. The first frame of a simulator's life has velocity and
/// acceleration 0 (there is nothing to difference against).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct PoseSensor {
    prev: Option<SensorPrev>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct SensorPrev {
    time_s: f64,
    pos: Vec<f64>,
    vel: Vec<f64>,
}

impl PoseSensor {
    /// A sensor that has seen no frame yet.
    pub fn new() -> Self {
        PoseSensor::default()
    }

    /// The frame for joint angles `q` (motor order: leg, then joint) sampled at `time_s` (a
    /// clock that only moves forward, so `dt > 0`), for legs of `joints_per_leg` joints: row-major
    /// `legs × 3·joints_per_leg`, where motor `i` is joint `i % J` of leg `i / J` and its three
    /// values are adjacent.
    pub fn frame(&mut self, time_s: f64, q: &[f64], joints_per_leg: usize) -> Vec<f64> {
        let n = q.len();
        let mut vel = vec![0.0; n];
        let mut acc = vec![0.0; n];
        if let Some(p) = &self.prev
            && p.pos.len() == n
        {
            let dt = time_s - p.time_s;
            if dt > 0.0 {
                for i in 0..n {
                    vel[i] = (q[i] - p.pos[i]) / dt;
                    acc[i] = (vel[i] - p.vel[i]) / dt;
                }
            }
        }
        let j = joints_per_leg.max(1);
        let mut frame = vec![0.0; 3 * n];
        for i in 0..n {
            let base = (i / j) * 3 * j + (i % j) * 3;
            frame[base] = q[i];
            frame[base + 1] = vel[i];
            frame[base + 2] = acc[i];
        }
        self.prev = Some(SensorPrev {
            time_s,
            pos: q.to_vec(),
            vel,
        });
        frame
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MOTORS: usize = 18;

    /// A scripted sensor: joint i at frame k has angle (k+1)·(i+1)/100 + (k·k)/1000.
    fn script(k: usize) -> [f64; MOTORS] {
        std::array::from_fn(|i| (k + 1) as f64 * (i + 1) as f64 / 100.0 + (k * k) as f64 / 1000.0)
    }

    #[test]
    fn history_has_the_reference_layout() {
        let frames = 4;
        let dt = 3.136;
        let mut h = PoseHistory::new(6, 9, frames);
        assert_eq!((h.rows(), h.cols(), h.frames()), (6, 36, 4));
        assert!(h.as_slice().iter().all(|&v| v == 0.0));
        let mut sensor = PoseSensor::new();
        for k in 0..3 {
            let f = sensor.frame(k as f64 * dt, &script(k), 3);
            h.push_frame(&f);
        }
        // Independent reference: newest first; frame k = 2 at offset 0, k = 1 at 9, k = 0 at 18,
        // zeros in the oldest slot.
        for leg in 0..6 {
            for (slot, k) in [(0usize, 2usize), (1, 1), (2, 0)] {
                for j in 0..3 {
                    let i = 3 * leg + j;
                    let pos = script(k)[i];
                    let vel = if k == 0 {
                        0.0
                    } else {
                        (script(k)[i] - script(k - 1)[i]) / dt
                    };
                    let prev_vel = if k <= 1 {
                        0.0
                    } else {
                        (script(k - 1)[i] - script(k - 2)[i]) / dt
                    };
                    let acc = if k == 0 { 0.0 } else { (vel - prev_vel) / dt };
                    let col = 9 * slot + 3 * j;
                    assert!((h.get(leg, col) - pos).abs() < 1e-12);
                    assert!((h.get(leg, col + 1) - vel).abs() < 1e-12);
                    assert!((h.get(leg, col + 2) - acc).abs() < 1e-12);
                    // Row-major slice agrees with get().
                    assert_eq!(h.as_slice()[leg * 36 + col], h.get(leg, col));
                }
            }
            for c in 27..36 {
                assert_eq!(h.get(leg, c), 0.0);
            }
        }
        // A fourth and fifth push drop the oldest frame.
        h.push_frame(&[7.0; 54]);
        h.push_frame(&[8.0; 54]);
        assert_eq!(h.get(0, 0), 8.0);
        assert_eq!(h.get(5, 9), 7.0);
        assert!((h.get(3, 18) - script(2)[9]).abs() < 1e-12);
        assert!((h.get(3, 27) - script(1)[9]).abs() < 1e-12);
    }
}
