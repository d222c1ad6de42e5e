//! The momentum-based whole-body QP (paper §II; DESIGN §4), solved with clarabel.
//!
//! Shape: `WbcSettings` (weights, limits, solver options; serde, IHMC defaults) →
//! `WholeBodyQp::new` (all workspaces allocated once) → per tick fill a `WbcInput`
//! (centroidal matrix and Ȧv, motion tasks as J/p/weights, posture, feet with their
//! contact points, desired CoP and previous F_z, ḣ_d, gravity and external wrenches,
//! q and q̇) → one `WholeBodyQp::solve` returning v̇, ρ, each foot's wrench and CoP,
//! status and timing, or a `WbcError` (a failed or non-finite solve is never a result).
//! `formulation` builds the structured `WbcQp`; `solve_dense`, `solve_reused` and
//! `solve_reduced` are the three solve paths (any `WbcQp`, e.g. a recorded tick, can be
//! solved by them directly); `inverse_dynamics` turns the result into joint torques.
//!
//! Measured on the recorded Atlas tick (benches/wbc_qp.rs, 2 shared cores under load,
//! interleaved with the Python baselines): reduced path median 176 µs, quadprog (cold)
//! 214 µs, proxsuite (warm) 79 µs, reused 806 µs, dense 1477 µs.

pub mod contact_basis;
mod csc_pattern;
pub mod dense_cholesky;
pub mod error;
pub mod formulation;
mod full_problem;
pub mod inverse_dynamics;
pub mod qp;
pub mod settings;
pub mod solution;
mod solve_common;
pub mod solve_dense;
pub mod solve_reduced;
pub mod solve_reused;
pub mod vdot_bounds;

pub use error::WbcError;
pub use formulation::{
    AnkleTorqueLimit, FootContact, FootWrench, JointLimits, MomentumWeight, MotionTask, TaskKind,
    WbcInput, WbcSolution, WholeBodyQp, FOOT_COUNT, MAX_POINTS_PER_FOOT, RHO_PER_FOOT,
    RHO_PER_POINT,
};
pub use inverse_dynamics::inverse_dynamics;
pub use qp::WbcQp;
pub use settings::{QpSolverSettings, SolvePath, WbcSettings};
pub use solution::QpSolution;
pub use solve_dense::DenseSolve;
pub use solve_reduced::ReducedSolve;
pub use solve_reused::ReusedSolve;

/// One of the three solve paths, chosen by `QpSolverSettings::path`.
#[allow(clippy::large_enum_variant)] // one per controller, never moved per tick
pub enum QpSolver {
    Dense(DenseSolve),
    Reused(ReusedSolve),
    Reduced(ReducedSolve),
}

impl QpSolver {
    pub fn new(settings: &QpSolverSettings) -> Self {
        match settings.path {
            SolvePath::Dense => Self::Dense(DenseSolve::new(settings.clone())),
            SolvePath::Reused => Self::Reused(ReusedSolve::new(settings.clone())),
            SolvePath::Reduced => Self::Reduced(ReducedSolve::new(settings.clone())),
        }
    }

    pub fn solve(&mut self, qp: &WbcQp) -> Result<&QpSolution, WbcError> {
        match self {
            Self::Dense(s) => s.solve(qp),
            Self::Reused(s) => s.solve(qp),
            Self::Reduced(s) => s.solve(qp),
        }
    }
}
