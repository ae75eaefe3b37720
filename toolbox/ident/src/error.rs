//! The one error type of the identification crate: bad input (a malformed structure, a range the
//! data does not cover, an unknown parameter), never a numerical outcome — fits report a
//! [`Status`](crate::lm::Status) instead.

/// Invalid input to an identification, verification or case run.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IdentError {
    /// An expression in a model matrix does not parse.
    #[error("{field}: cannot parse expression '{expr}': {reason}")]
    Expression {
        /// Where the expression is (`F[2][3]`, `delays.theta0`).
        field: String,
        /// The text as written.
        expr: String,
        /// What is wrong.
        reason: String,
    },
    /// An expression names a parameter that is not in the parameter table.
    #[error("{field}: unknown parameter '{name}' (declare it in [parameters])")]
    UnknownParameter {
        /// Where the name is used.
        field: String,
        /// The name.
        name: String,
    },
    /// Matrix sizes do not agree with the named states, inputs and outputs.
    #[error("{field}: expected {expected}, found {found}")]
    Dimension {
        /// Which matrix or list.
        field: String,
        /// Expected size.
        expected: String,
        /// Found size.
        found: String,
    },
    /// A fit range that the data do not cover, or an empty / inverted range.
    #[error("{pair}: fit range {omega_min}–{omega_max} rad/s {reason}")]
    Range {
        /// The response pair (`output/input`).
        pair: String,
        /// Lower end (rad/s).
        omega_min: f64,
        /// Upper end (rad/s).
        omega_max: f64,
        /// What is wrong with it.
        reason: String,
    },
    /// A named response pair, channel, input or output that does not exist.
    #[error("{field}: no {what} '{name}' (available: {available})")]
    Missing {
        /// Where it was asked for.
        field: String,
        /// What kind of thing (`response`, `channel`, `input`).
        what: String,
        /// The name asked for.
        name: String,
        /// What exists.
        available: String,
    },
    /// Any other inconsistency, described in words (the field first).
    #[error("{0}")]
    Invalid(String),
    /// A time series problem (non-monotonic time, NaN, missing channel).
    #[error(transparent)]
    Series(#[from] idtool_signal::SeriesError),
    /// A frequency-response estimation problem.
    #[error("frequency response: {0}")]
    FreqResp(String),
}
