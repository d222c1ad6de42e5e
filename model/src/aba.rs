//! Articulated-body algorithm: forward dynamics `v̇ = M⁻¹ (τ − h + Σ Jᵀ f_ext)`
//! (Featherstone; Pinocchio's `aba`), in body coordinates.

use crate::data::Data;
use crate::error::{check_len, ModelError};
use crate::kinematics::{joint_motion, joint_placement};
use crate::model::{JointKind, Model};
use crate::rnea::minus_gravity;
use crate::spatial::{Force, Motion};
use nalgebra::{DVector, Matrix6, Vector6};

/// `v̇` for `(q, v, τ)` into `data.ddq`; `f_ext` as in [`crate::rnea::rnea`].
/// For a floating base, `τ[0..6]` is a wrench applied to the base (usually zero).
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
    f_ext: Option<&[Force]>,
) -> Result<&'d DVector<f64>, ModelError> {
    check_len("q", q.len(), model.nq)?;
    check_len("v", v.len(), model.nv)?;
    check_len("tau", tau.len(), model.nv)?;
    if let Some(f) = f_ext {
        check_len("f_ext", f.len(), model.bodies.len())?;
    }
    let (qs, vs, ts) = (q.as_slice(), v.as_slice(), tau.as_slice());
    let nb = model.bodies.len();
    for (i, body) in model.bodies.iter().enumerate() {
        let li = joint_placement(body, qs);
        data.li_m_i[i] = li;
        let vj = joint_motion(body, vs);
        let vi = match body.parent {
            Some(p) => li.act_inv_motion(&data.v[p]) + vj,
            None => vj,
        };
        data.v[i] = vi;
        data.aba_c[i] = if body.parent.is_some() {
            vi.cross_motion(&vj)
        } else {
            Motion::zero()
        };
        let y = &body.inertia;
        data.aba_ia[i] = y.matrix();
        let mut pa = vi.cross_force(&y.mul_motion(&vi));
        if let Some(fe) = f_ext {
            pa = pa - fe[i];
        }
        data.aba_pa[i] = pa.to_vector();
    }
    for i in (0..nb).rev() {
        let body = &model.bodies[i];
        let s = match body.joint {
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => {
                body.joint.subspace().to_vector()
            }
            _ => continue,
        };
        let ia = data.aba_ia[i];
        let u = ia * s;
        let d = s.dot(&u);
        let dinv = 1.0 / d;
        let uu = ts[body.idx_v] - s.dot(&data.aba_pa[i]);
        data.aba_u[i] = u;
        data.aba_dinv[i] = dinv;
        data.aba_uu[i] = uu;
        let ia_art: Matrix6<f64> = ia - u * u.transpose() * dinv;
        let c = data.aba_c[i].to_vector();
        let pa_art: Vector6<f64> = data.aba_pa[i] + ia_art * c + u * (uu * dinv);
        if let Some(p) = body.parent {
            let x = data.li_m_i[i].force_action_matrix();
            data.aba_ia[p] += x * ia_art * x.transpose();
            data.aba_pa[p] += x * pa_art;
        }
    }
    let a_world = minus_gravity(model);
    let dd = data.ddq.as_mut_slice();
    for (i, body) in model.bodies.iter().enumerate() {
        match body.joint {
            JointKind::FreeFlyer => {
                let k = body.idx_v;
                let rhs = Vector6::from_column_slice(&ts[k..k + 6]) - data.aba_pa[i];
                // IA of the whole robot is symmetric positive definite.
                let a0 = match data.aba_ia[i].cholesky() {
                    Some(ch) => ch.solve(&rhs),
                    None => Vector6::from_element(f64::NAN),
                };
                let a0 = Motion::from_vector(&a0);
                data.a[i] = a0;
                // a0 includes the gravity offset; the base acceleration does not.
                let g_local = data.li_m_i[i].act_inv_motion(&a_world);
                let base = a0 - g_local;
                dd[k..k + 3].copy_from_slice(base.lin.as_slice());
                dd[k + 3..k + 6].copy_from_slice(base.ang.as_slice());
            }
            JointKind::Root => {
                data.a[i] = data.li_m_i[i].act_inv_motion(&a_world);
            }
            _ => {
                let p = body.parent.unwrap_or(0);
                let a = data.li_m_i[i].act_inv_motion(&data.a[p]) + data.aba_c[i];
                let s = body.joint.subspace();
                let av = a.to_vector();
                let qdd = (data.aba_uu[i] - data.aba_u[i].dot(&av)) * data.aba_dinv[i];
                dd[body.idx_v] = qdd;
                data.a[i] = a + s.scale(qdd);
            }
        }
    }
    Ok(&data.ddq)
}
