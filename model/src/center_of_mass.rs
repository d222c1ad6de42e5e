//! Centre of mass, its velocity and its Jacobian (Pinocchio's `centerOfMass`, `jacobianCenterOfMass`).

use crate::data::Data;
use crate::error::ModelError;
use crate::model::Model;
use nalgebra::{DVector, Matrix3xX, Vector3};

/// World CoM for `q` (runs forward kinematics); also stored in `data.com`.
pub fn center_of_mass(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
) -> Result<Vector3<f64>, ModelError> {
    crate::kinematics::forward_kinematics(model, data, q)?;
    let mut acc = Vector3::zeros();
    let mut mass = 0.0;
    for (i, body) in model.bodies.iter().enumerate() {
        let y = &body.inertia;
        acc += data.o_m_i[i].act_point(&y.lever) * y.mass;
        mass += y.mass;
    }
    data.com = acc / mass;
    Ok(data.com)
}

/// World CoM and its world velocity for `(q, v)`; stored in `data.com`, `data.vcom`.
pub fn center_of_mass_velocity(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(Vector3<f64>, Vector3<f64>), ModelError> {
    crate::kinematics::forward_kinematics_velocity(model, data, q, v)?;
    let mut acc = Vector3::zeros();
    let mut vel = Vector3::zeros();
    let mut mass = 0.0;
    for (i, body) in model.bodies.iter().enumerate() {
        let y = &body.inertia;
        let m = &data.o_m_i[i];
        acc += m.act_point(&y.lever) * y.mass;
        let vi = &data.v[i];
        vel += m.rot * (vi.lin + vi.ang.cross(&y.lever)) * y.mass;
        mass += y.mass;
    }
    data.com = acc / mass;
    data.vcom = vel / mass;
    Ok((data.com, data.vcom))
}

/// The 3 × nv CoM Jacobian (world axes), `ċ = J_com v`; stored in `data.jcom`.
/// Runs the centroidal map, whose linear rows are `m J_com`.
pub fn com_jacobian<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
) -> Result<&'d Matrix3xX<f64>, ModelError> {
    crate::centroidal::centroidal_map(model, data, q)?;
    Ok(&data.jcom)
}
