//! Why a fit was refused: each variant's message is one line naming the line, column or
//! figure at fault.

/// A refused recording or fit.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum FitError {
    /// The CSV text itself: no header, a row of the wrong width, a repeated column name.
    #[error("line {line}: {reason}")]
    Csv { line: usize, reason: String },
    /// A value that is not a number, not finite or out of its range.
    #[error("line {line}, column {column}: {reason}")]
    Value {
        line: usize,
        column: String,
        reason: String,
    },
    /// A required column is missing.
    #[error("no column '{0}' in the header ({1})")]
    MissingColumn(String, String),
    /// The data cannot support the fit asked for (too few points, a constant input, orders
    /// above what the data supports, an ill-conditioned problem).
    #[error("{0}")]
    IllPosed(String),
    /// A bad argument (an order, a split fraction).
    #[error("{0}")]
    Argument(String),
}
