//! Everything a whole-body controller tick needs from one forward pass (Pinocchio's
//! `computeAllTerms`): placements, Jacobian columns, `M`, `h`, `g`, `A_g`, `Ȧ_g v`,
//! CoM, its velocity and Jacobian, and the bias accelerations for `J̇ v`.

use crate::data::Data;
use crate::error::ModelError;
use crate::model::{JointKind, Model};
use crate::rnea::minus_gravity;
use nalgebra::DVector;

/// Fill `data` for `(q, v)`. Afterwards use [`crate::jacobian::frame_jacobian`],
/// [`crate::jdot_v::frame_jdot_v`] and [`crate::frames::update_frame_placements`]
/// without recomputing anything. `data.tau` is left equal to `data.nle`.
pub fn compute_all_terms(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(), ModelError> {
    crate::kinematics::forward_kinematics_acceleration(model, data, q, v, None)?;
    crate::jacobian::fill_joint_jacobians(model, data);
    crate::centroidal::composite_inertias(model, data);
    crate::crba::fill_mass_matrix(model, data);
    crate::centroidal::fill_centroidal_map(model, data);
    crate::centroidal::finish_momentum(model, data, v);
    // Nonlinear effects and gravity torques share one backward pass: the gravity offset
    // seen in body i is oMi⁻¹(−g), added to the bias acceleration.
    let a_world = minus_gravity(model);
    let nb = model.bodies.len();
    for i in 0..nb {
        let y = &model.bodies[i].inertia;
        let ag = data.o_m_i[i].act_inv_motion(&a_world);
        let vi = data.v[i];
        let fg = y.mul_motion(&ag);
        let fb = y.mul_motion(&data.a[i]) + vi.cross_force(&y.mul_motion(&vi));
        // f: nonlinear effects wrench; aba_pa reused as the gravity-only wrench.
        data.f[i] = fb + fg;
        data.aba_pa[i] = fg.to_vector();
    }
    let nle = data.nle.as_mut_slice();
    let g = data.g.as_mut_slice();
    for i in (0..nb).rev() {
        let body = &model.bodies[i];
        let f = data.f[i];
        let fg = crate::spatial::Force::from_vector(&data.aba_pa[i]);
        match body.joint {
            JointKind::FreeFlyer => {
                let k = body.idx_v;
                nle[k..k + 3].copy_from_slice(f.lin.as_slice());
                nle[k + 3..k + 6].copy_from_slice(f.ang.as_slice());
                g[k..k + 3].copy_from_slice(fg.lin.as_slice());
                g[k + 3..k + 6].copy_from_slice(fg.ang.as_slice());
            }
            JointKind::Root => {}
            JointKind::Revolute { axis } => {
                nle[body.idx_v] = axis.dot(&f.ang);
                g[body.idx_v] = axis.dot(&fg.ang);
            }
            JointKind::Prismatic { axis } => {
                nle[body.idx_v] = axis.dot(&f.lin);
                g[body.idx_v] = axis.dot(&fg.lin);
            }
        }
        if let Some(p) = body.parent {
            let li = data.li_m_i[i];
            let fp = li.act_force(&f);
            data.f[p] += fp;
            let gp = li.act_force(&fg).to_vector();
            data.aba_pa[p] += gp;
        }
    }
    data.tau.copy_from(&data.nle);
    crate::frames::update_frame_placements(model, data);
    Ok(())
}
