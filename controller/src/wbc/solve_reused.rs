//! Solve path (b): the full [v̇; ρ] QP with one clarabel solver set up once and reused
//! through `update_P/q/A/b` every tick, with iterative refinement and equilibration off
//! (and presolve and zero dropping off, which updates require). The sparsity pattern is
//! fixed by the problem shape; a shape change rebuilds the solver.

use std::time::Instant;

use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver};

use super::error::WbcError;
use super::full_problem::{FullProblem, FullShape};
use super::qp::WbcQp;
use super::settings::QpSolverSettings;
use super::solution::QpSolution;
use super::solve_common::accept_solution;

pub struct ReusedSolve {
    settings: QpSolverSettings,
    problem: Option<FullProblem>,
    solver: Option<DefaultSolver<f64>>,
    solution: QpSolution,
}

pub(crate) fn fast_settings(max_iter: u32) -> DefaultSettings<f64> {
    DefaultSettings::<f64> {
        verbose: false,
        max_iter,
        equilibrate_enable: false,
        iterative_refinement_enable: false,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        ..DefaultSettings::default()
    }
}

impl ReusedSolve {
    pub fn new(settings: QpSolverSettings) -> Self {
        Self {
            settings,
            problem: None,
            solver: None,
            solution: QpSolution::zeros(0, 0),
        }
    }

    pub fn solve(&mut self, qp: &WbcQp) -> Result<&QpSolution, WbcError> {
        let start = Instant::now();
        qp.validate()?;
        let shape = FullShape::of(qp);
        let rebuild =
            self.problem.as_ref().is_none_or(|p| p.shape != shape) || self.solver.is_none();
        if rebuild {
            self.solver = None;
            self.problem = Some(FullProblem::new(shape));
            self.solution = QpSolution::zeros(shape.nv, shape.nrho);
        }
        let problem = self.problem.as_mut().expect("set above");
        problem.fill(qp);
        if rebuild {
            let p = problem.p_pattern.to_csc(&problem.p_val);
            let a = problem.a_pattern.to_csc(&problem.a_val);
            let solver = DefaultSolver::new(
                &p,
                &problem.q,
                &a,
                &problem.b,
                &problem.cones,
                fast_settings(self.settings.max_iter),
            )
            .map_err(|e| WbcError::Setup(e.to_string()))?;
            self.solver = Some(solver);
        }
        let solver = self.solver.as_mut().expect("set above");
        if !rebuild {
            let update = |e: clarabel::solver::DataUpdateError| WbcError::Update(e.to_string());
            solver.update_P(&problem.p_val).map_err(update)?;
            solver.update_q(&problem.q).map_err(update)?;
            solver.update_A(&problem.a_val).map_err(update)?;
            solver.update_b(&problem.b).map_err(update)?;
        }
        let t_solve = Instant::now();
        solver.solve();
        let clarabel_time_s = t_solve.elapsed().as_secs_f64();
        let s = &solver.solution;
        accept_solution(
            s.status,
            s.iterations,
            &s.x,
            self.settings.accept_almost_solved,
        )?;
        let (nv, nrho) = (shape.nv, shape.nrho);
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
        Ok(&self.solution)
    }
}
