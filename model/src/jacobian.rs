//! Joint and frame Jacobians (Pinocchio's `computeJointJacobians`, `getFrameJacobian`,
//! `computeFrameJacobian`). Rows are `[linear; angular]`; the base columns follow the
//! local-pelvis base velocity convention.

use crate::data::Data;
use crate::error::{check_len, ModelError};
use crate::frames::{check_frame, ReferenceFrame};
use crate::kinematics::joint_placement;
use crate::model::{Body, JointKind, Model};
use crate::spatial::{Motion, Se3};
use nalgebra::{DVector, Matrix6xX, Vector3};

/// Write the world-origin Jacobian columns of `body` placed at `o_m_i` into `out`
/// (indexed from `body.idx_v`).
#[inline]
pub(crate) fn world_columns(body: &Body, o_m_i: &Se3, mut out: impl FnMut(usize, Motion)) {
    let r = &o_m_i.rot;
    let p = &o_m_i.trans;
    match body.joint {
        JointKind::FreeFlyer => {
            for k in 0..3 {
                let c: Vector3<f64> = r.column(k).into();
                out(body.idx_v + k, Motion::new(c, Vector3::zeros()));
                out(body.idx_v + 3 + k, Motion::new(p.cross(&c), c));
            }
        }
        JointKind::Root => {}
        JointKind::Revolute { axis } => {
            let w = r * axis;
            out(body.idx_v, Motion::new(p.cross(&w), w));
        }
        JointKind::Prismatic { axis } => {
            out(body.idx_v, Motion::new(r * axis, Vector3::zeros()));
        }
    }
}

/// Forward kinematics and all joint Jacobian columns `data.j` (world frame, at the origin).
pub fn compute_joint_jacobians(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<(), ModelError> {
    crate::kinematics::forward_kinematics(model, data, q)?;
    fill_joint_jacobians(model, data);
    Ok(())
}

/// Joint Jacobian columns from placements already in `data`.
pub(crate) fn fill_joint_jacobians(model: &Model, data: &mut Data) {
    let Data { o_m_i, j, .. } = data;
    for (i, body) in model.bodies.iter().enumerate() {
        world_columns(body, &o_m_i[i], |k, m| j[k] = m);
    }
}

#[inline]
fn write_column(
    out: &mut Matrix6xX<f64>,
    k: usize,
    col: &Motion,
    p_f: &Vector3<f64>,
    rf: ReferenceFrame,
    r_f: &nalgebra::Matrix3<f64>,
) {
    let lin = col.lin + col.ang.cross(p_f);
    let (lin, ang) = match rf {
        ReferenceFrame::LocalWorldAligned => (lin, col.ang),
        ReferenceFrame::Local => (r_f.tr_mul(&lin), r_f.tr_mul(&col.ang)),
    };
    let mut c = out.column_mut(k);
    c[0] = lin.x;
    c[1] = lin.y;
    c[2] = lin.z;
    c[3] = ang.x;
    c[4] = ang.y;
    c[5] = ang.z;
}

/// The 6 × nv Jacobian of `frame`, from `data.j` and placements computed by
/// [`compute_joint_jacobians`] (or [`crate::all_terms::compute_all_terms`]).
/// `J v` is the frame's velocity in `rf`. Columns outside the frame's support are zero.
pub fn frame_jacobian(
    model: &Model,
    data: &Data,
    frame: usize,
    rf: ReferenceFrame,
    out: &mut Matrix6xX<f64>,
) -> Result<(), ModelError> {
    check_frame(model, frame)?;
    check_len("jacobian columns", out.ncols(), model.nv)?;
    let f = &model.frames[frame];
    let o_m_f = data.o_m_i[f.body].mul(&f.placement);
    out.fill(0.0);
    for &k in model.support(f.body) {
        write_column(out, k, &data.j[k], &o_m_f.trans, rf, &o_m_f.rot);
    }
    Ok(())
}

/// The frame Jacobian computed from `q` directly, visiting only the joints that support
/// the frame (cheaper than [`compute_joint_jacobians`] for one or two end effectors).
/// Leaves the placements of the supporting bodies in `data.o_m_i`.
pub fn compute_frame_jacobian(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    frame: usize,
    rf: ReferenceFrame,
    out: &mut Matrix6xX<f64>,
) -> Result<(), ModelError> {
    check_len("q", q.len(), model.nq)?;
    check_frame(model, frame)?;
    check_len("jacobian columns", out.ncols(), model.nv)?;
    let qs = q.as_slice();
    let f = &model.frames[frame];
    let chain = &model.support_bodies[f.body];
    out.fill(0.0);
    let cols = out.as_mut_slice();
    // Pass 1: placements and world-origin columns, written straight into `out`.
    let mut o_m_p = Se3::identity();
    for &i in chain {
        let body = &model.bodies[i];
        let li = joint_placement(body, qs);
        let o_m_i = if body.parent.is_some() {
            o_m_p.mul(&li)
        } else {
            li
        };
        data.li_m_i[i] = li;
        data.o_m_i[i] = o_m_i;
        world_columns(body, &o_m_i, |k, m| {
            let c = &mut cols[6 * k..6 * k + 6];
            c[..3].copy_from_slice(m.lin.as_slice());
            c[3..].copy_from_slice(m.ang.as_slice());
        });
        o_m_p = o_m_i;
    }
    // Pass 2: move the columns to the frame origin (and into frame axes for Local).
    let o_m_f = o_m_p.mul(&f.placement);
    let p = o_m_f.trans;
    let r = o_m_f.rot;
    for &k in model.support(f.body) {
        let c = &mut cols[6 * k..6 * k + 6];
        let ang = Vector3::new(c[3], c[4], c[5]);
        let lin = Vector3::new(c[0], c[1], c[2]) + ang.cross(&p);
        let (lin, ang) = match rf {
            ReferenceFrame::LocalWorldAligned => (lin, ang),
            ReferenceFrame::Local => (r.tr_mul(&lin), r.tr_mul(&ang)),
        };
        c[..3].copy_from_slice(lin.as_slice());
        c[3..].copy_from_slice(ang.as_slice());
    }
    Ok(())
}
