//! Pushes: a condition of the world (`sim.push`), data merged into a [`crate::SimConfig`] like
//! any other field. A horizontal force on the torso for `duration_s` (MuJoCo's `xfrc_applied`,
//! as in humanoid push-recovery work: 100 N for 0.2 s), or an instantaneous change of the
//! torso's horizontal velocity (`velocity_m_s`, legged_gym's push), first at `first_s` into
//! every trial and then every `every_s`. The direction is a fixed heading in degrees (0 = +x,
//! the walking direction; 90 = +y) or `"random"`: drawn for each push, uniform in [0°, 360°),
//! from the simulator's seeded condition stream ([`crate::Simulator::seed_conditions`]), which
//! snapshots carry, so a run with random pushes resumes bit-identically.
//!
//! Time is the trial's own (control steps since the trial began × `control_dt_s`), so pushes
//! fall at the same moments of every trial, in either trial mode. A push is applied from the
//! first control step whose start is at or after its time, for `⌈duration_s / control_dt_s⌉`
//! control steps.

use serde::{Deserialize, Serialize};

use crate::SimError;

/// Where a push points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PushDirection {
    /// A heading in degrees (0 = +x, the walking direction; 90 = +y).
    Degrees(f64),
    /// `"random"`: drawn per push from the seeded condition stream.
    Named(String),
}

impl Default for PushDirection {
    fn default() -> Self {
        PushDirection::Named("random".into())
    }
}

/// `sim.push`: see the module docs. Exactly one of `force_n` and `velocity_m_s` is set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// The force (N), applied for `duration_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_n: Option<f64>,
    /// Or the velocity kick (m/s), added to the torso's horizontal velocity at once.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_m_s: Option<f64>,
    /// How long a force push lasts (s): 0.2.
    #[serde(default = "default_duration_s")]
    pub duration_s: f64,
    /// When the first push comes, in seconds from the start of each trial.
    pub first_s: f64,
    /// Then every this many seconds (absent: one push per trial).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every_s: Option<f64>,
    /// The heading: degrees, or `"random"` (the default).
    #[serde(default)]
    pub direction: PushDirection,
}

fn default_duration_s() -> f64 {
    0.2
}

/// What a push does in one control step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum PushStep {
    /// Nothing.
    None,
    /// A push starts here (draw its direction if random), and pushes.
    Start,
    /// A force push goes on.
    Continue,
}

impl Push {
    /// Checks the fields; errors name the field (`sim.push.force_n`, …).
    pub fn validate(&self) -> Result<(), SimError> {
        let nonneg = |field: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(SimError::config(field, v, "must be a finite number >= 0"))
            }
        };
        match (self.force_n, self.velocity_m_s) {
            (Some(f), None) => {
                nonneg("push.force_n", f)?;
                if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
                    return Err(SimError::config(
                        "push.duration_s",
                        self.duration_s,
                        "must be a finite number > 0",
                    ));
                }
            }
            (None, Some(v)) => nonneg("push.velocity_m_s", v)?,
            (f, v) => {
                return Err(SimError::config(
                    "push",
                    format!("force_n = {f:?}, velocity_m_s = {v:?}"),
                    "give exactly one of force_n (a force for duration_s) and velocity_m_s (a kick)",
                ));
            }
        }
        nonneg("push.first_s", self.first_s)?;
        if let Some(e) = self.every_s
            && !(e.is_finite() && e > 0.0)
        {
            return Err(SimError::config(
                "push.every_s",
                e,
                "must be a finite number > 0 (or absent: one push per trial)",
            ));
        }
        match &self.direction {
            PushDirection::Degrees(d) if !d.is_finite() => Err(SimError::config(
                "push.direction",
                d,
                "must be \"random\" or a finite heading in degrees",
            )),
            PushDirection::Named(n) if n != "random" => Err(SimError::config(
                "push.direction",
                format!("{n:?}"),
                "must be \"random\" or a heading in degrees",
            )),
            _ => Ok(()),
        }
    }

    /// What the control step starting at trial time `t` (s) does, for control steps of `dt`.
    pub(crate) fn step(&self, t: f64, dt: f64) -> PushStep {
        if t + 1e-9 < self.first_s {
            return PushStep::None;
        }
        // The latest push time at or before the end of this step.
        let since_first = t - self.first_s;
        let k = match self.every_s {
            Some(e) => ((since_first + 1e-9) / e).floor(),
            None => 0.0,
        };
        let start = self.first_s + k * self.every_s.unwrap_or(0.0);
        let into = t - start;
        if into > -1e-9 && into < dt - 1e-9 {
            return PushStep::Start;
        }
        let steps = (self.duration_s / dt - 1e-9).ceil().max(1.0);
        if self.force_n.is_some() && into >= 0.0 && into < steps * dt - 1e-9 {
            PushStep::Continue
        } else {
            PushStep::None
        }
    }

    /// The fixed heading in radians, if the direction is not random.
    pub(crate) fn heading_rad(&self) -> Option<f64> {
        match self.direction {
            PushDirection::Degrees(d) => Some(d.to_radians()),
            PushDirection::Named(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn push(first: f64, every: Option<f64>, force: bool) -> Push {
        Push {
            force_n: force.then_some(100.0),
            velocity_m_s: (!force).then_some(0.5),
            duration_s: 0.2,
            first_s: first,
            every_s: every,
            direction: PushDirection::default(),
        }
    }

    #[test]
    fn a_force_push_lasts_its_duration_in_control_steps_and_repeats() {
        let p = push(5.0, Some(5.0), true);
        let dt = 0.032;
        let steps: Vec<PushStep> = (0..470).map(|s| p.step(s as f64 * dt, dt)).collect();
        let starts: Vec<usize> = (0..470).filter(|&s| steps[s] == PushStep::Start).collect();
        // 5, 10 and 15 s: the first control steps starting at or after them (157·0.032 =
        // 5.024; the last, 469·0.032 = 15.008, is the trial's last step).
        assert_eq!(starts, vec![157, 313, 469]);
        // ⌈0.2 / 0.032⌉ = 7 steps each: the start and 6 more (the last cut by the trial's end).
        for &s in &starts[..2] {
            assert!(steps[s + 1..s + 7].iter().all(|x| *x == PushStep::Continue));
            assert_eq!(steps[s + 7], PushStep::None);
        }
        let pushing = steps.iter().filter(|x| **x != PushStep::None).count();
        assert_eq!(pushing, 7 + 7 + 1);
    }

    #[test]
    fn a_kick_is_one_step_and_a_single_push_comes_once() {
        let dt = 0.032;
        let kick = push(1.0, None, false);
        let steps: Vec<PushStep> = (0..470).map(|s| kick.step(s as f64 * dt, dt)).collect();
        assert_eq!(steps.iter().filter(|x| **x == PushStep::Start).count(), 1);
        assert_eq!(
            steps.iter().filter(|x| **x == PushStep::Continue).count(),
            0
        );
    }

    #[test]
    fn bad_pushes_are_one_line_errors_naming_the_field() {
        let mut p = push(5.0, Some(5.0), true);
        p.force_n = Some(-1.0);
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("sim.push.force_n = -1")
        );
        let mut p = push(5.0, Some(0.0), true);
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("sim.push.every_s")
        );
        p.every_s = None;
        p.velocity_m_s = Some(1.0);
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("exactly one")
        );
        let mut p = push(5.0, None, false);
        p.direction = PushDirection::Named("left".into());
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("sim.push.direction")
        );
        push(0.0, None, false).validate().unwrap();
    }
}
