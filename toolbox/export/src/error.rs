//! What can go wrong exporting: bad input (named field, what was expected) or a numerical
//! failure of the re-check.

/// An export error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    /// Bad input: the field (or parameter name) and what was expected.
    #[error("{field}: {message}")]
    Input {
        /// Field, flag or parameter name.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The re-check could not be computed (a diagram or a grade failed).
    #[error("{0}")]
    Numeric(String),
}

/// A bad-input error.
pub fn input(field: impl Into<String>, message: impl Into<String>) -> ExportError {
    ExportError::Input { field: field.into(), message: message.into() }
}

/// A numerical error from any displayable cause.
pub fn numeric(e: impl std::fmt::Display) -> ExportError {
    ExportError::Numeric(e.to_string())
}
