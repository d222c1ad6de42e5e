//! Inverse dynamics after the QP (DESIGN §4): τ = M v̇ + h − Σ Jᵢᵀ fᵢ, over matrices so it
//! works with any model (M, the bias h = C(q,v)v + g(q), and each contact's Jacobian).
//! The floating-base rows of τ are returned too: they are ≈ 0 when v̇ and the forces are
//! consistent with the dynamics, which is a check on the whole chain.

use nalgebra::{DMatrix, DVector, Dim, Dyn, Matrix, RawStorage};

use super::error::{check_finite, WbcError};

/// One contact: its Jacobian (rows × nv, e.g. 3 for a point force, 6 for a wrench in the
/// Jacobian's frame convention) and the force or wrench it applies to the robot. Any
/// nalgebra matrix with nv columns works (`DMatrix`, the model crate's `Matrix6xX`).
pub struct ContactForce<'a, R: Dim, S: RawStorage<f64, R, Dyn>> {
    pub jacobian: &'a Matrix<f64, R, Dyn, S>,
    pub force: &'a [f64],
}

/// Writes τ (nv) = M v̇ + h − Σ Jᵀ f. Allocation free.
pub fn inverse_dynamics<R: Dim, S: RawStorage<f64, R, Dyn>>(
    mass_matrix: &DMatrix<f64>,
    bias: &DVector<f64>,
    vdot: &DVector<f64>,
    contacts: &[ContactForce<'_, R, S>],
    tau: &mut DVector<f64>,
) -> Result<(), WbcError> {
    let nv = vdot.len();
    for (what, expected, got) in [
        ("mass matrix rows", nv, mass_matrix.nrows()),
        ("mass matrix columns", nv, mass_matrix.ncols()),
        ("bias", nv, bias.len()),
        ("tau", nv, tau.len()),
    ] {
        if expected != got {
            return Err(WbcError::Dimension {
                what,
                expected,
                got,
            });
        }
    }
    for c in contacts {
        if c.jacobian.ncols() != nv {
            return Err(WbcError::Dimension {
                what: "contact jacobian columns",
                expected: nv,
                got: c.jacobian.ncols(),
            });
        }
        if c.jacobian.nrows() != c.force.len() {
            return Err(WbcError::Dimension {
                what: "contact force",
                expected: c.jacobian.nrows(),
                got: c.force.len(),
            });
        }
        check_finite("contact force", c.force.iter())?;
    }
    check_finite("vdot", vdot.iter())?;
    tau.copy_from(bias);
    tau.gemv(1.0, mass_matrix, vdot, 1.0);
    for c in contacts {
        for j in 0..nv {
            let col = c.jacobian.column(j);
            let mut s = 0.0;
            for (r, f) in c.force.iter().enumerate() {
                s += col[r] * f;
            }
            tau[j] -= s;
        }
    }
    check_finite("tau", tau.iter())
}
