//! Atlas facts the sim relies on (DESIGN §3).

use std::path::PathBuf;

/// The 30 joints in the contract's order (DESIGN §3), from the model crate.
pub use model::atlas::JOINT_NAMES;

/// ±0.001 rad joints with a 1e-4 kg m² hand: unstable under any PD, so built fixed.
pub const LOCKED_JOINTS: [&str; 2] = ["l_arm_wry2", "r_arm_wry2"];

/// Foot links, [LEFT, RIGHT].
pub const FOOT_LINKS: [&str; 2] = ["l_foot", "r_foot"];

/// The sole plane in the ankle (`*_foot`) frame [m].
pub const SOLE_Z_IN_FOOT: f64 = -0.074119;

/// Sole outline in the sole frame: the main collision box's bottom face,
/// x from heel to the main box's front, |y| ≤ half width [m].
pub const SOLE_MAIN_X: [f64; 2] = [-0.0905, 0.1365];
pub const SOLE_MAIN_HALF_WIDTH: f64 = 0.133887 / 2.0;

/// The URDF the sim loads: `$FOOTHOLD_ATLAS_URDF`, else the project's
/// `models/atlas/atlas.urdf`.
pub fn default_urdf_path() -> PathBuf {
    if let Some(p) = std::env::var_os("FOOTHOLD_ATLAS_URDF") {
        return PathBuf::from(p);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/atlas/atlas.urdf")
}

/// A standing posture with slightly bent knees and the arms down (joint name, rad).
pub const STAND_POSTURE: [(&str, f64); 8] = [
    ("l_leg_hpy", -0.15),
    ("l_leg_kny", 0.3),
    ("l_leg_aky", -0.15),
    ("r_leg_hpy", -0.15),
    ("r_leg_kny", 0.3),
    ("r_leg_aky", -0.15),
    ("l_arm_shx", -1.3),
    ("r_arm_shx", 1.3),
];
