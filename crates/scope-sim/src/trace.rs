//! The per-control-step trace of a trial and its CSV form (read by the replay page).

use std::io::{Read, Write};

use crate::{GAIT_PARAMS, LEG_NAMES, LEGS, MOTOR_NAMES, MOTORS};

/// One control step of a traced trial (world frame, metres, radians).
#[derive(Clone, Debug, PartialEq)]
pub struct TraceRow {
    /// The simulator's trial index (0 = its first trial).
    pub trial: u64,
    /// Control step within the trial.
    pub step: usize,
    /// MuJoCo's simulation time at the end of the step.
    pub t_s: f64,
    /// Body (torso) position.
    pub body_pos: [f64; 3],
    /// Body orientation quaternion (w, x, y, z).
    pub body_quat: [f64; 4],
    /// Joint angles, motor order (RPC … LAT).
    pub q: [f64; MOTORS],
    /// For each leg (RP RM RA LP LM LA): hip (coxa joint), knee (femur joint), ankle (tibia
    /// joint), foot centre: `points[4·leg + k]`.
    pub points: [[f64; 3]; LEGS * 4],
    /// Whether each leg's foot touches anything.
    pub contact: [bool; LEGS],
    /// Ground-plane distance of the body from its position at the start of this trial.
    pub distance_m: f64,
    /// The 54 gait parameters in force.
    pub params: [f64; GAIT_PARAMS],
}

/// Errors reading or writing a trace CSV.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The CSV layer failed (I/O or syntax).
    #[error("trace CSV: {0}")]
    Csv(#[from] csv::Error),
    /// The header is not the trace header.
    #[error("trace CSV: unexpected header (column {col}: found {found:?}, expected {expected:?})")]
    Header {
        /// Column index.
        col: usize,
        /// What the file has.
        found: String,
        /// What a trace has.
        expected: String,
    },
    /// A value does not parse.
    #[error("trace CSV line {line}, column {column}: {value:?} is not a number")]
    Value {
        /// 1-based line number.
        line: u64,
        /// Column name.
        column: String,
        /// The text found.
        value: String,
    },
}

const POINT_NAMES: [&str; 4] = ["hip", "knee", "ankle", "foot"];

/// The trace's CSV header, exactly as in docs/design.md.
pub fn trace_header() -> Vec<String> {
    let mut h: Vec<String> = [
        "trial", "step", "t_s", "body_x", "body_y", "body_z", "body_qw", "body_qx", "body_qy",
        "body_qz",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    h.extend(MOTOR_NAMES.iter().map(|m| format!("q_{m}")));
    for leg in LEG_NAMES {
        for p in POINT_NAMES {
            for a in ["x", "y", "z"] {
                h.push(format!("{leg}_{p}_{a}"));
            }
        }
    }
    h.extend(LEG_NAMES.iter().map(|l| format!("{l}_contact")));
    h.push("distance_m".into());
    h.extend((0..GAIT_PARAMS).map(|k| format!("p{k}")));
    h
}

/// Writes `rows` with the header. Floats are written in Rust's shortest round-trip form, so
/// [`read_trace_csv`] gives back the same numbers.
pub fn write_trace_csv<W: Write>(w: W, rows: &[TraceRow]) -> Result<(), TraceError> {
    let mut wr = csv::Writer::from_writer(w);
    wr.write_record(trace_header())?;
    let mut rec: Vec<String> = Vec::with_capacity(200);
    for r in rows {
        rec.clear();
        rec.push(r.trial.to_string());
        rec.push(r.step.to_string());
        rec.push(r.t_s.to_string());
        rec.extend(
            r.body_pos
                .iter()
                .chain(&r.body_quat)
                .chain(&r.q)
                .map(f64::to_string),
        );
        rec.extend(r.points.iter().flatten().map(f64::to_string));
        rec.extend(
            r.contact
                .iter()
                .map(|&c| if c { "1".to_string() } else { "0".to_string() }),
        );
        rec.push(r.distance_m.to_string());
        rec.extend(r.params.iter().map(f64::to_string));
        wr.write_record(&rec)?;
    }
    wr.flush().map_err(csv::Error::from)?;
    Ok(())
}

/// Reads a CSV written by [`write_trace_csv`].
pub fn read_trace_csv<R: Read>(r: R) -> Result<Vec<TraceRow>, TraceError> {
    let mut rd = csv::Reader::from_reader(r);
    let want = trace_header();
    let got = rd.headers()?.clone();
    for (col, expected) in want.iter().enumerate() {
        let found = got.get(col).unwrap_or("").to_string();
        if &found != expected {
            return Err(TraceError::Header {
                col,
                found,
                expected: expected.clone(),
            });
        }
    }
    let mut rows = Vec::new();
    for rec in rd.records() {
        let rec = rec?;
        let line = rec.position().map_or(0, |p| p.line());
        let num = |k: usize| -> Result<f64, TraceError> {
            let s = rec.get(k).unwrap_or("");
            s.trim().parse::<f64>().map_err(|_| TraceError::Value {
                line,
                column: want[k].clone(),
                value: s.into(),
            })
        };
        let int = |k: usize| -> Result<u64, TraceError> {
            let s = rec.get(k).unwrap_or("");
            s.trim().parse::<u64>().map_err(|_| TraceError::Value {
                line,
                column: want[k].clone(),
                value: s.into(),
            })
        };
        let mut k = 3;
        let mut take = |n: usize| -> Result<Vec<f64>, TraceError> {
            let v = (k..k + n).map(num).collect::<Result<Vec<_>, _>>()?;
            k += n;
            Ok(v)
        };
        let body = take(7)?;
        let q = take(MOTORS)?;
        let pts = take(LEGS * 12)?;
        let contact = take(LEGS)?;
        let dist = take(1)?;
        let params = take(GAIT_PARAMS)?;
        rows.push(TraceRow {
            trial: int(0)?,
            step: int(1)? as usize,
            t_s: num(2)?,
            body_pos: [body[0], body[1], body[2]],
            body_quat: [body[3], body[4], body[5], body[6]],
            q: std::array::from_fn(|i| q[i]),
            points: std::array::from_fn(|p| [pts[3 * p], pts[3 * p + 1], pts[3 * p + 2]]),
            contact: std::array::from_fn(|l| contact[l] != 0.0),
            distance_m: dist[0],
            params: std::array::from_fn(|i| params[i]),
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_matches_the_design() {
        let h = trace_header();
        assert_eq!(h.len(), 10 + 18 + 72 + 6 + 1 + 54);
        assert_eq!(h[10], "q_RPC");
        assert_eq!(h[27], "q_LAT");
        assert_eq!(h[28], "RP_hip_x");
        assert_eq!(h[28 + 11], "RP_foot_z");
        assert_eq!(h[100], "RP_contact");
        assert_eq!(h[106], "distance_m");
        assert_eq!(h[107], "p0");
        assert_eq!(h[160], "p53");
    }

    #[test]
    fn csv_round_trips() {
        let row = TraceRow {
            trial: 3,
            step: 17,
            t_s: 0.1 + 0.2,
            body_pos: [1.0 / 3.0, -2.5, 0.67],
            body_quat: [1.0, 0.0, -0.0, 1e-300],
            q: std::array::from_fn(|i| i as f64 * 0.1),
            points: std::array::from_fn(|p| [p as f64, -(p as f64), 0.5]),
            contact: [true, false, true, false, true, true],
            distance_m: 2.0_f64.sqrt(),
            params: std::array::from_fn(|i| (i as f64).sin()),
        };
        let mut buf = Vec::new();
        write_trace_csv(&mut buf, &[row.clone(), row.clone()]).unwrap();
        let back = read_trace_csv(buf.as_slice()).unwrap();
        assert_eq!(back, vec![row.clone(), row]);
        let bad = String::from_utf8(buf)
            .unwrap()
            .replacen("trial", "trail", 1);
        assert!(
            read_trace_csv(bad.as_bytes())
                .unwrap_err()
                .to_string()
                .contains("column 0")
        );
    }
}
