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
