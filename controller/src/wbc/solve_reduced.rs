//! Solve path (c): v̇ eliminated through its positive-definite Hessian block, so clarabel
//! solves only the contact-force problem, then the v̇ bounds are enforced by an active set.
//!
//! With the v̇ bounds in the active set K held at their values c_K (masked out of H_v
//! and E_v, so every dimension stays fixed), the v̇ that minimises the cost for given ρ is
//!   v̇ = H⁻¹(E_vᵀλ − g),   S λ = e − E_ρ ρ + E_v H⁻¹ g,   S = E_v H⁻¹ E_vᵀ,
//! and its cost is ½λᵀSλ + const. With H = L Lᵀ, S = L_S L_Sᵀ and y = L_Sᵀ λ this is
//! ½|y|², y tied to ρ by the equality E_ρ ρ + L_S y = e + E_v H⁻¹ g, and
//! v̇ = v̇₀ + M y. The CoP low-rank terms are lifted the same way (z = Uρ, cost ½|z|²), so
//! clarabel sees variables [ρ; y; z] with a diagonal P and a fixed sparsity pattern.
//!
//! After each solve the recovered v̇ is checked against its bounds: violated ones join K
//! and the problem is re-solved; a held bound whose multiplier has the wrong sign is
//! released. The loop ends when v̇ is within all bounds and every held bound pushes the
//! right way, which are the KKT conditions of the full QP, bounds included. After
//! `max_release_rounds` re-solves every wrong-signed bound is released at once and then
//! bounds are only added, which settles most sets that releasing one at a time would
//! cycle through; one still unsettled is solved again as the full problem (path (b),
//! the bounds as clarabel inequalities), as is any other failure of this path. K carries
//! over to the next tick as a warm start. An optional ρ ≤ ρ_max is handled the same
//! lazily: its rows join the problem the first time a solution exceeds it. General rows
//! G ρ ≤ h (the ankle torque limits) involve ρ alone, so clarabel takes them as they are.

use std::time::Instant;

use clarabel::solver::{DefaultSolver, IPSolver, SupportedConeT};
use nalgebra::{DMatrix, DVector};

use super::csc_pattern::CscPattern;
use super::dense_cholesky::{
    cholesky_in_place, solve_lower_in_place, solve_lower_transpose_in_place,
};
use super::error::WbcError;
use super::qp::WbcQp;
use super::settings::QpSolverSettings;
use super::solution::QpSolution;
use super::solve_common::accept_solution;
use super::solve_reused::{fast_settings, ReusedSolve};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Held {
    Free,
    AtMin,
    AtMax,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct ReducedShape {
    nv: usize,
    nrho: usize,
    n_eq: usize,
    n_lowrank: usize,
    /// ρ ≤ ρ_max rows are in the problem.
    has_rho_max: bool,
    /// Rows of G ρ ≤ h, after the ρ bounds.
    n_ineq: usize,
}

impl ReducedShape {
    fn of(qp: &WbcQp, rho_max_rows: bool) -> Self {
        Self {
            nv: qp.nv(),
            nrho: qp.nrho(),
            n_eq: qp.n_eq(),
            n_lowrank: qp.n_lowrank(),
            has_rho_max: qp.has_rho_max() && rho_max_rows,
            n_ineq: qp.n_ineq(),
        }
    }
    /// Variables [ρ; y; z].
    fn nx(&self) -> usize {
        self.nrho + self.n_eq + self.n_lowrank
    }
    /// Rows before G ρ ≤ h.
    fn m_bounds(&self) -> usize {
        self.n_eq + self.n_lowrank + self.nrho * if self.has_rho_max { 2 } else { 1 }
    }
    fn m(&self) -> usize {
        self.m_bounds() + self.n_ineq
    }
}

/// Preallocated per-shape data of the reduced path.
struct Workspace {
    shape: ReducedShape,
    /// H_v with K masked, then its Cholesky factor.
    h_chol: DMatrix<f64>,
    g: DVector<f64>,
    eq_v: DMatrix<f64>,
    eq_rhs: DVector<f64>,
    /// Y = L⁻¹ E_vᵀ (nv × n_eq).
    y_mat: DMatrix<f64>,
    /// S, then L_S.
    s_chol: DMatrix<f64>,
    /// L⁻¹ g.
    w: DVector<f64>,
    vdot0: DVector<f64>,
    /// M = L⁻ᵀ Y L_S⁻ᵀ (nv × n_eq).
    m: DMatrix<f64>,
    tmp_eq: Vec<f64>,
    lambda: Vec<f64>,
    held: Vec<Held>,
    p_pattern: CscPattern,
    a_pattern: CscPattern,
    p_val: Vec<f64>,
    a_val: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

impl Workspace {
    fn new(shape: ReducedShape) -> Self {
        let ReducedShape {
            nv,
            nrho,
            n_eq,
            n_lowrank,
            ..
        } = shape;
        let nx = shape.nx();
        let p_pattern = CscPattern::from_fn(nx, nx, |r, c| r == c);
        let a_pattern = CscPattern::from_fn(shape.m(), nx, |r, c| {
            let is_rho = c < nrho;
            let is_y = (nrho..nrho + n_eq).contains(&c);
            if r < n_eq {
                // E_ρ ρ + L_S y: L_S lower triangular.
                is_rho || (is_y && c - nrho <= r)
            } else if r < n_eq + n_lowrank {
                // U ρ − z = 0.
                is_rho || c == nrho + n_eq + (r - n_eq)
            } else if r < shape.m_bounds() {
                let k = r - n_eq - n_lowrank;
                c == k % nrho
            } else {
                // G ρ ≤ h, dense over ρ.
                is_rho
            }
        });
        let mut cones = vec![SupportedConeT::ZeroConeT(n_eq + n_lowrank)];
        cones.push(SupportedConeT::NonnegativeConeT(
            shape.m() - n_eq - n_lowrank,
        ));
        Self {
            shape,
            h_chol: DMatrix::zeros(nv, nv),
            g: DVector::zeros(nv),
            eq_v: DMatrix::zeros(n_eq, nv),
            eq_rhs: DVector::zeros(n_eq),
            y_mat: DMatrix::zeros(nv, n_eq),
            s_chol: DMatrix::zeros(n_eq, n_eq),
            w: DVector::zeros(nv),
            vdot0: DVector::zeros(nv),
            m: DMatrix::zeros(nv, n_eq),
            tmp_eq: vec![0.0; n_eq],
            lambda: vec![0.0; n_eq],
            held: vec![Held::Free; nv],
            p_val: vec![0.0; p_pattern.nnz()],
            a_val: vec![0.0; a_pattern.nnz()],
            q: vec![0.0; nx],
            b: vec![0.0; shape.m()],
            p_pattern,
            a_pattern,
            cones,
        }
    }

    fn held_value(&self, qp: &WbcQp, i: usize) -> Option<f64> {
        match self.held[i] {
            Held::Free => None,
            Held::AtMin => Some(qp.vdot_min[i]),
            Held::AtMax => Some(qp.vdot_max[i]),
        }
    }

    /// Eliminates v̇ for the current active set and writes the clarabel data.
    fn eliminate(&mut self, qp: &WbcQp) -> Result<(), WbcError> {
        let ReducedShape {
            nv,
            nrho,
            n_eq,
            n_lowrank,
            has_rho_max,
            ..
        } = self.shape;
        let m_bounds = self.shape.m_bounds();
        // Mask the held coordinates: v̇_i = c_i decoupled, E_v column i moved to the rhs.
        self.h_chol.copy_from(&qp.h_vdot);
        self.g.copy_from(&qp.g_vdot);
        self.eq_v.copy_from(&qp.eq_vdot);
        self.eq_rhs.copy_from(&qp.eq_rhs);
        for i in 0..nv {
            let Some(c_i) = self.held_value(qp, i) else {
                continue;
            };
            for r in 0..nv {
                self.g[r] += qp.h_vdot[(r, i)] * c_i;
            }
            for r in 0..n_eq {
                self.eq_rhs[r] -= qp.eq_vdot[(r, i)] * c_i;
                self.eq_v[(r, i)] = 0.0;
            }
        }
        for i in 0..nv {
            let Some(c_i) = self.held_value(qp, i) else {
                continue;
            };
            let h_ii = qp.h_vdot[(i, i)];
            for r in 0..nv {
                self.h_chol[(r, i)] = 0.0;
                self.h_chol[(i, r)] = 0.0;
            }
            self.h_chol[(i, i)] = h_ii;
            self.g[i] = -h_ii * c_i;
        }
        cholesky_in_place(&mut self.h_chol)
            .map_err(|(pivot, value)| WbcError::NotPositiveDefinite { pivot, value })?;
        // Y = L⁻¹ E_vᵀ, w = L⁻¹ g.
        for r in 0..n_eq {
            let mut col = self.y_mat.column_mut(r);
            for c in 0..nv {
                col[c] = self.eq_v[(r, c)];
            }
            solve_lower_in_place(&self.h_chol, col.as_mut_slice());
        }
        self.w.copy_from(&self.g);
        solve_lower_in_place(&self.h_chol, self.w.as_mut_slice());
        // S = YᵀY, factor.
        for c in 0..n_eq {
            for r in c..n_eq {
                self.s_chol[(r, c)] = self.y_mat.column(r).dot(&self.y_mat.column(c));
            }
        }
        cholesky_in_place(&mut self.s_chol)
            .map_err(|_| WbcError::InvalidInput("centroidal equality rows are rank deficient"))?;
        // M = L⁻ᵀ Y L_S⁻ᵀ, row by row for Y L_S⁻ᵀ then column by column for L⁻ᵀ.
        for i in 0..nv {
            for r in 0..n_eq {
                self.tmp_eq[r] = self.y_mat[(i, r)];
            }
            solve_lower_in_place(&self.s_chol, &mut self.tmp_eq);
            for r in 0..n_eq {
                self.m[(i, r)] = self.tmp_eq[r];
            }
        }
        for r in 0..n_eq {
            solve_lower_transpose_in_place(&self.h_chol, self.m.column_mut(r).as_mut_slice());
        }
        self.vdot0.copy_from(&self.w);
        solve_lower_transpose_in_place(&self.h_chol, self.vdot0.as_mut_slice());
        self.vdot0.neg_mut();

        // Clarabel data over [ρ; y; z].
        let (s_chol, u) = (&self.s_chol, &qp.h_rho_lowrank);
        self.p_pattern.fill(&mut self.p_val, |r, _| {
            if r < nrho {
                qp.h_rho_diag[r]
            } else {
                1.0
            }
        });
        self.a_pattern.fill(&mut self.a_val, |r, c| {
            if r < n_eq {
                if c < nrho {
                    qp.eq_rho[(r, c)]
                } else {
                    s_chol[(r, c - nrho)]
                }
            } else if r < n_eq + n_lowrank {
                if c < nrho {
                    u[(r - n_eq, c)]
                } else {
                    -1.0
                }
            } else if r < n_eq + n_lowrank + nrho {
                -1.0
            } else if r < m_bounds {
                1.0
            } else {
                qp.ineq_rho[(r - m_bounds, c)]
            }
        });
        self.q.fill(0.0);
        self.q[..nrho].copy_from_slice(qp.g_rho.as_slice());
        for r in 0..n_eq {
            self.b[r] = self.eq_rhs[r] + self.y_mat.column(r).dot(&self.w);
        }
        let lo = n_eq + n_lowrank;
        self.b[n_eq..lo].fill(0.0);
        for j in 0..nrho {
            self.b[lo + j] = -qp.rho_min[j];
            if has_rho_max {
                self.b[lo + nrho + j] = qp.rho_max[j];
            }
        }
        self.b[m_bounds..].copy_from_slice(qp.ineq_rhs.as_slice());
        Ok(())
    }
}

pub struct ReducedSolve {
    settings: QpSolverSettings,
    /// Built once: `DefaultSettings` owns strings, so building it per tick would allocate.
    clarabel_settings: clarabel::solver::DefaultSettings<f64>,
    work: Option<Workspace>,
    solver: Option<DefaultSolver<f64>>,
    solution: QpSolution,
    /// ρ_max is rarely reached, so its rows are left out until a solution exceeds it;
    /// from then on this solver keeps them.
    rho_max_rows: bool,
    /// The full problem, for the ticks this path cannot solve.
    full_problem: ReusedSolve,
}

impl ReducedSolve {
    pub fn new(settings: QpSolverSettings) -> Self {
        let mut clarabel_settings = fast_settings(settings.max_iter);
        clarabel_settings.tol_gap_rel = settings.reduced_tol_gap_rel;
        clarabel_settings.tol_gap_abs = settings.reduced_tol_gap_abs;
        clarabel_settings.equilibrate_enable = settings.reduced_equilibrate;
        Self {
            clarabel_settings,
            full_problem: ReusedSolve::new(settings.clone()),
            settings,
            work: None,
            solver: None,
            solution: QpSolution::zeros(0, 0),
            rho_max_rows: false,
        }
    }

    pub fn solve(&mut self, qp: &WbcQp) -> Result<&QpSolution, WbcError> {
        let start = Instant::now();
        qp.validate()?;
        let shape = ReducedShape::of(qp, self.rho_max_rows);
        if self.work.as_ref().is_none_or(|w| w.shape != shape) {
            self.work = Some(Workspace::new(shape));
            self.solver = None;
            self.solution = QpSolution::zeros(shape.nv, shape.nrho);
        }
        let out = &mut self.solution;
        out.iterations = 0;
        out.solves = 0;
        out.clarabel_time_s = 0.0;
        out.full_problem_fallback = false;
        let mut result = self.solve_active_set(qp, start);
        if matches!(result, Ok(false)) {
            // A ρ exceeded ρ_max: rebuild with its rows (keeping the v̇ active set).
            self.rho_max_rows = true;
            let held = self.work.as_ref().map(|w| w.held.clone());
            let mut work = Workspace::new(ReducedShape::of(qp, true));
            if let Some(held) = held {
                work.held.copy_from_slice(&held);
            }
            self.work = Some(work);
            self.solver = None;
            result = self.solve_active_set(qp, start);
        }
        let result = result.and_then(|complete| {
            if complete {
                Ok(())
            } else {
                Err(WbcError::InvalidInput(
                    "rho_max still exceeded with its rows in",
                ))
            }
        });
        if let Err(reduced_error) = result {
            // Start the next tick from a clean active set and a fresh solver.
            if let Some(w) = self.work.as_mut() {
                w.held.fill(Held::Free);
            }
            self.solver = None;
            // The same QP with every bound given to clarabel: an unsettled active set
            // had failed ten ticks in a row mid-swing, which meant safe damping and a fall.
            let full =
                self.full_problem
                    .solve(qp)
                    .map_err(|full_error| WbcError::BothPathsFailed {
                        reduced: reduced_error.to_string(),
                        full: full_error.to_string(),
                    })?;
            self.solution.copy_from(full);
            self.solution.full_problem_fallback = true;
            self.solution.total_time_s = start.elapsed().as_secs_f64();
        }
        Ok(&self.solution)
    }

    /// Ok(false) when a ρ exceeds ρ_max while its rows are left out.
    fn solve_active_set(&mut self, qp: &WbcQp, start: Instant) -> Result<bool, WbcError> {
        let work = self.work.as_mut().expect("set by solve");
        let shape = work.shape;
        let (nv, nrho, n_eq) = (shape.nv, shape.nrho, shape.n_eq);
        // A held bound whose value changed since last tick stays held at the new value.
        let out = &mut self.solution;
        let tol = self.settings.vdot_bound_tolerance;
        let g_scale = 1e-9 * qp.g_vdot.amax().max(1.0);
        let mut growth_only = false;
        loop {
            if out.solves >= self.settings.max_active_set_rounds {
                return Err(WbcError::ActiveSetLimit(out.solves));
            }
            work.eliminate(qp)?;
            match self.solver.as_mut() {
                None => {
                    let p = work.p_pattern.to_csc(&work.p_val);
                    let a = work.a_pattern.to_csc(&work.a_val);
                    let solver = DefaultSolver::new(
                        &p,
                        &work.q,
                        &a,
                        &work.b,
                        &work.cones,
                        self.clarabel_settings.clone(),
                    )
                    .map_err(|e| WbcError::Setup(e.to_string()))?;
                    self.solver = Some(solver);
                }
                Some(solver) => {
                    let update =
                        |e: clarabel::solver::DataUpdateError| WbcError::Update(e.to_string());
                    solver.update_P(&work.p_val).map_err(update)?;
                    solver.update_q(&work.q).map_err(update)?;
                    solver.update_A(&work.a_val).map_err(update)?;
                    solver.update_b(&work.b).map_err(update)?;
                }
            }
            let solver = self.solver.as_mut().expect("set above");
            let t_solve = Instant::now();
            solver.solve();
            out.clarabel_time_s += t_solve.elapsed().as_secs_f64();
            let s = &solver.solution;
            out.solves += 1;
            out.iterations += s.iterations;
            out.status = s.status;
            accept_solution(
                s.status,
                s.iterations,
                &s.x,
                self.settings.accept_almost_solved,
            )?;

            // Recover ρ and v̇ = v̇₀ + M y.
            let y = &s.x[nrho..nrho + n_eq];
            out.rho.as_mut_slice().copy_from_slice(&s.x[..nrho]);
            for i in 0..nv {
                let mut v = work.vdot0[i];
                for (r, y_r) in y.iter().enumerate() {
                    v += work.m[(i, r)] * y_r;
                }
                out.vdot[i] = work.held_value(qp, i).unwrap_or(v);
            }
            if out.vdot.iter().any(|v| !v.is_finite()) {
                return Err(WbcError::NonFiniteSolution);
            }

            if qp.has_rho_max() && !shape.has_rho_max {
                let exceeded = (0..nrho)
                    .any(|j| out.rho[j] > qp.rho_max[j] + 1e-7 * qp.rho_max[j].abs().max(1.0));
                if exceeded {
                    return Ok(false);
                }
            }

            // Add every violated bound.
            let mut added = false;
            for i in 0..nv {
                if work.held[i] != Held::Free {
                    continue;
                }
                if out.vdot[i] < qp.vdot_min[i] - tol {
                    work.held[i] = Held::AtMin;
                    added = true;
                } else if out.vdot[i] > qp.vdot_max[i] + tol {
                    work.held[i] = Held::AtMax;
                    added = true;
                }
            }
            if added {
                continue;
            }
            if growth_only {
                // Still a bound pushing the wrong way: the set did not settle, and a
                // command from it had preceded falls on `lines`; the full problem
                // solves this tick instead.
                if most_wrong_multiplier(work, qp, y, &out.vdot, g_scale, false).is_some() {
                    return Err(WbcError::ActiveSetLimit(out.solves));
                }
                break;
            }
            // Late in the tick every wrong-signed bound goes at once, and from then on
            // bounds are only added: releasing one at a time had cycled.
            let late = out.solves >= self.settings.max_release_rounds;
            match most_wrong_multiplier(work, qp, y, &out.vdot, g_scale, late) {
                None => break,
                Some(_) if late => growth_only = true,
                Some(i) => work.held[i] = Held::Free,
            }
        }
        out.active_vdot_bounds = work.held.iter().filter(|h| **h != Held::Free).count();
        out.objective = qp.objective(&out.vdot, &out.rho);
        out.total_time_s = start.elapsed().as_secs_f64();
        Ok(true)
    }
}

/// The held bound whose multiplier has the most wrong sign, if any beyond `g_scale`;
/// with `free_all` every such bound is let go. λ = L_S⁻ᵀ y; the multiplier of a held
/// v̇_i is (H v̇ + g − E_vᵀ λ)_i.
fn most_wrong_multiplier(
    work: &mut Workspace,
    qp: &WbcQp,
    y: &[f64],
    vdot: &DVector<f64>,
    g_scale: f64,
    free_all: bool,
) -> Option<usize> {
    let (nv, n_eq) = (work.shape.nv, work.shape.n_eq);
    work.lambda.copy_from_slice(y);
    solve_lower_transpose_in_place(&work.s_chol, &mut work.lambda);
    let mut most: Option<(usize, f64)> = None;
    for i in 0..nv {
        let sign = match work.held[i] {
            Held::Free => continue,
            Held::AtMin => 1.0,
            Held::AtMax => -1.0,
        };
        let mut r_i = qp.g_vdot[i];
        for c in 0..nv {
            r_i += qp.h_vdot[(i, c)] * vdot[c];
        }
        for r in 0..n_eq {
            r_i -= qp.eq_vdot[(r, i)] * work.lambda[r];
        }
        let wrong = -sign * r_i;
        if wrong > g_scale {
            if free_all {
                work.held[i] = Held::Free;
            }
            if most.is_none_or(|(_, w)| wrong > w) {
                most = Some((i, wrong));
            }
        }
    }
    most.map(|(i, _)| i)
}
