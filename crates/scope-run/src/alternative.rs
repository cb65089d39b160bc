//! The direction of a hypothesis: what an experiment's arm is predicted to do relative to its
//! control, and what a test's alternative is. A plan states it; the statistics (in the `scope`
//! crate) test it.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// The alternative hypothesis, about the first sample relative to the second.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Alternative {
    /// The first sample is stochastically greater than the second.
    Greater,
    /// The first sample is stochastically less than the second.
    Less,
    /// The distributions differ.
    TwoSided,
}

impl Alternative {
    /// The name used on the command line and in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Alternative::Greater => "greater",
            Alternative::Less => "less",
            Alternative::TwoSided => "two-sided",
        }
    }
}

impl fmt::Display for Alternative {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Alternative {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "greater" => Ok(Alternative::Greater),
            "less" => Ok(Alternative::Less),
            "two-sided" => Ok(Alternative::TwoSided),
            _ => Err(format!(
                "unknown alternative {s:?}; expected greater, less or two-sided"
            )),
        }
    }
}
