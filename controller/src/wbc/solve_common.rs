//! Acceptance of a clarabel result, shared by the solve paths: only a solved, finite
//! solution passes.

use clarabel::solver::SolverStatus;

use super::error::WbcError;

pub(crate) fn accept_solution(
    status: SolverStatus,
    iterations: u32,
    x: &[f64],
    accept_almost_solved: bool,
) -> Result<(), WbcError> {
    let ok = status == SolverStatus::Solved
        || (accept_almost_solved && status == SolverStatus::AlmostSolved);
    if !ok {
        return Err(WbcError::SolverFailed { status, iterations });
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(WbcError::NonFiniteSolution);
    }
    Ok(())
}
