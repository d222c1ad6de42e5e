//! Every solve path on the recorded Atlas QP tick (shared/reference/wbc_qp_atlas_tick.json):
//! it must reach the reference optimum, respect the constraints, and agree with the others.

mod common;

use common::ReferenceQp;
use controller::wbc::{
    DenseSolve, QpSolution, QpSolverSettings, ReducedSolve, ReusedSolve, WbcError, WbcQp,
};
use nalgebra::DVector;

/// Distance to the reference solution. The objective is strongly convex with modulus
/// σ = λ_min(H) = 2e-5 (the ρ regularisation), so a point within Δf of the optimum lies
/// within √(2Δf/σ) of it. Both our solve and the reference (clarabel, tol 1e-10) stop at a
/// relative gap of ~1e-10 of f ≈ 0.39, Δf ≲ 4e-11 each, which bounds the distance by
/// 2·√(2·4e-11/2e-5) ≈ 4e-3. ρ is in N (up to 160), v̇ in rad/s² and m/s².
const X_TOL: f64 = 4e-3;
const OBJ_REL_TOL: f64 = 1e-6;

fn x_of(s: &QpSolution) -> DVector<f64> {
    DVector::from_iterator(
        s.vdot.len() + s.rho.len(),
        s.vdot.iter().chain(s.rho.iter()).copied(),
    )
}

fn check_against_reference(name: &str, r: &ReferenceQp, x: &DVector<f64>, objective: f64) {
    let f = r.objective(x);
    assert!(
        (f - objective).abs() <= 1e-9 * f.abs(),
        "{name}: reported objective {objective} differs from the dense evaluation {f}"
    );
    let rel = (f - r.objective_ref).abs() / r.objective_ref.abs();
    assert!(
        rel <= OBJ_REL_TOL,
        "{name}: objective {f} vs reference {} (rel {rel:e})",
        r.objective_ref
    );
    let dx = (x - &r.x_ref).amax();
    assert!(dx <= X_TOL, "{name}: |x - x_ref|_inf = {dx:e}");
    for i in 0..x.len() {
        assert!(
            x[i] >= r.lb[i] - 1e-8,
            "{name}: x[{i}] = {} below lb {}",
            x[i],
            r.lb[i]
        );
        assert!(
            x[i] <= r.ub[i] + 1e-8,
            "{name}: x[{i}] = {} above ub {}",
            x[i],
            r.ub[i]
        );
    }
    let residual = (&r.aeq * x - &r.beq).amax();
    assert!(residual <= 1e-6, "{name}: |Aeq x - beq|_inf = {residual:e}");
    eprintln!(
        "{name}: objective rel err {rel:.2e}, |dx|inf {dx:.2e}, |Aeq x - beq| {residual:.2e}"
    );
    let at_zero = x
        .rows(r.nv, x.len() - r.nv)
        .iter()
        .filter(|v| v.abs() < 1e-6)
        .count();
    assert_eq!(at_zero, r.n_rho_at_zero, "{name}: rho at their zero bound");
}

fn solve_all(qp: &WbcQp) -> Vec<(&'static str, QpSolution)> {
    let settings = QpSolverSettings::default();
    let mut dense = DenseSolve::new(settings.clone());
    let mut reused = ReusedSolve::new(settings.clone());
    let mut reduced = ReducedSolve::new(settings);
    vec![
        ("dense", dense.solve(qp).expect("dense solves").clone()),
        ("reused", reused.solve(qp).expect("reused solves").clone()),
        (
            "reduced",
            reduced.solve(qp).expect("reduced solves").clone(),
        ),
    ]
}

#[test]
fn structured_form_reproduces_the_dense_problem() {
    let r = ReferenceQp::load();
    let qp = r.structured();
    let n = qp.n();
    for i in 0..n {
        for j in 0..n {
            let d = (qp.hessian_entry(i, j) - r.h[(i, j)]).abs();
            assert!(
                d <= 1e-15 * r.h.amax().max(1.0) + 1e-18,
                "H[{i},{j}] off by {d:e}"
            );
        }
    }
    // Objective at the reference solution, via the structure and via the dense H.
    let (v, rho) = (
        r.x_ref.rows(0, r.nv).into_owned(),
        r.x_ref.rows(r.nv, n - r.nv).into_owned(),
    );
    let f = qp.objective(&v, &rho);
    assert!((f - r.objective(&r.x_ref)).abs() < 1e-12);
    assert!(
        (f - r.objective_ref).abs() / r.objective_ref < 1e-9,
        "x_ref objective {f}"
    );
}

#[test]
fn every_path_reaches_the_reference_optimum() {
    let r = ReferenceQp::load();
    let qp = r.structured();
    for (name, s) in solve_all(&qp) {
        check_against_reference(name, &r, &x_of(&s), s.objective);
        assert_eq!(
            s.active_vdot_bounds, 0,
            "{name}: no v̇ bound is active at the reference"
        );
    }
}

#[test]
fn paths_agree_with_each_other() {
    let r = ReferenceQp::load();
    let solutions = solve_all(&r.structured());
    for a in 0..solutions.len() {
        for b in a + 1..solutions.len() {
            let dx = (x_of(&solutions[a].1) - x_of(&solutions[b].1)).amax();
            assert!(
                dx <= X_TOL,
                "{} vs {}: {dx:e}",
                solutions[a].0,
                solutions[b].0
            );
            let df = (solutions[a].1.objective - solutions[b].1.objective).abs();
            assert!(
                df <= 1e-9,
                "{} vs {}: objective {df:e}",
                solutions[a].0,
                solutions[b].0
            );
        }
    }
}

#[test]
fn reused_solvers_take_updates_and_stay_at_the_optimum() {
    // Solve a perturbed tick first, then the reference through update_*: the updated
    // solver must land on the reference optimum, not on the first tick's.
    let r = ReferenceQp::load();
    let qp = r.structured();
    let mut first = qp.clone();
    first.g_vdot *= 1.5;
    first.eq_rhs[2] *= 1.05;
    let settings = QpSolverSettings::default();
    let mut reused = ReusedSolve::new(settings.clone());
    let mut reduced = ReducedSolve::new(settings);
    let f1 = reused.solve(&first).expect("first tick").objective;
    reduced.solve(&first).expect("first tick");
    let s = reused.solve(&qp).expect("updated tick").clone();
    assert!(
        (s.objective - f1).abs() > 1e-3,
        "the perturbation must matter"
    );
    check_against_reference("reused (updated)", &r, &x_of(&s), s.objective);
    let s = reduced.solve(&qp).expect("updated tick").clone();
    check_against_reference("reduced (updated)", &r, &x_of(&s), s.objective);
}

/// The reference QP with both bounds of the `k` joint coordinates of largest |v̇| at the
/// reference tightened to half of it, so the unconstrained elimination violates them.
fn with_largest_vdot_halved(r: &ReferenceQp, k: usize) -> WbcQp {
    let mut qp = r.structured();
    let mut order: Vec<usize> = (6..r.nv).collect();
    order.sort_by(|&a, &b| r.x_ref[b].abs().total_cmp(&r.x_ref[a].abs()));
    for &i in &order[..k] {
        let limit = 0.5 * r.x_ref[i].abs();
        qp.vdot_min[i] = -limit;
        qp.vdot_max[i] = limit;
    }
    qp
}

/// `s` reaches the dense path's objective within `OBJ_REL_TOL`.
fn assert_objective_matches(name: &str, s: &QpSolution, dense: &QpSolution) {
    let df = (s.objective - dense.objective).abs() / dense.objective.abs();
    assert!(
        df <= OBJ_REL_TOL,
        "{name}: objective {} vs dense {}",
        s.objective,
        dense.objective
    );
}

/// `s` keeps every v̇ within its bounds (to `tol`) and reaches the optimum of the dense
/// path, which has every bound as a constraint.
fn assert_at_the_bounded_optimum(
    name: &str,
    qp: &WbcQp,
    s: &QpSolution,
    dense: &QpSolution,
    tol: f64,
) {
    for i in 0..qp.nv() {
        assert!(
            s.vdot[i] >= qp.vdot_min[i] - tol && s.vdot[i] <= qp.vdot_max[i] + tol,
            "{name}: v̇[{i}] = {} outside [{}, {}]",
            s.vdot[i],
            qp.vdot_min[i],
            qp.vdot_max[i]
        );
    }
    assert_objective_matches(name, s, dense);
    let dx = (x_of(s) - x_of(dense)).amax();
    assert!(dx <= X_TOL, "{name} vs dense with active bounds: {dx:e}");
}

#[test]
fn an_active_vdot_bound_is_enforced_by_re_solving() {
    let r = ReferenceQp::load();
    let qp = with_largest_vdot_halved(&r, 3);
    let settings = QpSolverSettings::default();
    let dense = DenseSolve::new(settings.clone())
        .solve(&qp)
        .expect("dense")
        .clone();
    let mut reduced_solver = ReducedSolve::new(settings);
    let reduced = reduced_solver.solve(&qp).expect("reduced").clone();
    assert!(
        reduced.solves >= 2,
        "the bound had to be added by a re-solve"
    );
    assert!(reduced.active_vdot_bounds >= 1);
    assert_at_the_bounded_optimum("reduced", &qp, &reduced, &dense, 1e-9);
    assert!(
        dense.objective > r.objective_ref,
        "tightening must cost something"
    );
    // The next tick starts from the active set found here and needs a single solve.
    let again = reduced_solver.solve(&qp).expect("warm active set").clone();
    assert_eq!(again.solves, 1);
    assert!((again.objective - reduced.objective).abs() <= 1e-9);
}

#[test]
fn a_held_bound_that_stops_binding_is_released() {
    let r = ReferenceQp::load();
    let mut tight = r.structured();
    let i = (6..r.nv)
        .max_by(|&a, &b| r.x_ref[a].abs().total_cmp(&r.x_ref[b].abs()))
        .unwrap();
    tight.vdot_min[i] = -0.5 * r.x_ref[i].abs();
    tight.vdot_max[i] = 0.5 * r.x_ref[i].abs();
    let mut reduced = ReducedSolve::new(QpSolverSettings::default());
    assert!(reduced.solve(&tight).expect("tight").active_vdot_bounds >= 1);
    // Back to the original bounds: the held bound is now slack-side and must be let go.
    let s = reduced.solve(&r.structured()).expect("released").clone();
    assert_eq!(s.active_vdot_bounds, 0);
    check_against_reference("reduced (released)", &r, &x_of(&s), s.objective);
}

/// Past `max_release_rounds` every held bound that pushes the wrong way is released at
/// once, then bounds are only added: from a tight problem's active set the solve still
/// reaches the optimum within every bound, in fewer re-solves than one release at a time.
#[test]
fn after_its_release_rounds_the_active_set_lets_go_at_once_and_then_only_grows() {
    let r = ReferenceQp::load();
    let tight = with_largest_vdot_halved(&r, 3);
    let at_once = QpSolverSettings {
        max_release_rounds: 1,
        ..QpSolverSettings::default()
    };
    let mut solves = Vec::new();
    for settings in [at_once, QpSolverSettings::default()] {
        let mut reduced = ReducedSolve::new(settings);
        let held = reduced.solve(&tight).expect("tight").active_vdot_bounds;
        assert!(held >= 2, "{held} bounds held");
        // Back to the original bounds, starting from the tight problem's active set.
        let qp = r.structured();
        let s = reduced.solve(&qp).expect("never a failure").clone();
        assert_eq!(s.active_vdot_bounds, 0);
        for i in 0..r.nv {
            assert!(
                s.vdot[i] >= qp.vdot_min[i] - 1e-7 && s.vdot[i] <= qp.vdot_max[i] + 1e-7,
                "v̇[{i}] = {} outside its bounds",
                s.vdot[i]
            );
        }
        check_against_reference("reduced (released)", &r, &x_of(&s), s.objective);
        solves.push((held, s.solves));
    }
    let [(_, at_once), (held, one_by_one)] = solves[..] else {
        unreachable!()
    };
    assert_eq!(one_by_one as usize, held + 1, "one release per re-solve");
    assert!(at_once < one_by_one, "{at_once} re-solves at once");
}

/// A tick whose active set does not settle within its cap is solved as the full
/// problem, with every bound given to clarabel: the same optimum as the dense path, not
/// a failure (ten failed ticks in a row had meant safe damping in the middle of a swing).
#[test]
fn an_unsettled_active_set_is_solved_as_the_full_problem() {
    let r = ReferenceQp::load();
    let qp = with_largest_vdot_halved(&r, 3);
    let dense = DenseSolve::new(QpSolverSettings::default())
        .solve(&qp)
        .expect("dense")
        .clone();
    // One re-solve allowed: the three bounds cannot all join the active set.
    let capped = QpSolverSettings {
        max_active_set_rounds: 1,
        ..QpSolverSettings::default()
    };
    let mut reduced = ReducedSolve::new(capped);
    let s = reduced
        .solve(&qp)
        .expect("the full problem solves it")
        .clone();
    assert!(s.full_problem_fallback);
    assert_at_the_bounded_optimum("fallback", &qp, &s, &dense, 1e-7);
    // Without the tight bounds one solve settles, and the flag is down again.
    let s = reduced.solve(&r.structured()).expect("reference").clone();
    assert!(!s.full_problem_fallback);
    check_against_reference("reduced after a fallback", &r, &x_of(&s), s.objective);
}

#[test]
fn non_finite_input_fails_instead_of_returning_a_result() {
    let r = ReferenceQp::load();
    let good = r.structured();
    let mut bad_g = good.clone();
    bad_g.g_rho[3] = f64::NAN;
    let mut bad_h = good.clone();
    bad_h.h_vdot[(4, 4)] = f64::INFINITY;
    let mut bad_b = good.clone();
    bad_b.eq_rhs[0] = f64::NAN;
    let settings = QpSolverSettings::default();
    let mut dense = DenseSolve::new(settings.clone());
    let mut reused = ReusedSolve::new(settings.clone());
    let mut reduced = ReducedSolve::new(settings);
    for bad in [&bad_g, &bad_h, &bad_b] {
        assert!(matches!(dense.solve(bad), Err(WbcError::NonFiniteInput(_))));
        assert!(matches!(
            reused.solve(bad),
            Err(WbcError::NonFiniteInput(_))
        ));
        assert!(matches!(
            reduced.solve(bad),
            Err(WbcError::NonFiniteInput(_))
        ));
    }
    // And the solvers still work on the next good tick.
    let s = reduced.solve(&good).expect("recovers").clone();
    check_against_reference("reduced after failure", &r, &x_of(&s), s.objective);
    let s = reused.solve(&good).expect("recovers").clone();
    check_against_reference("reused after failure", &r, &x_of(&s), s.objective);
}

#[test]
fn an_infeasible_tick_is_reported_as_a_failure() {
    // ρ ≥ 0 with a vertical force that must pull (beq_z flipped) and v̇ bounds pinned to 0:
    // no solution exists, and no path may return one.
    let r = ReferenceQp::load();
    let mut qp = r.structured();
    qp.eq_rhs[2] = -qp.eq_rhs[2];
    qp.vdot_min.fill(0.0);
    qp.vdot_max.fill(0.0);
    let settings = QpSolverSettings::default();
    assert!(matches!(
        DenseSolve::new(settings.clone()).solve(&qp),
        Err(WbcError::SolverFailed { .. })
    ));
    assert!(matches!(
        ReusedSolve::new(settings.clone()).solve(&qp),
        Err(WbcError::SolverFailed { .. })
    ));
    assert!(ReducedSolve::new(settings).solve(&qp).is_err());
}

#[test]
fn a_binding_rho_max_is_enforced_by_the_reduced_path() {
    // Cap ρ at 120 N (the reference solution reaches 160 N): the reduced path first
    // solves without the cap, sees it exceeded, and re-solves with it.
    let r = ReferenceQp::load();
    let mut qp = r.structured();
    qp.rho_max.fill(120.0);
    let settings = QpSolverSettings::default();
    let dense = DenseSolve::new(settings.clone())
        .solve(&qp)
        .expect("dense")
        .clone();
    let mut reduced_solver = ReducedSolve::new(settings);
    let reduced = reduced_solver.solve(&qp).expect("reduced").clone();
    assert!(reduced.solves >= 2, "the cap needed a re-solve");
    assert!(reduced.rho.iter().all(|&p| p <= 120.0 + 1e-7));
    assert!(reduced.rho.amax() > 119.9, "the cap binds");
    assert_objective_matches("reduced (rho_max)", &reduced, &dense);
    assert!((x_of(&reduced) - x_of(&dense)).amax() <= X_TOL);
    // Back to the reference: the rows stay, the optimum is the reference one.
    let s = reduced_solver
        .solve(&r.structured())
        .expect("reference")
        .clone();
    check_against_reference("reduced (rho_max rows kept)", &r, &x_of(&s), s.objective);
}

/// G ρ ≤ h rows (the ankle torque limits use them): a row that cuts the reference
/// optimum, the first foot's total basis magnitude held to 70 % of its reference value,
/// binds in every path, the paths agree with each other, and the optimum costs more.
#[test]
fn a_rho_inequality_that_cuts_the_optimum_binds_in_every_path() {
    let r = ReferenceQp::load();
    let mut qp = r.structured().with_rho_inequalities(2);
    let rho_ref = r.x_ref.rows(r.nv, qp.nrho()).into_owned();
    let foot = controller::wbc::RHO_PER_FOOT;
    let total: f64 = rho_ref.rows(0, foot).sum();
    assert!(
        total > 100.0,
        "the first foot carries {total} N of basis magnitude"
    );
    qp.ineq_rho.row_mut(0).columns_mut(0, foot).fill(1.0);
    qp.ineq_rhs[0] = 0.7 * total;
    let solutions = solve_all(&qp);
    for (name, s) in &solutions {
        let g_rho = (&qp.ineq_rho * &s.rho)[0];
        assert!(
            (g_rho - qp.ineq_rhs[0]).abs() <= 1e-6 * total,
            "{name}: G ρ = {g_rho} against h = {}",
            qp.ineq_rhs[0]
        );
        assert!(
            s.objective > r.objective_ref,
            "{name}: the cut must cost something"
        );
        let residual = (&r.aeq * x_of(s) - &r.beq).amax();
        assert!(residual <= 1e-6, "{name}: |Aeq x - beq|_inf = {residual:e}");
    }
    for w in solutions.windows(2) {
        let dx = (x_of(&w[0].1) - x_of(&w[1].1)).amax();
        assert!(dx <= X_TOL, "{} vs {}: {dx:e}", w[0].0, w[1].0);
        let df = (w[0].1.objective - w[1].1.objective).abs() / w[0].1.objective.abs();
        assert!(
            df <= OBJ_REL_TOL,
            "{} vs {}: objective {df:e}",
            w[0].0,
            w[1].0
        );
    }
    // A G of the wrong width is refused before any solver runs.
    let mut bad = qp.clone();
    bad.ineq_rho = nalgebra::DMatrix::zeros(2, 3);
    assert!(matches!(
        ReducedSolve::new(QpSolverSettings::default()).solve(&bad),
        Err(WbcError::Dimension { .. })
    ));
}
