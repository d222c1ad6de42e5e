//! Composite rigid-body algorithm: the joint-space inertia matrix `M(q)` (Featherstone;
//! Pinocchio's `crba`), computed in world coordinates: `M[j, k] = J_jᵀ Y_c(k) J_k` for
//! every `j` supporting `k`, with `Y_c` the subtree inertia of `k`'s body.

use crate::data::Data;
use crate::error::ModelError;
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// `M(q)` into `data.mass_matrix` (both triangles).
pub fn crba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
) -> Result<&'d DMatrix<f64>, ModelError> {
    crate::jacobian::compute_joint_jacobians(model, data, q)?;
    crate::centroidal::composite_inertias(model, data);
    fill_mass_matrix(model, data);
    Ok(&data.mass_matrix)
}

/// `M` from Jacobian columns and composite inertias already in `data`.
pub(crate) fn fill_mass_matrix(model: &Model, data: &mut Data) {
    let Data {
        j,
        o_ycrb,
        mass_matrix,
        ..
    } = data;
    for k in 0..model.nv {
        let b = model.v_body[k];
        let f = o_ycrb[b].mul_motion(&j[k]);
        for &jj in model.support_v[b].iter() {
            if jj > k {
                break;
            }
            let m = j[jj].dot(&f);
            mass_matrix[(jj, k)] = m;
            mass_matrix[(k, jj)] = m;
        }
    }
}
