//! Ground truth per foot from the contact manifold (DESIGN §6): the true
//! contact polygon in the sole frame, the total normal force, and the
//! ground's wrench on the foot in the sole frame.

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::contact_polygon::convex_hull;
use crate::world::Contact;

/// Manifold points farther apart than this [m] are not touching.
pub const TOUCH_DISTANCE: f64 = 1e-4;

/// Per-foot truth, reused every tick (no allocation once warm).
#[derive(Clone, Debug, Default)]
pub struct FootTruth {
    pub sole_pose_world: Isometry3<f64>,
    pub normal_force: f64,
    /// Convex hull of the touching points, sole frame, counter-clockwise.
    pub polygon_sole: Vec<[f64; 2]>,
    /// Ground's force and torque on the foot about the sole origin, sole axes.
    pub force_sole: Vector3<f64>,
    pub torque_sole: Vector3<f64>,
    scratch: Vec<[f64; 2]>,
}

/// The sole frame of a foot whose link frame is `foot_world`.
pub fn sole_pose(foot_world: &Isometry3<f64>, sole_z_in_foot: f64) -> Isometry3<f64> {
    foot_world * Translation3::new(0.0, 0.0, sole_z_in_foot)
}

impl FootTruth {
    /// Recomputes from this step's contacts of robot link `link`.
    pub fn update(&mut self, contacts: &[Contact], link: i32, sole_world: &Isometry3<f64>) {
        self.sole_pose_world = *sole_world;
        self.normal_force = 0.0;
        self.force_sole = Vector3::zeros();
        self.torque_sole = Vector3::zeros();
        self.scratch.clear();
        let world_to_sole = sole_world.inverse();
        for c in contacts.iter().filter(|c| c.link == link) {
            let p_sole = world_to_sole * nalgebra::Point3::from(c.position_world);
            let f_world = Vector3::from(c.normal_world) * c.normal_force
                + Vector3::from(c.friction_force_world);
            let f_sole = world_to_sole.rotation * f_world;
            self.force_sole += f_sole;
            self.torque_sole += p_sole.coords.cross(&f_sole);
            if c.distance <= TOUCH_DISTANCE && c.normal_force > 0.0 {
                self.normal_force += c.normal_force;
                self.scratch.push([p_sole.x, p_sole.y]);
            }
        }
        convex_hull(&mut self.scratch, &mut self.polygon_sole);
    }
}
