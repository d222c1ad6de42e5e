//! Recursive Newton-Euler inverse dynamics: `τ = M(q) v̇ + C(q, v) v + g(q) − Σ Jᵀ f_ext`
//! (Featherstone; Pinocchio's `rnea`, `nonLinearEffects`, `computeGeneralizedGravity`).

use crate::data::Data;
use crate::error::{check_len, ModelError};
use crate::kinematics::{joint_motion, joint_placement};
use crate::model::{JointKind, Model};
use crate::spatial::{Force, Motion};
use nalgebra::DVector;

/// `τ` for `(q, v, v̇)`, into `data.tau`. `f_ext`, if given, holds one wrench per body
/// (index as `model.bodies`), acting on that body, in body coordinates. For a floating
/// base the first 6 entries are the base wrench `[f; n]` in the pelvis frame.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
    f_ext: Option<&[Force]>,
) -> Result<&'d DVector<f64>, ModelError> {
    check_len("q", q.len(), model.nq)?;
    check_len("v", v.len(), model.nv)?;
    check_len("a", a.len(), model.nv)?;
    if let Some(f) = f_ext {
        check_len("f_ext", f.len(), model.bodies.len())?;
    }
    pass(
        model,
        data,
        q.as_slice(),
        Some(v.as_slice()),
        Some(a.as_slice()),
        f_ext,
    );
    Ok(&data.tau)
}

/// `h(q, v) = C(q, v) v + g(q)`, into `data.nle`.
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<&'d DVector<f64>, ModelError> {
    check_len("q", q.len(), model.nq)?;
    check_len("v", v.len(), model.nv)?;
    pass(model, data, q.as_slice(), Some(v.as_slice()), None, None);
    data.nle.copy_from(&data.tau);
    Ok(&data.nle)
}

/// `g(q)`, into `data.g`.
pub fn gravity_torque<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
) -> Result<&'d DVector<f64>, ModelError> {
    check_len("q", q.len(), model.nq)?;
    pass(model, data, q.as_slice(), None, None, None);
    data.g.copy_from(&data.tau);
    Ok(&data.g)
}

/// The gravity offset `−g` as a spatial acceleration of the world.
#[inline]
pub(crate) fn minus_gravity(model: &Model) -> Motion {
    Motion::new(-model.gravity, nalgebra::Vector3::zeros())
}

fn pass(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    f_ext: Option<&[Force]>,
) {
    let a_world = minus_gravity(model);
    for (i, body) in model.bodies.iter().enumerate() {
        let li = joint_placement(body, q);
        data.li_m_i[i] = li;
        let vj = v.map_or(Motion::zero(), |v| joint_motion(body, v));
        let aj = a.map_or(Motion::zero(), |a| joint_motion(body, a));
        let (vi, ai) = match body.parent {
            Some(p) => {
                let vi = li.act_inv_motion(&data.v[p]) + vj;
                let ai = li.act_inv_motion(&data.a[p]) + aj + vi.cross_motion(&vj);
                (vi, ai)
            }
            None => (vj, li.act_inv_motion(&a_world) + aj),
        };
        data.v[i] = vi;
        data.a[i] = ai;
        let y = &body.inertia;
        let mut f = y.mul_motion(&ai);
        if v.is_some() {
            f += vi.cross_force(&y.mul_motion(&vi));
        }
        if let Some(fe) = f_ext {
            f = f - fe[i];
        }
        data.f[i] = f;
    }
    let tau = data.tau.as_mut_slice();
    for i in (0..model.bodies.len()).rev() {
        let body = &model.bodies[i];
        let f = data.f[i];
        match body.joint {
            JointKind::FreeFlyer => {
                let k = body.idx_v;
                tau[k..k + 3].copy_from_slice(f.lin.as_slice());
                tau[k + 3..k + 6].copy_from_slice(f.ang.as_slice());
            }
            JointKind::Root => {}
            JointKind::Revolute { axis } => tau[body.idx_v] = axis.dot(&f.ang),
            JointKind::Prismatic { axis } => tau[body.idx_v] = axis.dot(&f.lin),
        }
        if let Some(p) = body.parent {
            let fp = data.li_m_i[i].act_force(&f);
            data.f[p] += fp;
        }
    }
}
