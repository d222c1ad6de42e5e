//! What the estimator needs from the robot model: each sole frame in the pelvis
//! frame and its Jacobian with respect to that leg's joints. The trait keeps the
//! core independent of how the model computes it (the `model` crate in the
//! product, an independent chain in tests).

use nalgebra::{Isometry3, Matrix6};

/// Joints carried by ATLAS_STATE, in the URDF order of DESIGN §3.
pub const NUM_JOINTS: usize = 30;

/// `[LEFT, RIGHT]`, as in the foothold messages.
pub const LEFT: usize = 0;
pub const RIGHT: usize = 1;

/// One sole's placement and velocity map, relative to the pelvis.
#[derive(Debug, Clone, Copy)]
pub struct SoleKinematics {
    /// `pelvis_T_sole`.
    pub pelvis_t_sole: Isometry3<f64>,
    /// Rows 0..3: linear velocity of the sole origin, rows 3..6: angular velocity
    /// of the foot, both relative to the pelvis and in pelvis axes, per unit
    /// velocity of the leg's six joints (in [`LegKinematics::leg_joints`] order).
    pub jacobian_pelvis: Matrix6<f64>,
}

impl Default for SoleKinematics {
    fn default() -> Self {
        Self {
            pelvis_t_sole: Isometry3::identity(),
            jacobian_pelvis: Matrix6::zeros(),
        }
    }
}

/// Leg forward kinematics. `&mut self` lets an implementation keep its
/// per-tick workspace inside, so `soles` need not allocate.
pub trait LegKinematics {
    /// Indices into the 30 ATLAS_STATE joints of each leg's six joints, from
    /// hip to ankle, `[LEFT, RIGHT]`.
    fn leg_joints(&self) -> [[usize; 6]; 2];

    /// Both soles for the joint positions `q` (URDF order).
    fn soles(&mut self, q: &[f64; NUM_JOINTS], out: &mut [SoleKinematics; 2]);
}
