//! What one QP solve returns: the optimal v̇ and ρ with status and timing. It is only
//! handed out for a solved, finite result; every failure is a `WbcError`.

use clarabel::solver::SolverStatus;
use nalgebra::DVector;

#[derive(Debug, Clone)]
pub struct QpSolution {
    pub vdot: DVector<f64>,
    pub rho: DVector<f64>,
    /// ½ xᵀHx + gᵀx of the full QP at the solution.
    pub objective: f64,
    pub status: SolverStatus,
    /// Interior-point iterations, summed over the re-solves.
    pub iterations: u32,
    /// Clarabel solves this tick (1 unless v̇ bounds had to be enforced).
    pub solves: u32,
    /// v̇ bounds held active in the final solve (reduced path).
    pub active_vdot_bounds: usize,
    /// Time inside clarabel's `solve` (s), summed.
    pub clarabel_time_s: f64,
    /// Whole solve call, including setup/elimination (s).
    pub total_time_s: f64,
    /// The reduced path failed and this is the full problem's solution.
    pub full_problem_fallback: bool,
}

impl QpSolution {
    pub fn zeros(nv: usize, nrho: usize) -> Self {
        Self {
            vdot: DVector::zeros(nv),
            rho: DVector::zeros(nrho),
            objective: f64::NAN,
            status: SolverStatus::Unsolved,
            iterations: 0,
            solves: 0,
            active_vdot_bounds: 0,
            clarabel_time_s: 0.0,
            total_time_s: 0.0,
            full_problem_fallback: false,
        }
    }

    /// Copies `other` into `self` without allocating when the sizes match.
    pub fn copy_from(&mut self, other: &QpSolution) {
        if self.vdot.len() == other.vdot.len() && self.rho.len() == other.rho.len() {
            self.vdot.copy_from(&other.vdot);
            self.rho.copy_from(&other.rho);
        } else {
            self.vdot = other.vdot.clone();
            self.rho = other.rho.clone();
        }
        self.objective = other.objective;
        self.status = other.status;
        self.iterations = other.iterations;
        self.solves = other.solves;
        self.active_vdot_bounds = other.active_vdot_bounds;
        self.clarabel_time_s = other.clarabel_time_s;
        self.total_time_s = other.total_time_s;
        self.full_problem_fallback = other.full_problem_fallback;
    }
}
