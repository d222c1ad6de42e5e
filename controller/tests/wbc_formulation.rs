//! Physical invariants of the QP formulation, on real Atlas matrices (Pinocchio samples in
//! shared/reference/pinocchio_atlas_vectors.json): momentum balance, CoP tracking (full
//! and line footholds), contact changes, joint-limit bounds, and consistency of the QP's
//! centroidal equality with the full rigid-body dynamics through inverse dynamics.

mod common;

use common::{atlas_limits, atlas_samples, input_from, wide_limits, G, NV, SOLE_Z};
use controller::wbc::inverse_dynamics::ContactForce;
use controller::wbc::{
    inverse_dynamics, MomentumWeight, MotionTask, SolvePath, TaskKind, WbcError, WbcInput,
    WbcSettings, WholeBodyQp,
};
use nalgebra::{DMatrix, DVector, Vector2, Vector3};

const PATHS: [SolvePath; 3] = [SolvePath::Dense, SolvePath::Reused, SolvePath::Reduced];

fn settings(path: SolvePath) -> WbcSettings {
    let mut s = WbcSettings::default();
    s.solver.path = path;
    s
}

fn total_force(sol: &controller::wbc::WbcSolution) -> Vector3<f64> {
    sol.feet.iter().map(|f| f.force_world).sum()
}

#[test]
fn with_only_the_momentum_task_contact_forces_balance_gravity_and_hdot() {
    let sample = &atlas_samples()[0];
    let hdot = Vector3::new(25.0, -15.0, 40.0);
    let input = input_from(sample, hdot);
    // Σf = ḣ_d − m g, exactly when the momentum objective is the only cost; with the
    // default weights the ρ regularisation (1e-5/N² against the z momentum weight
    // 0.01/N²) and the v̇ regularisation trade off ~5e-5 of it.
    let expected = hdot - Vector3::new(0.0, 0.0, -sample.total_mass * G);
    let mut exact = settings(SolvePath::Reduced);
    exact.vdot_weight = 1e-9;
    exact.vdot_rate_weight = 0.0;
    exact.rho_weight = 1e-10;
    let cases = PATHS
        .map(|p| (settings(p), 1e-4))
        .into_iter()
        .chain([(exact, 1e-6)]);
    for (settings, rel_tol) in cases {
        let path = settings.solver.path;
        let mut wbc = WholeBodyQp::new(settings, wide_limits(), NV).unwrap();
        let sol = wbc.solve(&input).unwrap();
        let err = (total_force(sol) - expected).amax();
        assert!(
            err < rel_tol * expected.norm(),
            "{path:?} (tol {rel_tol:e}): Σf {:?} vs {expected:?}",
            total_force(sol)
        );
        // Each foot's force is inside its friction pyramid and pushes.
        for foot in &sol.feet {
            assert!(foot.normal_force > 0.0);
        }
        // The centroidal equality holds exactly on the solution.
        let a_vdot = &sample.centroidal_map * &sol.qp.vdot;
        let hdot_lin = Vector3::new(a_vdot[0], a_vdot[1], a_vdot[2])
            + Vector3::new(
                sample.centroidal_bias[0],
                sample.centroidal_bias[1],
                sample.centroidal_bias[2],
            );
        let residual =
            hdot_lin - (total_force(sol) + Vector3::new(0.0, 0.0, -sample.total_mass * G));
        assert!(
            residual.amax() < 1e-6,
            "{path:?}: linear centroidal residual {residual:?}"
        );
    }
}

#[test]
fn the_cop_objective_moves_each_cop_to_its_desired_point() {
    let sample = &atlas_samples()[0];
    let mut input = input_from(sample, Vector3::zeros());
    let desired = [Vector2::new(0.06, 0.03), Vector2::new(-0.03, -0.02)];
    let mut wbc = WholeBodyQp::new(settings(SolvePath::Reduced), wide_limits(), NV).unwrap();
    // Without a desired CoP the solution puts the CoPs elsewhere.
    let free = wbc.solve(&input).unwrap().feet.map(|f| f.cop_sole.unwrap());
    for f in 0..2 {
        assert!(
            (free[f] - desired[f]).norm() > 0.02,
            "foot {f}: CoP {:?} already there",
            free[f]
        );
    }
    for (foot, cop) in input.feet.iter_mut().zip(desired) {
        foot.cop_desired_sole = Some(cop);
    }
    // F_z comes from the previous tick; a few ticks settle it. With DESIGN's weights the
    // ρ regularisation (1e-5 per N², ~1e3 N per foot) holds the CoP part way; raising the
    // CoP weight per tick brings it onto the point.
    let settle = |wbc: &mut WholeBodyQp, input: &WbcInput| {
        let mut cops = [Vector2::zeros(); 2];
        for _ in 0..4 {
            cops = wbc.solve(input).unwrap().feet.map(|f| f.cop_sole.unwrap());
        }
        cops
    };
    let default_weight = settle(&mut wbc, &input);
    for f in 0..2 {
        input.feet[f].cop_weight = Some([1e4, 2e4]);
    }
    let high_weight = settle(&mut wbc, &input);
    for f in 0..2 {
        let (e_free, e_default, e_high) = (
            (free[f] - desired[f]).norm(),
            (default_weight[f] - desired[f]).norm(),
            (high_weight[f] - desired[f]).norm(),
        );
        eprintln!("foot {f}: CoP error free {e_free:.4} m, default weight {e_default:.4} m, high {e_high:.5} m");
        assert!(
            e_default < 0.6 * e_free,
            "foot {f}: default weight moved the CoP too little"
        );
        assert!(
            e_high < 1e-3,
            "foot {f}: CoP {:?} vs desired {:?} ({e_high:e} m)",
            high_weight[f],
            desired[f]
        );
    }
}

#[test]
fn the_cop_objective_stays_active_on_a_line_foothold() {
    // Left foot on a 1 cm-wide line across the sole at x = 0.04 (a 45° block edge): two
    // contact points. The desired CoP slides along the line.
    let sample = &atlas_samples()[0];
    let mut input = input_from(sample, Vector3::zeros());
    let (pos, rot, _) = &sample.feet[0];
    let foot = &mut input.feet[0];
    foot.num_points = 2;
    foot.points_world[0] = pos + rot * Vector3::new(0.04, 0.06, SOLE_Z);
    foot.points_world[1] = pos + rot * Vector3::new(0.04, -0.06, SOLE_Z);
    let desired = Vector2::new(0.04, 0.035);
    foot.cop_desired_sole = Some(desired);
    foot.cop_weight = Some([1e4, 2e4]);
    let mut wbc = WholeBodyQp::new(settings(SolvePath::Reduced), wide_limits(), NV).unwrap();
    let mut cop = Vector2::zeros();
    for _ in 0..5 {
        let sol = wbc.solve(&input).unwrap();
        cop = sol.feet[0].cop_sole.unwrap();
        // The points off the line carry nothing.
        for p in 2..4 {
            assert_eq!(sol.feet[0].point_forces_world[p], Vector3::zeros());
        }
    }
    assert!(
        (cop - desired).norm() < 1e-3,
        "line CoP {cop:?} vs {desired:?}"
    );
}

#[test]
fn a_foot_out_of_contact_carries_exactly_nothing() {
    let sample = &atlas_samples()[0];
    let hdot = Vector3::new(0.0, 10.0, 0.0);
    let mut input = input_from(sample, hdot);
    input.feet[1].in_contact = false;
    let mut wbc = WholeBodyQp::new(settings(SolvePath::Reduced), wide_limits(), NV).unwrap();
    let sol = wbc.solve(&input).unwrap();
    for j in 16..32 {
        assert_eq!(sol.qp.rho[j], 0.0, "rho[{j}] of the lifted foot");
    }
    assert_eq!(sol.feet[1].force_world, Vector3::zeros());
    assert!(sol.feet[1].cop_sole.is_none());
    let expected = hdot + Vector3::new(0.0, 0.0, sample.total_mass * G);
    // One foot's 16 basis vectors carry twice the load each, so the ρ regularisation
    // trades off twice as much as in double support.
    assert!((sol.feet[0].force_world - expected).amax() < 2e-4 * expected.norm());
    // Contact comes back the next tick (points are data that change online).
    input.feet[1].in_contact = true;
    let sol = wbc.solve(&input).unwrap();
    assert!(sol.feet[1].normal_force > 10.0);
    // ρ ≥ ρ_min on every point in contact.
    let rho_min = WbcSettings::default().rho_min;
    assert!(sol.qp.rho.iter().all(|&r| r >= rho_min - 1e-7));
}

#[test]
fn high_momentum_weight_gives_balance_priority_over_a_conflicting_task() {
    // A pelvis task asks for a large upward base acceleration that conflicts with ḣ_d = 0.
    let sample = &atlas_samples()[0];
    let mut input = input_from(sample, Vector3::zeros());
    let mut task = MotionTask::new(TaskKind::Other, 3, NV, &WbcSettings::default());
    for r in 0..3 {
        task.jacobian[(r, r)] = 1.0;
        task.weight[r] = 20.0;
    }
    task.desired[2] = 3.0;
    input.tasks.push(task);
    let mut errors = Vec::new();
    for weight in [MomentumWeight::Normal, MomentumWeight::High] {
        input.momentum_weight = weight;
        let mut wbc = WholeBodyQp::new(settings(SolvePath::Reduced), wide_limits(), NV).unwrap();
        let sol = wbc.solve(&input).unwrap();
        let err = total_force(sol) - Vector3::new(0.0, 0.0, sample.total_mass * G);
        errors.push(err.norm());
    }
    assert!(
        errors[0] > 1.0,
        "the task must disturb the momentum ({} N)",
        errors[0]
    );
    assert!(
        errors[1] < 0.5 * errors[0],
        "high weight: {} N vs normal {} N",
        errors[1],
        errors[0]
    );
}

#[test]
fn joint_limit_bounds_hold_and_all_paths_agree_at_a_limit() {
    // The zero configuration has the knees and elbows at a position limit; a downward
    // ḣ_d wants the knees to fold the wrong way (q̈_knee < 0), which the bounds forbid.
    let sample = &atlas_samples()[0];
    let input = input_from(sample, Vector3::new(0.0, 0.0, -400.0));
    let knees = [6 + 21, 6 + 27];
    let mut unbounded = WholeBodyQp::new(settings(SolvePath::Dense), wide_limits(), NV).unwrap();
    let free = unbounded.solve(&input).unwrap().qp.vdot.clone();
    assert!(
        knees.iter().any(|&k| free[k] < -1e-3),
        "knee q̈ {:?} would stay legal anyway",
        knees.map(|k| free[k])
    );
    let mut results = Vec::new();
    for path in PATHS {
        let mut wbc = WholeBodyQp::new(settings(path), atlas_limits(), NV).unwrap();
        let sol = wbc.solve(&input).unwrap().clone();
        let qp = wbc.qp();
        for i in 0..NV {
            assert!(
                sol.qp.vdot[i] >= qp.vdot_min[i] - 1e-7 && sol.qp.vdot[i] <= qp.vdot_max[i] + 1e-7,
                "{path:?}: v̇[{i}] = {} outside [{}, {}]",
                sol.qp.vdot[i],
                qp.vdot_min[i],
                qp.vdot_max[i]
            );
        }
        results.push((path, sol.qp));
    }
    let reduced = &results[2].1;
    assert!(reduced.active_vdot_bounds > 0 && reduced.solves >= 2);
    // Same optimum: the objective is strongly convex in v̇ with modulus
    // σ ≥ 2(vdot_weight + vdot_rate_weight), so ‖Δv̇‖ ≤ √(2Δf/σ), Δf the objective gaps.
    let defaults = WbcSettings::default();
    let sigma = 2.0 * (defaults.vdot_weight + defaults.vdot_rate_weight);
    let f_best = results
        .iter()
        .map(|r| r.1.objective)
        .fold(f64::INFINITY, f64::min);
    let slack = 1e-10 * f_best.abs();
    for (path, s) in &results[..2] {
        let df = (s.objective - reduced.objective).abs() / reduced.objective.abs();
        assert!(
            df < 1e-6,
            "{path:?} objective {} vs reduced {}",
            s.objective,
            reduced.objective
        );
        let bound = (2.0 * (s.objective - f_best + reduced.objective - f_best + 2.0 * slack)
            / sigma)
            .sqrt();
        let dv = (&s.vdot - &reduced.vdot).amax();
        assert!(dv <= bound, "{path:?}: v̇ differs by {dv:e} > {bound:e}");
    }
}

#[test]
fn inverse_dynamics_of_the_qp_solution_needs_no_floating_base_wrench() {
    // The QP's centroidal equality uses Pinocchio's A and Ȧv; inverse dynamics uses
    // Pinocchio's M, h and foot Jacobians. If the contact wrenches are right, the
    // floating-base rows of τ = M v̇ + h − Σ Jᵀ f vanish (Newton–Euler of the whole body).
    let samples = atlas_samples();
    assert_eq!(
        samples.len(),
        2,
        "two full samples expected in the reference file"
    );
    for (k, sample) in samples.iter().enumerate() {
        let mut input = input_from(sample, Vector3::new(10.0, -20.0, 30.0));
        // Support foot tasks: zero foot acceleration (J v̇ = −J̇v; J̇v is not in the sample,
        // so this is only a plausible target, not needed for the invariant).
        for (_, _, jac) in &sample.feet {
            let mut task = MotionTask::new(TaskKind::SupportFoot, 6, NV, &WbcSettings::default());
            task.jacobian.copy_from(jac);
            input.tasks.push(task);
        }
        let mut wbc = WholeBodyQp::new(settings(SolvePath::Reduced), wide_limits(), NV).unwrap();
        let sol = wbc.solve(&input).unwrap();
        let wrenches: Vec<[f64; 6]> = sol
            .feet
            .iter()
            .zip(&sample.feet)
            .map(|(w, (ankle, _, _))| {
                let t = w.torque_about(ankle);
                [
                    w.force_world.x,
                    w.force_world.y,
                    w.force_world.z,
                    t.x,
                    t.y,
                    t.z,
                ]
            })
            .collect();
        let contacts: Vec<ContactForce<_, _>> = sample
            .feet
            .iter()
            .zip(&wrenches)
            .map(|((_, _, jac), f)| ContactForce {
                jacobian: jac,
                force: f,
            })
            .collect();
        let mut tau = DVector::zeros(NV);
        inverse_dynamics(
            &sample.mass_matrix,
            &sample.nonlinear_effects,
            &sol.qp.vdot,
            &contacts,
            &mut tau,
        )
        .unwrap();
        let base = tau.rows(0, 6).amax();
        let scale = sample.total_mass * G;
        assert!(
            base < 1e-6 * scale,
            "sample {k}: floating-base residual {base:e} N / N m"
        );
        // And the joints do carry load.
        assert!(tau.rows(6, NV - 6).amax() > 1.0, "sample {k}");
    }
}

#[test]
fn inverse_dynamics_rejects_bad_input() {
    let m = DMatrix::identity(3, 3);
    let h = DVector::zeros(3);
    let mut tau = DVector::zeros(3);
    let j = DMatrix::zeros(3, 4);
    let f = [0.0; 3];
    let bad = [ContactForce {
        jacobian: &j,
        force: &f,
    }];
    assert!(matches!(
        inverse_dynamics(&m, &h, &DVector::zeros(3), &bad, &mut tau),
        Err(WbcError::Dimension { .. })
    ));
    let nan = DVector::from_element(3, f64::NAN);
    assert!(matches!(
        inverse_dynamics(&m, &h, &nan, &bad[..0], &mut tau),
        Err(WbcError::NonFiniteInput(_))
    ));
}

#[test]
fn a_non_finite_tick_input_gives_an_error_and_keeps_the_last_state() {
    let sample = &atlas_samples()[0];
    let mut input = input_from(sample, Vector3::zeros());
    input.feet[0].cop_desired_sole = Some(Vector2::new(0.0, 0.0));
    // Two controllers see the same good ticks; one also gets corrupted ticks in between.
    // The failures must leave no trace in its state (previous v̇ and F_z).
    let mut wbc = WholeBodyQp::new(settings(SolvePath::Reduced), wide_limits(), NV).unwrap();
    let mut twin = WholeBodyQp::new(settings(SolvePath::Reduced), wide_limits(), NV).unwrap();
    wbc.solve(&input).unwrap();
    let good = {
        twin.solve(&input).unwrap();
        twin.solve(&input).unwrap().qp.vdot.clone()
    };
    for corrupt in 0..4 {
        let mut bad = input.clone();
        match corrupt {
            0 => bad.centroidal_matrix[(2, 7)] = f64::NAN,
            1 => bad.momentum_rate_linear_desired.x = f64::INFINITY,
            2 => bad.feet[1].points_world[2].z = f64::NAN,
            _ => bad.qd_joints[4] = f64::NAN,
        }
        assert!(
            matches!(wbc.solve(&bad), Err(WbcError::NonFiniteInput(_))),
            "case {corrupt}"
        );
    }
    let again = wbc.solve(&input).unwrap().qp.vdot.clone();
    assert!((again - good).amax() < 1e-9);
}
