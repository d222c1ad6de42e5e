//! Centroidal momentum matrix `A_g` and its bias `Ȧ_g v` (Orin and Goswami; Pinocchio's
//! `ccrba` and `computeCentroidalMapTimeVariation`). `h = A_g v` is
//! `[linear momentum; angular momentum about the CoM]` in world axes.

use crate::data::Data;
use crate::error::ModelError;
use crate::model::Model;
use crate::spatial::{Force, OriginInertia};
use nalgebra::{DVector, Vector6};

/// Subtree inertias about the world origin, from placements already in `data`.
pub(crate) fn composite_inertias(model: &Model, data: &mut Data) {
    for (i, body) in model.bodies.iter().enumerate() {
        data.o_ycrb[i] = OriginInertia::from_placed(&body.inertia, &data.o_m_i[i]);
    }
    for i in (1..model.bodies.len()).rev() {
        if let Some(p) = model.bodies[i].parent {
            let y = data.o_ycrb[i];
            data.o_ycrb[p].add_assign(&y);
        }
    }
}

/// `A_g`, `data.com` and `data.jcom` from composite inertias and Jacobian columns already in `data`.
pub(crate) fn fill_centroidal_map(model: &Model, data: &mut Data) {
    let total = data.o_ycrb[0];
    let com = total.com();
    data.com = com;
    let inv_m = 1.0 / total.mass;
    for k in 0..model.nv {
        let b = model.v_body[k];
        let f = data.o_ycrb[b].mul_motion(&data.j[k]);
        let ang = f.ang - com.cross(&f.lin);
        let mut c = data.ag.column_mut(k);
        c[0] = f.lin.x;
        c[1] = f.lin.y;
        c[2] = f.lin.z;
        c[3] = ang.x;
        c[4] = ang.y;
        c[5] = ang.z;
        let mut jc = data.jcom.column_mut(k);
        jc[0] = f.lin.x * inv_m;
        jc[1] = f.lin.y * inv_m;
        jc[2] = f.lin.z * inv_m;
    }
}

/// `ḣ` with `v̇ = 0`: the rate of change of the centroidal momentum from the body
/// velocities and bias accelerations already in `data` (forward kinematics with `a = None`).
pub(crate) fn momentum_bias(model: &Model, data: &Data) -> Vector6<f64> {
    let mut sum = Force::zero();
    for (i, body) in model.bodies.iter().enumerate() {
        let y = &body.inertia;
        let v = &data.v[i];
        let f = y.mul_motion(&data.a[i]) + v.cross_force(&y.mul_motion(v));
        sum += data.o_m_i[i].act_force(&f);
    }
    let ang = sum.ang - data.com.cross(&sum.lin);
    Vector6::new(sum.lin.x, sum.lin.y, sum.lin.z, ang.x, ang.y, ang.z)
}

/// `A_g(q)` (6 × nv); also fills `data.com` and the CoM Jacobian `data.jcom`.
pub fn centroidal_map<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
) -> Result<&'d nalgebra::Matrix6xX<f64>, ModelError> {
    crate::jacobian::compute_joint_jacobians(model, data, q)?;
    composite_inertias(model, data);
    fill_centroidal_map(model, data);
    Ok(&data.ag)
}

/// `A_g(q)` and `Ȧ_g(q, v) v` together, as the momentum QP needs them. Fills
/// `data.ag`, `data.dag_v`, `data.hg`, `data.com`, `data.vcom`, `data.jcom`, and leaves
/// body bias accelerations in `data.a` (usable by [`crate::jdot_v::frame_jdot_v`]).
pub fn centroidal_map_and_bias(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(), ModelError> {
    crate::kinematics::forward_kinematics_acceleration(model, data, q, v, None)?;
    crate::jacobian::fill_joint_jacobians(model, data);
    composite_inertias(model, data);
    fill_centroidal_map(model, data);
    finish_momentum(model, data, v);
    Ok(())
}

pub(crate) fn finish_momentum(model: &Model, data: &mut Data, v: &DVector<f64>) {
    data.hg = &data.ag * v;
    let m = data.o_ycrb[0].mass;
    data.vcom = data.hg.fixed_rows::<3>(0) / m;
    data.dag_v = momentum_bias(model, data);
}
