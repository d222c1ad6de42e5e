//! Leg odometry: pelvis velocity and position from the feet in contact, through
//! the leg kinematics, assuming a foot in contact does not slide.
//!
//! - Velocity: the point of the foot under its CoP is at rest, so
//!   `v_pelvis = -ω × (R r_cop) - R (J_v q̇ + J_ω q̇ × r_cop/sole)`. Using the CoP
//!   rather than the sole origin keeps this right when the foot rolls about an
//!   edge (partial footholds): points on the line of rotation stay still.
//! - Position: the sole origin is anchored in world when the foot lands and
//!   re-anchored whenever the foot rotates (then no position is measured).

use nalgebra::{Matrix3, Vector3, Vector6};

use crate::kinematics::SoleKinematics;

/// What one stance foot says about the pelvis.
#[derive(Debug, Clone, Copy, Default)]
pub struct FootMeasurement {
    pub pelvis_velocity_world: Vector3<f64>,
    /// `None` when the foot is rotating, i.e. not a fixed anchor.
    pub pelvis_position_world: Option<Vector3<f64>>,
    /// Foot angular velocity in world [rad/s].
    pub foot_angular_velocity_world: Vector3<f64>,
}

/// Per-foot anchor memory.
#[derive(Debug, Clone, Copy, Default)]
pub struct LegOdometry {
    /// Sole origin in world while anchored.
    pub anchor_world: [Option<Vector3<f64>>; 2],
    /// Maximum foot angular rate for the anchor to hold [rad/s].
    pub anchor_max_foot_rate_rad_s: f64,
}

/// Inputs of one foot for one tick.
pub struct FootInput<'a> {
    pub sole: &'a SoleKinematics,
    /// The leg's six joint velocities [rad/s].
    pub qd_leg: &'a [f64; 6],
    /// CoP in the sole frame (sole origin if unknown).
    pub cop_sole: [f64; 2],
}

impl LegOdometry {
    pub fn new(anchor_max_foot_rate_rad_s: f64) -> Self {
        Self {
            anchor_world: [None; 2],
            anchor_max_foot_rate_rad_s,
        }
    }

    pub fn release(&mut self, side: usize) {
        self.anchor_world[side] = None;
    }

    pub fn release_all(&mut self) {
        self.anchor_world = [None; 2];
    }

    /// Measurement of the pelvis from foot `side` in contact.
    ///
    /// `world_r_pelvis`, `omega_world` are the pelvis orientation and angular
    /// velocity; `p_pelvis_world` the current position estimate (used to lay a
    /// new anchor).
    pub fn measure(
        &mut self,
        side: usize,
        foot: &FootInput<'_>,
        world_r_pelvis: &Matrix3<f64>,
        omega_world: &Vector3<f64>,
        p_pelvis_world: &Vector3<f64>,
    ) -> FootMeasurement {
        let qd = Vector6::from_column_slice(foot.qd_leg);
        let twist_rel_pelvis = foot.sole.jacobian_pelvis * qd;
        let v_sole_rel = twist_rel_pelvis.fixed_rows::<3>(0).into_owned();
        let w_foot_rel = twist_rel_pelvis.fixed_rows::<3>(3).into_owned();
        let sole_r = foot.sole.pelvis_t_sole.rotation;
        let sole_p = foot.sole.pelvis_t_sole.translation.vector;
        let cop_offset_pelvis = sole_r * Vector3::new(foot.cop_sole[0], foot.cop_sole[1], 0.0);
        let r_cop_pelvis = sole_p + cop_offset_pelvis;
        let v_cop_rel_pelvis = v_sole_rel + w_foot_rel.cross(&cop_offset_pelvis);
        let pelvis_velocity_world = -omega_world.cross(&(world_r_pelvis * r_cop_pelvis))
            - world_r_pelvis * v_cop_rel_pelvis;
        let foot_angular_velocity_world = omega_world + world_r_pelvis * w_foot_rel;

        let sole_offset_world = world_r_pelvis * sole_p;
        let pelvis_position_world =
            if foot_angular_velocity_world.norm() > self.anchor_max_foot_rate_rad_s {
                // Rolling foot: the sole origin moves; lay the anchor afresh later.
                self.anchor_world[side] = None;
                None
            } else {
                match self.anchor_world[side] {
                    Some(anchor) => Some(anchor - sole_offset_world),
                    None => {
                        self.anchor_world[side] = Some(p_pelvis_world + sole_offset_world);
                        None
                    }
                }
            };
        FootMeasurement {
            pelvis_velocity_world,
            pelvis_position_world,
            foot_angular_velocity_world,
        }
    }
}
