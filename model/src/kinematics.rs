//! Forward kinematics: body placements, velocities and accelerations (Pinocchio's
//! `forwardKinematics`). Velocities and accelerations are in body coordinates.

use crate::data::Data;
use crate::error::{check_len, ModelError};
use crate::model::{AxisKind, Body, JointKind, Model};
use crate::spatial::{Motion, Se3};
use nalgebra::{DVector, Matrix3, Vector3};

/// `liMi`: the placement of `body` in its parent body for configuration `q`.
#[inline]
pub(crate) fn joint_placement(body: &Body, q: &[f64]) -> Se3 {
    let i = body.idx_q;
    match body.joint {
        JointKind::FreeFlyer => Se3::from_translation_quaternion(
            Vector3::new(q[i], q[i + 1], q[i + 2]),
            q[i + 3],
            q[i + 4],
            q[i + 5],
            q[i + 6],
        ),
        JointKind::Root => body.placement,
        JointKind::Revolute { .. } => Se3::new(revolute_rotation(body, q[i]), body.placement.trans),
        JointKind::Prismatic { .. } => body.placement.mul(&body.joint.transform(q[i])),
    }
}

/// `P R_axis(q)` for a revolute joint with placement rotation `P`, mixing two of
/// `P`'s columns when the axis is a coordinate axis.
#[inline(always)]
fn revolute_rotation(body: &Body, q: f64) -> Matrix3<f64> {
    let p = &body.placement.rot;
    let mix = |sgn: f64, a: usize, b: usize| {
        let (s, c) = (q * sgn).sin_cos();
        let pa: Vector3<f64> = p.column(a).into();
        let pb: Vector3<f64> = p.column(b).into();
        let mut r = *p;
        r.set_column(a, &(pa * c + pb * s));
        r.set_column(b, &(pb * c - pa * s));
        r
    };
    match body.axis_kind {
        // R_x: columns 1, 2 rotate; R_y: columns 2, 0; R_z: columns 0, 1.
        AxisKind::X(sgn) => mix(sgn, 1, 2),
        AxisKind::Y(sgn) => mix(sgn, 2, 0),
        AxisKind::Z(sgn) => mix(sgn, 0, 1),
        AxisKind::General => p * body.joint.transform(q).rot,
    }
}

/// The joint's own motion `S q̇` (for the free-flyer, the base twist itself).
#[inline]
pub(crate) fn joint_motion(body: &Body, v: &[f64]) -> Motion {
    let i = body.idx_v;
    match body.joint {
        JointKind::FreeFlyer => Motion::new(
            Vector3::new(v[i], v[i + 1], v[i + 2]),
            Vector3::new(v[i + 3], v[i + 4], v[i + 5]),
        ),
        JointKind::Root => Motion::zero(),
        JointKind::Revolute { axis } => Motion::new(Vector3::zeros(), axis * v[i]),
        JointKind::Prismatic { axis } => Motion::new(axis * v[i], Vector3::zeros()),
    }
}

/// Body placements `liMi` and `oMi` for configuration `q`.
pub fn forward_kinematics(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<(), ModelError> {
    check_len("q", q.len(), model.nq)?;
    let q = q.as_slice();
    for (i, body) in model.bodies.iter().enumerate() {
        let li = joint_placement(body, q);
        data.li_m_i[i] = li;
        data.o_m_i[i] = match body.parent {
            Some(p) => data.o_m_i[p].mul(&li),
            None => li,
        };
    }
    Ok(())
}

/// Placements and body velocities `data.v` for `(q, v)`.
pub fn forward_kinematics_velocity(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(), ModelError> {
    check_len("q", q.len(), model.nq)?;
    check_len("v", v.len(), model.nv)?;
    let (q, v) = (q.as_slice(), v.as_slice());
    for (i, body) in model.bodies.iter().enumerate() {
        let li = joint_placement(body, q);
        data.li_m_i[i] = li;
        let vj = joint_motion(body, v);
        match body.parent {
            Some(p) => {
                data.o_m_i[i] = data.o_m_i[p].mul(&li);
                data.v[i] = li.act_inv_motion(&data.v[p]) + vj;
            }
            None => {
                data.o_m_i[i] = li;
                data.v[i] = vj;
            }
        }
    }
    Ok(())
}

/// Placements, velocities and spatial accelerations `data.a` (without gravity) for
/// `(q, v, a)`. With `a = None` the accelerations are the bias terms `J̇ v` of every body.
pub fn forward_kinematics_acceleration(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: Option<&DVector<f64>>,
) -> Result<(), ModelError> {
    check_len("q", q.len(), model.nq)?;
    check_len("v", v.len(), model.nv)?;
    if let Some(a) = a {
        check_len("a", a.len(), model.nv)?;
    }
    let (q, v) = (q.as_slice(), v.as_slice());
    let a = a.map(|a| a.as_slice());
    for (i, body) in model.bodies.iter().enumerate() {
        let li = joint_placement(body, q);
        data.li_m_i[i] = li;
        let vj = joint_motion(body, v);
        let aj = match a {
            Some(a) => joint_motion(body, a),
            None => Motion::zero(),
        };
        match body.parent {
            Some(p) => {
                data.o_m_i[i] = data.o_m_i[p].mul(&li);
                let vi = li.act_inv_motion(&data.v[p]) + vj;
                data.v[i] = vi;
                data.a[i] = li.act_inv_motion(&data.a[p]) + aj + vi.cross_motion(&vj);
            }
            None => {
                data.o_m_i[i] = li;
                data.v[i] = vj;
                data.a[i] = aj;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::JointLimits;
    use crate::spatial::Inertia;

    fn body(axis: Vector3<f64>) -> Body {
        let inf = f64::INFINITY;
        Body {
            name: "b".into(),
            joint_name: "j".into(),
            parent: Some(0),
            placement: Se3::from_xyz_rpy([0.1, 0.2, 0.3], [0.3, -0.4, 0.5]),
            joint: JointKind::Revolute { axis },
            limits: JointLimits {
                lower: -inf,
                upper: inf,
                velocity: inf,
                effort: inf,
                damping: 0.0,
                friction: 0.0,
            },
            inertia: Inertia::zero(),
            idx_q: 0,
            idx_v: 0,
            axis_kind: AxisKind::of(&axis),
        }
    }

    #[test]
    fn revolute_fast_paths_match_axis_angle() {
        let axes = [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
            Vector3::new(1.0, 2.0, -0.5).normalize(),
        ];
        for axis in axes {
            let b = body(axis);
            let q = 0.77;
            let got = joint_placement(&b, &[q]);
            let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), q);
            let want = b.placement.rot * r.matrix();
            assert!((got.rot - want).norm() < 1e-14, "axis {axis:?}");
            assert_eq!(got.trans, b.placement.trans);
        }
        assert_eq!(
            AxisKind::of(&Vector3::new(1.0, 2.0, -0.5).normalize()),
            AxisKind::General
        );
    }
}
