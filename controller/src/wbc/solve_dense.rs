//! Solve path (a): the full [v̇; ρ] QP as given (P = H's upper triangle without its
//! structurally zero v̇–ρ block) with clarabel's default settings, set up from scratch
//! every call. The simple baseline the faster paths are
//! checked and timed against; it allocates on every call.

use std::time::Instant;

use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus};

use super::error::WbcError;
use super::full_problem::{FullProblem, FullShape};
use super::qp::WbcQp;
use super::settings::QpSolverSettings;
use super::solution::QpSolution;
use super::solve_common::accept_solution;

pub struct DenseSolve {
    settings: QpSolverSettings,
    solution: QpSolution,
}

impl DenseSolve {
    pub fn new(settings: QpSolverSettings) -> Self {
        Self {
            settings,
            solution: QpSolution::zeros(0, 0),
        }
    }

    pub fn solve(&mut self, qp: &WbcQp) -> Result<&QpSolution, WbcError> {
        let start = Instant::now();
        qp.validate()?;
        let mut problem = FullProblem::new(FullShape::of(qp));
        problem.fill(qp);
        let p = problem.p_pattern.to_csc(&problem.p_val);
        let a = problem.a_pattern.to_csc(&problem.a_val);
        let settings = DefaultSettings::<f64> {
            verbose: false,
            ..DefaultSettings::default()
        };
        let mut solver =
            DefaultSolver::new(&p, &problem.q, &a, &problem.b, &problem.cones, settings)
                .map_err(|e| WbcError::Setup(e.to_string()))?;
        let t_solve = Instant::now();
        solver.solve();
        let clarabel_time_s = t_solve.elapsed().as_secs_f64();
        let s = &solver.solution;
        let (nv, nrho) = (qp.nv(), qp.nrho());
        if self.solution.vdot.len() != nv || self.solution.rho.len() != nrho {
            self.solution = QpSolution::zeros(nv, nrho);
        }
        accept_solution(
            s.status,
            s.iterations,
            &s.x,
            self.settings.accept_almost_solved,
        )?;
        let out = &mut self.solution;
        out.vdot.as_mut_slice().copy_from_slice(&s.x[..nv]);
        out.rho.as_mut_slice().copy_from_slice(&s.x[nv..nv + nrho]);
        out.objective = qp.objective(&out.vdot, &out.rho);
        out.status = s.status;
        out.iterations = s.iterations;
        out.solves = 1;
        out.active_vdot_bounds = 0;
        out.clarabel_time_s = clarabel_time_s;
        out.total_time_s = start.elapsed().as_secs_f64();
        debug_assert!(matches!(
            out.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ));
        Ok(&self.solution)
    }
}
