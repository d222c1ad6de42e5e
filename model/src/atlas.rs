//! The project's Atlas: the embedded model file and the constants other crates use
//! (joint order, limits, sole frames and foot contact points; DESIGN section 3).

use crate::model::{BaseKind, JointLimits, Model};
use crate::urdf::{load_urdf_str, UrdfError};
use nalgebra::Vector3;

/// The project's Atlas URDF (models/atlas/atlas.urdf, generated from atlas.toml).
pub const URDF: &str = include_str!("../../models/atlas/atlas.urdf");

pub const NUM_JOINTS: usize = 30;

/// The 30 joints in configuration order (`q[7..]`, `v[6..]`), DESIGN section 3.
pub const JOINT_NAMES: [&str; NUM_JOINTS] = [
    "back_bkz",
    "back_bky",
    "back_bkx",
    "l_arm_shz",
    "l_arm_shx",
    "l_arm_ely",
    "l_arm_elx",
    "l_arm_wry",
    "l_arm_wrx",
    "l_arm_wry2",
    "neck_ry",
    "r_arm_shz",
    "r_arm_shx",
    "r_arm_ely",
    "r_arm_elx",
    "r_arm_wry",
    "r_arm_wrx",
    "r_arm_wry2",
    "l_leg_hpz",
    "l_leg_hpx",
    "l_leg_hpy",
    "l_leg_kny",
    "l_leg_aky",
    "l_leg_akx",
    "r_leg_hpz",
    "r_leg_hpx",
    "r_leg_hpy",
    "r_leg_kny",
    "r_leg_aky",
    "r_leg_akx",
];

/// The sole plane in the `*_foot` (ankle) frame: `z = SOLE_Z_IN_FOOT`.
pub const SOLE_Z_IN_FOOT: f64 = -0.074119;

/// The four foot contact points in the sole frame (x forward, y left, z = 0),
/// counter-clockwise from above: toe left, heel left, heel right, toe right.
pub const CONTACT_POINTS_SOLE: [[f64; 3]; 4] = [
    [0.1725, 0.04, 0.0],
    [-0.0905, 0.0669435, 0.0],
    [-0.0905, -0.0669435, 0.0],
    [0.1725, -0.04, 0.0],
];

/// Names of the contact-point frames, `"{l,r}_sole_" + name`, in the order above.
pub const CONTACT_POINT_NAMES: [&str; 4] = ["toe_left", "heel_left", "heel_right", "toe_right"];

/// Foot collision boxes in the ankle frame: (size, centre). Main box, then toe box.
pub const FOOT_BOXES: [([f64; 3], [f64; 3]); 2] = [
    ([0.227, 0.133887, 0.05], [0.023, 0.0, -0.049119]),
    ([0.1, 0.08, 0.02], [0.1225, 0.0, -0.0641]),
];

/// Coulomb friction coefficient of the feet (DESIGN section 3).
pub const FRICTION: f64 = 0.8;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// The ankle frame (`l_foot`, `r_foot`): the Pinocchio body frame of `*_leg_akx`.
    pub fn foot_frame(self) -> &'static str {
        match self {
            Side::Left => "l_foot",
            Side::Right => "r_foot",
        }
    }

    /// The sole frame (`l_sole`, `r_sole`).
    pub fn sole_frame(self) -> &'static str {
        match self {
            Side::Left => "l_sole",
            Side::Right => "r_sole",
        }
    }

    pub fn opposite(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
}

/// Contact points in the sole frame as vectors.
pub fn contact_points_sole() -> [Vector3<f64>; 4] {
    CONTACT_POINTS_SOLE.map(Vector3::from)
}

/// The floating-base Atlas model from the embedded URDF.
pub fn model() -> Result<Model, UrdfError> {
    load_urdf_str(URDF, BaseKind::Floating)
}

/// Limits of the 30 joints in [`JOINT_NAMES`] order: position, velocity, effort, damping.
pub fn joint_limits(model: &Model) -> Vec<JointLimits> {
    JOINT_NAMES
        .iter()
        .filter_map(|n| model.body_of_joint(n).map(|b| model.bodies[b].limits))
        .collect()
}
