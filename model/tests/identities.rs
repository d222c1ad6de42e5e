//! Physical and mathematical identities of the dynamics on the Atlas model, at
//! pseudo-random states: M symmetric positive definite and equal to RNEA's columns;
//! RNEA and ABA inverse to each other; Jacobians, J̇v, CoM Jacobian and Ȧ_g v against
//! finite differences of forward kinematics; A_g v against momentum summed link by link.

use model::nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Vector3};
use model::{atlas, Data, Force, Model, ReferenceFrame};

/// Small deterministic generator (no external crate needed for reproducible states).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn atlas_model() -> Model {
    atlas::model().expect("Atlas model loads")
}

/// A random state: base anywhere, joints inside their limits, velocities up to ~2 rad/s.
fn random_state(model: &Model, rng: &mut Lcg) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let mut q = DVector::zeros(model.nq);
    for k in 0..3 {
        q[k] = rng.range(-1.0, 1.0);
    }
    let axis = Vector3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    )
    .normalize();
    let uq = model::nalgebra::UnitQuaternion::from_axis_angle(
        &model::nalgebra::Unit::new_normalize(axis),
        rng.range(-3.0, 3.0),
    );
    q[3] = uq.i;
    q[4] = uq.j;
    q[5] = uq.k;
    q[6] = uq.w;
    for b in model.bodies.iter().skip(1) {
        let (lo, hi) = (b.limits.lower.max(-3.0), b.limits.upper.min(3.0));
        q[b.idx_q] = rng.range(lo, hi);
    }
    let v = DVector::from_fn(model.nv, |_, _| rng.range(-2.0, 2.0));
    let a = DVector::from_fn(model.nv, |_, _| rng.range(-5.0, 5.0));
    (q, v, a)
}

fn assert_close(what: &str, ours: &[f64], other: &[f64], tol: f64) {
    let scale = other.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let (mut err, mut at) = (0.0f64, 0);
    for (i, (a, b)) in ours.iter().zip(other).enumerate() {
        if (a - b).abs() > err || (a - b).is_nan() {
            err = (a - b).abs();
            at = i;
        }
    }
    assert!(
        err <= tol * scale,
        "{what}: error {err:.3e} at [{at}] ({} vs {}; scale {scale:.3e}, tol {tol:.1e})",
        ours[at],
        other[at]
    );
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_equals_rnea_columns() {
    let model = atlas_model();
    let mut data = Data::new(&model);
    let mut rng = Lcg(1);
    for _ in 0..5 {
        let (q, _, _) = random_state(&model, &mut rng);
        let m = model::crba(&model, &mut data, &q).unwrap().clone();
        assert_eq!(m, m.transpose(), "M symmetric");
        let eig = m.clone().symmetric_eigen().eigenvalues;
        assert!(
            eig.min() > 0.0,
            "M positive definite, min eigenvalue {}",
            eig.min()
        );
        assert!(m.clone().cholesky().is_some());
        // Column k of M is RNEA(q, 0, e_k) − g(q).
        let g = model::gravity_torque(&model, &mut data, &q)
            .unwrap()
            .clone();
        let zero = DVector::zeros(model.nv);
        let mut by_rnea = DMatrix::zeros(model.nv, model.nv);
        for k in 0..model.nv {
            let mut e = DVector::zeros(model.nv);
            e[k] = 1.0;
            let tau = model::rnea(&model, &mut data, &q, &zero, &e, None).unwrap();
            by_rnea.set_column(k, &(tau - &g));
        }
        assert_close("M vs RNEA columns", m.as_slice(), by_rnea.as_slice(), 1e-12);
    }
}

#[test]
fn rnea_inverts_aba_with_and_without_external_wrenches() {
    let model = atlas_model();
    let mut data = Data::new(&model);
    let mut rng = Lcg(2);
    for trial in 0..5 {
        let (q, v, _) = random_state(&model, &mut rng);
        let mut tau = DVector::from_fn(model.nv, |_, _| rng.range(-50.0, 50.0));
        for k in 0..6 {
            tau[k] = 0.0; // an unactuated floating base
        }
        let fext: Vec<Force> = (0..model.bodies.len())
            .map(|_| {
                Force::new(
                    Vector3::new(
                        rng.range(-20.0, 20.0),
                        rng.range(-20.0, 20.0),
                        rng.range(-20.0, 20.0),
                    ),
                    Vector3::new(
                        rng.range(-2.0, 2.0),
                        rng.range(-2.0, 2.0),
                        rng.range(-2.0, 2.0),
                    ),
                )
            })
            .collect();
        let fe = if trial % 2 == 0 {
            None
        } else {
            Some(fext.as_slice())
        };
        let ddq = model::aba(&model, &mut data, &q, &v, &tau, fe)
            .unwrap()
            .clone();
        let back = model::rnea(&model, &mut data, &q, &v, &ddq, fe).unwrap();
        assert_close(
            "RNEA(ABA(tau)) = tau",
            back.as_slice(),
            tau.as_slice(),
            1e-9,
        );
        // And the other way round, with M: M ddq + h - sum J^T f = tau.
        let m = model::crba(&model, &mut data, &q).unwrap().clone();
        let h = model::nonlinear_effects(&model, &mut data, &q, &v)
            .unwrap()
            .clone();
        if fe.is_none() {
            let lhs = &m * &ddq + &h;
            assert_close("M ddq + h = tau", lhs.as_slice(), tau.as_slice(), 1e-9);
        }
    }
}

/// World-axes angular velocity from two rotations a small step apart.
fn rot_rate(r_plus: &Matrix3<f64>, r_minus: &Matrix3<f64>, h: f64) -> Vector3<f64> {
    model::spatial::log3(&(r_plus * r_minus.transpose())) / (2.0 * h)
}

#[test]
fn frame_jacobians_match_finite_differences_of_forward_kinematics() {
    let model = atlas_model();
    let mut data = Data::new(&model);
    let mut rng = Lcg(3);
    let frames = [
        "l_foot",
        "r_sole",
        "head",
        "l_hand",
        "pelvis",
        "r_sole_toe_left",
    ];
    let h = 1e-6;
    for _ in 0..3 {
        let (q, _, _) = random_state(&model, &mut rng);
        model::compute_joint_jacobians(&model, &mut data, &q).unwrap();
        let data_j = data.clone();
        for name in frames {
            let fid = model.frame_id(name).unwrap();
            let mut j_lwa = Matrix6xX::zeros(model.nv);
            let mut j_loc = Matrix6xX::zeros(model.nv);
            model::frame_jacobian(
                &model,
                &data_j,
                fid,
                ReferenceFrame::LocalWorldAligned,
                &mut j_lwa,
            )
            .unwrap();
            model::frame_jacobian(&model, &data_j, fid, ReferenceFrame::Local, &mut j_loc).unwrap();
            let m0 = model::frame_placement(&model, &mut data_j.clone(), fid).unwrap();
            let mut fd_lwa = Matrix6xX::zeros(model.nv);
            let mut fd_loc = Matrix6xX::zeros(model.nv);
            for k in 0..model.nv {
                let mut e = DVector::zeros(model.nv);
                e[k] = 1.0;
                let qp = model::integrate(&model, &q, &e, h).unwrap();
                let qm = model::integrate(&model, &q, &e, -h).unwrap();
                model::forward_kinematics(&model, &mut data, &qp).unwrap();
                let mp = model::frame_placement(&model, &mut data, fid).unwrap();
                model::forward_kinematics(&model, &mut data, &qm).unwrap();
                let mm = model::frame_placement(&model, &mut data, fid).unwrap();
                let lin = (mp.trans - mm.trans) / (2.0 * h);
                let ang = rot_rate(&mp.rot, &mm.rot, h);
                fd_lwa.fixed_view_mut::<3, 1>(0, k).copy_from(&lin);
                fd_lwa.fixed_view_mut::<3, 1>(3, k).copy_from(&ang);
                fd_loc
                    .fixed_view_mut::<3, 1>(0, k)
                    .copy_from(&(m0.rot.transpose() * lin));
                fd_loc
                    .fixed_view_mut::<3, 1>(3, k)
                    .copy_from(&(m0.rot.transpose() * ang));
            }
            assert_close(
                &format!("{name} LWA Jacobian vs FD"),
                j_lwa.as_slice(),
                fd_lwa.as_slice(),
                1e-7,
            );
            assert_close(
                &format!("{name} local Jacobian vs FD"),
                j_loc.as_slice(),
                fd_loc.as_slice(),
                1e-7,
            );
            // The support-only Jacobian is the same matrix.
            let mut j2 = Matrix6xX::zeros(model.nv);
            model::compute_frame_jacobian(
                &model,
                &mut data,
                &q,
                fid,
                ReferenceFrame::Local,
                &mut j2,
            )
            .unwrap();
            assert_close(
                &format!("{name} compute_frame_jacobian"),
                j2.as_slice(),
                j_loc.as_slice(),
                1e-14,
            );
        }
    }
}

#[test]
fn jdot_v_com_jacobian_and_centroidal_bias_match_finite_differences() {
    let model = atlas_model();
    let mut data = Data::new(&model);
    let mut rng = Lcg(4);
    let h = 1e-6;
    for _ in 0..3 {
        let (q, v, _) = random_state(&model, &mut rng);
        model::compute_all_terms(&model, &mut data, &q, &v).unwrap();
        let d0 = data.clone();
        let qp = model::integrate(&model, &q, &v, h).unwrap();
        let qm = model::integrate(&model, &q, &v, -h).unwrap();
        let mut dp = Data::new(&model);
        let mut dm = Data::new(&model);
        model::compute_all_terms(&model, &mut dp, &qp, &v).unwrap();
        model::compute_all_terms(&model, &mut dm, &qm, &v).unwrap();
        for name in ["l_sole", "r_foot", "head", "r_hand"] {
            let fid = model.frame_id(name).unwrap();
            for rf in [ReferenceFrame::LocalWorldAligned, ReferenceFrame::Local] {
                let mut jp = Matrix6xX::zeros(model.nv);
                let mut jm = Matrix6xX::zeros(model.nv);
                model::frame_jacobian(&model, &dp, fid, rf, &mut jp).unwrap();
                model::frame_jacobian(&model, &dm, fid, rf, &mut jm).unwrap();
                let fd = (jp * &v - jm * &v) / (2.0 * h);
                let ours = model::frame_jdot_v(&model, &d0, fid, rf)
                    .unwrap()
                    .to_vector();
                assert_close(
                    &format!("{name} {rf:?} Jdot v vs FD"),
                    ours.as_slice(),
                    fd.as_slice(),
                    1e-6,
                );
                // And J v is the frame velocity.
                let mut j = Matrix6xX::zeros(model.nv);
                model::frame_jacobian(&model, &d0, fid, rf, &mut j).unwrap();
                let vel = model::frame_velocity(&model, &d0, fid, rf)
                    .unwrap()
                    .to_vector();
                assert_close(
                    &format!("{name} {rf:?} J v = frame velocity"),
                    (j * &v).as_slice(),
                    vel.as_slice(),
                    1e-12,
                );
            }
        }
        // CoM Jacobian: c(q ⊕ v h) − c(q ⊕ −v h) ≈ 2 h J_com v.
        let fd_vcom = (dp.com - dm.com) / (2.0 * h);
        assert_close(
            "J_com v vs FD",
            (&d0.jcom * &v).as_slice(),
            fd_vcom.as_slice(),
            1e-7,
        );
        assert_close("vcom vs FD", d0.vcom.as_slice(), fd_vcom.as_slice(), 1e-7);
        // Ȧ_g v = d/dt (A_g(q(t)) v).
        let fd_dag = (&dp.ag * &v - &dm.ag * &v) / (2.0 * h);
        assert_close("dAg v vs FD", d0.dag_v.as_slice(), fd_dag.as_slice(), 1e-6);
    }
}

#[test]
fn centroidal_momentum_equals_sum_over_links() {
    let model = atlas_model();
    let mut data = Data::new(&model);
    let mut rng = Lcg(5);
    for _ in 0..5 {
        let (q, v, _) = random_state(&model, &mut rng);
        model::centroidal_map_and_bias(&model, &mut data, &q, &v).unwrap();
        let hg = data.ag.clone() * &v;
        // Link by link from forward kinematics: p = Σ m ċ_i, L = Σ R I_c Rᵀ ω + (c_i − c) × m ċ_i.
        model::forward_kinematics_velocity(&model, &mut data, &q, &v).unwrap();
        let mut mass = 0.0;
        let mut mc = Vector3::zeros();
        for (i, b) in model.bodies.iter().enumerate() {
            mass += b.inertia.mass;
            mc += data.o_m_i[i].act_point(&b.inertia.lever) * b.inertia.mass;
        }
        let com = mc / mass;
        let (mut p, mut l) = (Vector3::zeros(), Vector3::zeros());
        for (i, b) in model.bodies.iter().enumerate() {
            let m = &data.o_m_i[i];
            let vi = &data.v[i];
            let w_world = m.rot * vi.ang;
            let c_world = m.act_point(&b.inertia.lever);
            let cdot = m.rot * (vi.lin + vi.ang.cross(&b.inertia.lever));
            p += cdot * b.inertia.mass;
            l += m.rot * b.inertia.inertia_com * m.rot.transpose() * w_world
                + (c_world - com).cross(&(cdot * b.inertia.mass));
        }
        let summed = [p.x, p.y, p.z, l.x, l.y, l.z];
        assert_close("A_g v vs link sum", hg.as_slice(), &summed, 1e-12);
    }
}

#[test]
fn base_twist_world_conversion_matches_pelvis_frame_velocity() {
    let model = atlas_model();
    let mut data = Data::new(&model);
    let mut rng = Lcg(6);
    let (q, v, _) = random_state(&model, &mut rng);
    model::forward_kinematics_velocity(&model, &mut data, &q, &v).unwrap();
    let pelvis = model.frame_id("pelvis").unwrap();
    let lwa =
        model::frame_velocity(&model, &data, pelvis, ReferenceFrame::LocalWorldAligned).unwrap();
    let (lin, ang) = model::base_twist_world(&q, &v).unwrap();
    assert!((lin - lwa.lin).norm() < 1e-12 && (ang - lwa.ang).norm() < 1e-12);
    let mut v2 = v.clone();
    v2.fixed_rows_mut::<6>(0).fill(0.0);
    model::set_base_twist_from_world(&q, &lin, &ang, &mut v2).unwrap();
    assert!((v2 - &v).norm() < 1e-12);
}
