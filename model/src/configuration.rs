//! Configuration-space helpers: the neutral configuration and integration on the
//! configuration manifold (the free-flyer base moves by the SE(3) exponential of its
//! local twist, as Pinocchio's `integrate`).

use crate::error::{check_len, ModelError};
use crate::model::{JointKind, Model};
use crate::spatial::{exp6, Motion, Se3};
use nalgebra::{DVector, Vector3};

/// All joints at zero, base at the origin with identity orientation.
pub fn neutral(model: &Model) -> DVector<f64> {
    let mut q = DVector::zeros(model.nq);
    for b in &model.bodies {
        if b.joint == JointKind::FreeFlyer {
            q[b.idx_q + 6] = 1.0;
        }
    }
    q
}

/// `out = q ⊕ v dt`.
pub fn integrate_into(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    dt: f64,
    out: &mut DVector<f64>,
) -> Result<(), ModelError> {
    check_len("q", q.len(), model.nq)?;
    check_len("v", v.len(), model.nv)?;
    check_len("out", out.len(), model.nq)?;
    for b in &model.bodies {
        match b.joint {
            JointKind::FreeFlyer => {
                let (iq, iv) = (b.idx_q, b.idx_v);
                let m = Se3::from_translation_quaternion(
                    Vector3::new(q[iq], q[iq + 1], q[iq + 2]),
                    q[iq + 3],
                    q[iq + 4],
                    q[iq + 5],
                    q[iq + 6],
                );
                let nu = Motion::new(
                    Vector3::new(v[iv], v[iv + 1], v[iv + 2]),
                    Vector3::new(v[iv + 3], v[iv + 4], v[iv + 5]),
                )
                .scale(dt);
                let m2 = m.mul(&exp6(&nu));
                let uq = m2.quaternion();
                out[iq] = m2.trans.x;
                out[iq + 1] = m2.trans.y;
                out[iq + 2] = m2.trans.z;
                out[iq + 3] = uq.i;
                out[iq + 4] = uq.j;
                out[iq + 5] = uq.k;
                out[iq + 6] = uq.w;
            }
            JointKind::Root => {}
            _ => out[b.idx_q] = q[b.idx_q] + v[b.idx_v] * dt,
        }
    }
    Ok(())
}

/// `q ⊕ v dt` (allocates the result; use [`integrate_into`] in loops).
pub fn integrate(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    dt: f64,
) -> Result<DVector<f64>, ModelError> {
    let mut out = DVector::zeros(model.nq);
    integrate_into(model, q, v, dt, &mut out)?;
    Ok(out)
}

/// The floating base's twist in world axes, `(linear, angular)`, from the local twist
/// `v[0..6]` and orientation `q[3..7]`: what `bot_core.robot_state_t.twist` carries
/// (DESIGN section 3). The linear part is the pelvis origin's velocity.
pub fn base_twist_world(
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(Vector3<f64>, Vector3<f64>), ModelError> {
    if q.len() < 7 || v.len() < 6 {
        return Err(ModelError::Dimension {
            what: "floating-base q/v",
            expected: 7,
            got: q.len().min(v.len() + 1),
        });
    }
    let m = Se3::from_translation_quaternion(Vector3::zeros(), q[3], q[4], q[5], q[6]);
    Ok((
        m.rot * Vector3::new(v[0], v[1], v[2]),
        m.rot * Vector3::new(v[3], v[4], v[5]),
    ))
}

/// Inverse of [`base_twist_world`]: write the local base twist into `v[0..6]`.
pub fn set_base_twist_from_world(
    q: &DVector<f64>,
    linear_world: &Vector3<f64>,
    angular_world: &Vector3<f64>,
    v: &mut DVector<f64>,
) -> Result<(), ModelError> {
    if q.len() < 7 || v.len() < 6 {
        return Err(ModelError::Dimension {
            what: "floating-base q/v",
            expected: 7,
            got: q.len().min(v.len() + 1),
        });
    }
    let m = Se3::from_translation_quaternion(Vector3::zeros(), q[3], q[4], q[5], q[6]);
    let lin = m.rot.tr_mul(linear_world);
    let ang = m.rot.tr_mul(angular_world);
    v.fixed_rows_mut::<3>(0).copy_from(&lin);
    v.fixed_rows_mut::<3>(3).copy_from(&ang);
    Ok(())
}
