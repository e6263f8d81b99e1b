//! The error every check returns.

use dpd_core::{Pair, Site};

/// A property a force law broke, with the numbers that show it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{check} violated: {detail}\n    for {at}")]
pub struct Violation {
    /// Which property, e.g. "Newton's third law".
    pub check: &'static str,
    /// What was measured against what was expected.
    pub detail: String,
    /// The pair or system it happened for.
    pub at: String,
}

impl Violation {
    /// A violation of `check` for one pair.
    pub fn for_pair(check: &'static str, pair: &Pair, detail: String) -> Self {
        Self { check, detail, at: describe(pair) }
    }

    /// A violation of `check` for a whole system (`at` describes it).
    pub fn for_system(check: &'static str, at: impl Into<String>, detail: String) -> Self {
        Self { check, detail, at: at.into() }
    }
}

fn site(s: &Site) -> String {
    format!("id {} species {} radius {} mass {} spin {}", s.id, s.species.0, s.radius, s.mass, s.angular_velocity)
}

/// One line with everything a kernel saw of `pair`.
pub(crate) fn describe(pair: &Pair) -> String {
    format!("pair r = {} (|r| = {}), v = {}; i: {}; j: {}", pair.r, pair.dist, pair.v, site(&pair.i), site(&pair.j))
}
