//! The QP and inverse dynamics against the project's rigid-body model (crate `model`):
//! build a tick from the model's M, h, A, Ȧv, foot Jacobians and J̇v at a bent-knee,
//! moving state, solve it, compute τ = M v̇ + h − Σ Jᵀ f, then run the model's forward
//! dynamics (ABA) with τ's joint part only and the QP's contact wrenches as external
//! forces: it must give back the QP's v̇. This closes the loop QP → τ → dynamics and
//! checks the centroidal equality, the contact wrench mapping and `inverse_dynamics`.

use controller::wbc::inverse_dynamics::ContactForce;
use controller::wbc::{
    inverse_dynamics, JointLimits, MotionTask, SolvePath, TaskKind, WbcInput, WbcSettings,
    WholeBodyQp,
};
use model::atlas;
use model::frames::ReferenceFrame;
use model::nalgebra::Matrix6xX;
use model::{Data, Force};
use nalgebra::{DMatrix, DVector, Vector2, Vector3, Vector6};

#[test]
fn forward_dynamics_of_the_qp_torques_and_wrenches_returns_the_qp_accelerations() {
    let model = atlas::model().expect("Atlas model loads");
    let mut data = Data::new(&model);
    let nv = model.nv;
    let mut q = model::neutral(&model);
    q[2] = 0.86;
    for (j, name) in atlas::JOINT_NAMES.iter().enumerate() {
        let angle = match &name[1..] {
            "_leg_hpy" => -0.45,
            "_leg_kny" => 0.9,
            "_leg_aky" => -0.45,
            _ => 0.0,
        };
        q[7 + j] = angle;
    }
    let v = DVector::from_fn(nv, |i, _| 0.05 * ((i * 7 % 11) as f64 - 5.0) / 5.0);
    model::compute_all_terms(&model, &mut data, &q, &v).expect("model pass");
    model::update_frame_placements(&model, &mut data);

    let mut input = WbcInput::new(nv);
    input.centroidal_matrix.copy_from(&data.ag);
    input.centroidal_bias = data.dag_v;
    input.com_world = data.com;
    let m = model.total_mass();
    let g = model.gravity;
    input.gravity_wrench = Vector6::new(m * g.x, m * g.y, m * g.z, 0.0, 0.0, 0.0);
    input.momentum_rate_linear_desired = Vector3::new(8.0, -5.0, 12.0);
    input.q_joints.copy_from(&q.rows(7, nv - 6));
    input.qd_joints.copy_from(&v.rows(6, nv - 6));
    let settings = WbcSettings::default();
    let mut jacobians = Vec::new();
    let mut ankles = Vec::new();
    for (f, side) in [atlas::Side::Left, atlas::Side::Right]
        .into_iter()
        .enumerate()
    {
        let foot = model.frame_id(side.foot_frame()).expect("foot frame");
        let sole = model.frame_id(side.sole_frame()).expect("sole frame");
        let mut jac = Matrix6xX::zeros(nv);
        model::frame_jacobian(
            &model,
            &data,
            foot,
            ReferenceFrame::LocalWorldAligned,
            &mut jac,
        )
        .expect("jacobian");
        let jdot_v = model::frame_jdot_v(&model, &data, foot, ReferenceFrame::LocalWorldAligned)
            .expect("jdot v");
        let mut task = MotionTask::new(TaskKind::SupportFoot, 6, nv, &settings);
        task.jacobian.copy_from(&jac);
        for r in 0..3 {
            task.desired[r] = -jdot_v.lin[r];
            task.desired[r + 3] = -jdot_v.ang[r];
        }
        input.tasks.push(task);
        let sole_m = data.o_m_f[sole];
        let contact = &mut input.feet[f];
        contact.in_contact = true;
        contact.sole_position_world = sole_m.trans;
        contact.sole_rotation_world = sole_m.rot;
        contact.num_points = 4;
        for (p, c) in atlas::contact_points_sole().iter().enumerate() {
            contact.points_world[p] = sole_m.trans + sole_m.rot * c;
        }
        contact.cop_desired_sole = Some(Vector2::new(0.01, 0.0));
        contact.fz_previous = Some(m * 9.81 / 2.0);
        ankles.push((model.frames[foot].body, data.o_m_f[foot]));
        jacobians.push(jac);
    }
    let limits = atlas::joint_limits(&model);
    let limits = JointLimits {
        q_min: DVector::from_iterator(nv - 6, limits.iter().map(|l| l.lower)),
        q_max: DVector::from_iterator(nv - 6, limits.iter().map(|l| l.upper)),
        qd_max: DVector::from_iterator(nv - 6, limits.iter().map(|l| l.velocity)),
    };
    let mut settings = settings;
    settings.solver.path = SolvePath::Reduced;
    let mut wbc = WholeBodyQp::new(settings, limits, nv).expect("setup");
    let sol = wbc.solve(&input).expect("solves").clone();

    // τ = M v̇ + h − Σ Jᵀ f with each foot's wrench about its ankle frame origin.
    let wrenches: Vec<[f64; 6]> = sol
        .feet
        .iter()
        .zip(&ankles)
        .map(|(w, (_, ankle))| {
            let t = w.torque_about(&ankle.trans);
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
    let contacts: Vec<ContactForce<_, _>> = jacobians
        .iter()
        .zip(&wrenches)
        .map(|(j, f)| ContactForce {
            jacobian: j,
            force: f,
        })
        .collect();
    let mass_matrix = DMatrix::from(data.mass_matrix.clone());
    let mut tau = DVector::zeros(nv);
    inverse_dynamics(&mass_matrix, &data.nle, &sol.qp.vdot, &contacts, &mut tau).expect("tau");
    let base_residual = tau.rows(0, 6).amax();
    assert!(
        base_residual < 1e-6 * m * 9.81,
        "floating-base residual {base_residual:e}"
    );

    // Forward dynamics with the joint torques only and the wrenches as external forces
    // (body coordinates of the foot bodies, whose origin is the ankle frame).
    let mut f_ext = vec![Force::new(Vector3::zeros(), Vector3::zeros()); model.bodies.len()];
    for ((body, ankle), w) in ankles.iter().zip(&sol.feet) {
        let body_m = data.o_m_i[*body];
        assert!(
            (body_m.trans - ankle.trans).norm() < 1e-12,
            "foot frame is the body frame"
        );
        let r_t = body_m.rot.transpose();
        f_ext[*body] = Force::new(r_t * w.force_world, r_t * w.torque_about(&body_m.trans));
    }
    let mut tau_joints = tau.clone();
    tau_joints.rows_mut(0, 6).fill(0.0);
    let ddq = model::aba(&model, &mut data, &q, &v, &tau_joints, Some(&f_ext)).expect("aba");
    let err = (ddq - &sol.qp.vdot).amax();
    eprintln!(
        "base residual {base_residual:e}, ABA error {err:e}, max v̇ {:e}",
        sol.qp.vdot.amax()
    );
    assert!(err < 1e-6, "ABA gives back v̇ to {err:e}");
    // The CoP objective and the support tasks did something: feet barely accelerate.
    for (jac, task) in jacobians.iter().zip(&input.tasks) {
        let foot_acc = jac * &sol.qp.vdot - &task.desired;
        assert!(
            foot_acc.amax() < 0.5,
            "support foot acceleration {:?}",
            foot_acc.as_slice()
        );
    }
}
