//! The per-control-step trace of a trial and its CSV form (read by the replay page and
//! `scope dct-view`).

use std::io::{Read, Write};

use crate::RobotLayout;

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
    /// Joint angles, motor order.
    pub q: Vec<f64>,
    /// For each leg (robot order): the anchor of each of its joints, root to tip, then the foot
    /// centre: `points[(J + 1)·leg + k]` for J joints per leg (the Mantis: coxa, femur, tibia
    /// joints, foot).
    pub points: Vec<[f64; 3]>,
    /// Whether each leg's foot touches anything.
    pub contact: Vec<bool>,
    /// Ground-plane distance of the body from its position at the start of this trial.
    pub distance_m: f64,
    /// The gait parameters in force (3 per motor).
    pub params: Vec<f64>,
    /// The horizontal force `sim.push` applies to the torso during this step, (x, y) in N
    /// (zero when none).
    pub push_n: [f64; 2],
    /// The velocity kick `sim.push.velocity_m_s` gave the torso at the start of this step,
    /// (x, y) in m/s (zero on every other step).
    pub kick_m_s: [f64; 2],
}

/// A trace read back from CSV: the robot's shape (from the header) and the rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Leg names, robot order.
    pub legs: Vec<String>,
    /// Joint roles per leg, root to tip.
    pub roles: Vec<String>,
    /// Actuator (motor) names, motor order.
    pub motors: Vec<String>,
    /// The rows.
    pub rows: Vec<TraceRow>,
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

/// The trace's CSV header for a robot (docs/design.md): `trial, step, t_s, body_x, body_y,
/// body_z, body_qw, body_qx, body_qy, body_qz`, `q_<motor>` per motor, then per leg
/// `<leg>_<role>_{x,y,z}` per joint and `<leg>_foot_{x,y,z}`, then `<leg>_contact` per leg,
/// `distance_m`, `p0 …` (3 per motor), and the push of the step: `push_x_n, push_y_n,
/// kick_x_m_s, kick_y_m_s`.
pub fn trace_header(robot: &RobotLayout) -> Vec<String> {
    header(&robot.legs, &robot.roles, &robot.actuators)
}

fn header(legs: &[String], roles: &[String], motors: &[String]) -> Vec<String> {
    let mut h: Vec<String> = [
        "trial", "step", "t_s", "body_x", "body_y", "body_z", "body_qw", "body_qx", "body_qy",
        "body_qz",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    h.extend(motors.iter().map(|m| format!("q_{m}")));
    for leg in legs {
        for p in roles.iter().map(String::as_str).chain(["foot"]) {
            for a in ["x", "y", "z"] {
                h.push(format!("{leg}_{p}_{a}"));
            }
        }
    }
    h.extend(legs.iter().map(|l| format!("{l}_contact")));
    h.push("distance_m".into());
    h.extend((0..3 * motors.len()).map(|k| format!("p{k}")));
    h.extend(PUSH_COLUMNS.map(String::from));
    h
}

/// The push columns that end a trace row.
const PUSH_COLUMNS: [&str; 4] = ["push_x_n", "push_y_n", "kick_x_m_s", "kick_y_m_s"];

/// Writes `rows` of `robot` with the header. Floats are written in Rust's shortest round-trip
/// form, so [`read_trace_csv`] gives back the same numbers.
pub fn write_trace_csv<W: Write>(
    w: W,
    robot: &RobotLayout,
    rows: &[TraceRow],
) -> Result<(), TraceError> {
    let mut wr = csv::Writer::from_writer(w);
    wr.write_record(trace_header(robot))?;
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
        rec.extend(r.push_n.iter().chain(&r.kick_m_s).map(f64::to_string));
        wr.write_record(&rec)?;
    }
    wr.flush().map_err(csv::Error::from)?;
    Ok(())
}

/// Legs, roles, motors.
type Shape = (Vec<String>, Vec<String>, Vec<String>);

/// The robot's shape from a trace header: legs (the `_contact` columns), motors (the `q_`
/// columns), roles (the first leg's point columns).
fn shape_of(got: &csv::StringRecord) -> Result<Shape, TraceError> {
    let cols: Vec<&str> = got.iter().collect();
    let motors: Vec<String> = cols
        .iter()
        .skip(10)
        .take_while(|c| c.starts_with("q_"))
        .map(|c| c["q_".len()..].to_string())
        .collect();
    let legs: Vec<String> = cols
        .iter()
        .filter_map(|c| c.strip_suffix("_contact"))
        .map(str::to_string)
        .collect();
    let mut roles = Vec::new();
    if let Some(leg) = legs.first() {
        for c in cols.iter().skip(10 + motors.len()).step_by(3) {
            let Some(p) = c
                .strip_prefix(leg.as_str())
                .and_then(|r| r.strip_prefix('_'))
                .and_then(|r| r.strip_suffix("_x"))
            else {
                break;
            };
            if p == "foot" {
                break;
            }
            roles.push(p.to_string());
        }
    }
    Ok((legs, roles, motors))
}

/// Reads a CSV written by [`write_trace_csv`] (any robot: the header says its shape).
pub fn read_trace_csv<R: Read>(r: R) -> Result<Trace, TraceError> {
    let mut rd = csv::Reader::from_reader(r);
    let got = rd.headers()?.clone();
    let (legs, roles, motors) = shape_of(&got)?;
    let want = header(&legs, &roles, &motors);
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
    if got.len() != want.len() || motors.is_empty() || legs.is_empty() {
        return Err(TraceError::Header {
            col: want.len().min(got.len()),
            found: got.get(want.len()).unwrap_or("").to_string(),
            expected: "end of the header (a robot with legs, joints and motors)".into(),
        });
    }
    let (m, l, pts) = (motors.len(), legs.len(), legs.len() * (roles.len() + 1));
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
        let q = take(m)?;
        let p = take(3 * pts)?;
        let contact = take(l)?;
        let dist = take(1)?;
        let params = take(3 * m)?;
        let push = take(PUSH_COLUMNS.len())?;
        rows.push(TraceRow {
            trial: int(0)?,
            step: int(1)? as usize,
            t_s: num(2)?,
            body_pos: [body[0], body[1], body[2]],
            body_quat: [body[3], body[4], body[5], body[6]],
            q,
            points: p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            contact: contact.iter().map(|&c| c != 0.0).collect(),
            distance_m: dist[0],
            params,
            push_n: [push[0], push[1]],
            kick_m_s: [push[2], push[3]],
        });
    }
    Ok(Trace {
        legs,
        roles,
        motors,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(legs: &[&str], roles: &[&str], motors: &[&str]) -> RobotLayout {
        RobotLayout {
            model: "test".into(),
            legs: legs.iter().map(|s| s.to_string()).collect(),
            roles: roles.iter().map(|s| s.to_string()).collect(),
            actuators: motors.iter().map(|s| s.to_string()).collect(),
            limits_rad: vec![],
            gaits: vec![],
            torso_half_size: None,
            foot_radius_m: 0.1,
            reset_when_tipped: false,
            joint_sign: vec![1.0; motors.len()],
        }
    }

    fn mantis() -> RobotLayout {
        let legs = ["RP", "RM", "RA", "LP", "LM", "LA"];
        let motors: Vec<String> = legs
            .iter()
            .flat_map(|l| ["C", "F", "T"].map(|j| format!("{l}{j}")))
            .collect();
        let m: Vec<&str> = motors.iter().map(String::as_str).collect();
        robot(&legs, &["coxa", "femur", "tibia"], &m)
    }

    #[test]
    fn header_matches_the_design() {
        let h = trace_header(&mantis());
        assert_eq!(h.len(), 10 + 18 + 72 + 6 + 1 + 54 + 4);
        assert_eq!(h[10], "q_RPC");
        assert_eq!(h[27], "q_LAT");
        assert_eq!(h[28], "RP_coxa_x");
        assert_eq!(h[28 + 3], "RP_femur_x");
        assert_eq!(h[28 + 11], "RP_foot_z");
        assert_eq!(h[100], "RP_contact");
        assert_eq!(h[106], "distance_m");
        assert_eq!(h[107], "p0");
        assert_eq!(h[160], "p53");
        assert_eq!(
            h[161..],
            ["push_x_n", "push_y_n", "kick_x_m_s", "kick_y_m_s"]
        );
    }

    fn row(motors: usize, points: usize, legs: usize) -> TraceRow {
        TraceRow {
            trial: 3,
            step: 17,
            t_s: 0.1 + 0.2,
            body_pos: [1.0 / 3.0, -2.5, 0.67],
            body_quat: [1.0, 0.0, -0.0, 1e-300],
            q: (0..motors).map(|i| i as f64 * 0.1).collect(),
            points: (0..points).map(|p| [p as f64, -(p as f64), 0.5]).collect(),
            contact: (0..legs).map(|l| l % 2 == 0).collect(),
            distance_m: 2.0_f64.sqrt(),
            params: (0..3 * motors).map(|i| (i as f64).sin()).collect(),
            push_n: [100.0 * 0.6, -80.0],
            kick_m_s: [0.0, 1.0 / 7.0],
        }
    }

    #[test]
    fn csv_round_trips_for_any_robot() {
        for (r, row) in [
            (mantis(), row(18, 24, 6)),
            // A quadruped with two joints per leg.
            (
                robot(
                    &["RH", "RF", "LH", "LF"],
                    &["hip", "knee"],
                    &["a", "b", "c", "d", "e", "f", "g", "h"],
                ),
                row(8, 12, 4),
            ),
        ] {
            let mut buf = Vec::new();
            write_trace_csv(&mut buf, &r, &[row.clone(), row.clone()]).unwrap();
            let back = read_trace_csv(buf.as_slice()).unwrap();
            assert_eq!(back.rows, vec![row.clone(), row]);
            assert_eq!(
                (back.legs, back.roles, back.motors),
                (r.legs, r.roles, r.actuators)
            );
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
}
