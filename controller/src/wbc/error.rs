//! Why a whole-body QP tick produced no command. Every failure is an error value, so a
//! failed or non-finite solve can never be mistaken for a result (DESIGN §4).

use clarabel::solver::SolverStatus;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum WbcError {
    #[error("non-finite value in QP input `{0}`")]
    NonFiniteInput(&'static str),
    #[error("dimension mismatch in `{what}`: expected {expected}, got {got}")]
    Dimension {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("invalid QP input: {0}")]
    InvalidInput(&'static str),
    #[error("bounds cross at variable {index}: min {min} > max {max}")]
    CrossedBounds { index: usize, min: f64, max: f64 },
    #[error("Hessian block of vdot is not positive definite (pivot {pivot} = {value:e})")]
    NotPositiveDefinite { pivot: usize, value: f64 },
    #[error("clarabel setup failed: {0}")]
    Setup(String),
    #[error("clarabel data update rejected: {0}")]
    Update(String),
    #[error("clarabel returned {status:?} after {iterations} iterations")]
    SolverFailed {
        status: SolverStatus,
        iterations: u32,
    },
    #[error("the QP solution contains a non-finite value")]
    NonFiniteSolution,
    #[error("vdot bound active set did not settle after {0} re-solves")]
    ActiveSetLimit(u32),
    #[error("reduced path: {reduced}; full problem: {full}")]
    BothPathsFailed { reduced: String, full: String },
}

/// Fails with `NonFiniteInput(what)` when any value is NaN or infinite.
pub(crate) fn check_finite<'a>(
    what: &'static str,
    values: impl IntoIterator<Item = &'a f64>,
) -> Result<(), WbcError> {
    if values.into_iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(WbcError::NonFiniteInput(what))
    }
}
