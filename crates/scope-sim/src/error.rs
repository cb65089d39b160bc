//! The error type of the crate.

use thiserror::Error;

/// Everything that can go wrong when building or restoring a [`crate::Simulator`].
///
/// A fault *during* a trial (a blow-up, a MuJoCo warning) is not an error: it ends that trial with
/// [`crate::TrialResult::fault`] set, and the simulator goes on.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A configuration field has a value outside its allowed range.
    #[error("sim.{field} = {value}: {allowed}")]
    Config {
        /// The field's name inside the `[sim]` table, e.g. `physics_dt_s`.
        field: &'static str,
        /// The offending value, as written.
        value: String,
        /// What would be allowed.
        allowed: String,
    },
    /// MuJoCo could not read or compile the model.
    #[error("cannot load the robot model {path}: {reason}")]
    ModelLoad {
        /// The model's path, or `built-in assets/mantis.xml`.
        path: String,
        /// MuJoCo's message, on one line.
        reason: String,
    },
    /// The model loaded but does not follow the naming conventions of scope-sim.
    #[error("robot model {path} does not follow the scope-sim conventions: {reason}")]
    ModelConvention {
        /// The model's path, or `built-in assets/mantis.xml`.
        path: String,
        /// What is missing or wrong.
        reason: String,
    },
    /// A snapshot does not fit this simulator (another model or configuration).
    #[error("cannot restore the simulator snapshot: {0}")]
    Snapshot(String),
}

impl SimError {
    pub(crate) fn config(
        field: &'static str,
        value: impl ToString,
        allowed: impl Into<String>,
    ) -> Self {
        SimError::Config {
            field,
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}
