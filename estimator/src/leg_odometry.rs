//! Leg odometry: pelvis velocity and position from the feet in contact, through
//! the leg kinematics, assuming a foot in contact does not slide.
//!
//! - Velocity: the point of the foot under its CoP is at rest, so
//!   `v_pelvis = -ω × (R r_cop) - R (J_v q̇ + J_ω q̇ × r_cop/sole)`. Using the CoP
//!   rather than the sole origin keeps this right when the foot rolls about an
//!   edge (partial footholds): points on the line of rotation stay still.
//! - Position: the sole origin is anchored in world when the foot lands and
//!   re-anchored whenever the foot rotates (then no position is measured). A new
//!   anchor is the mean of its first ticks: laid from one tick, it took that tick's
//!   joint noise and the position estimate's wobble for good. (Kept through a roll
//!   about a line through it, an anchor made `lines-unknown` worse: README, session
//!   31.)

use nalgebra::{Matrix3, Vector3, Vector6};

use crate::kinematics::SoleKinematics;

/// What one stance foot says about the pelvis.
#[derive(Debug, Clone, Copy, Default)]
pub struct FootMeasurement {
    pub pelvis_velocity_world: Vector3<f64>,
    /// `None` when the foot is not anchored (laying a new anchor, or rolling).
    pub pelvis_position_world: Option<Vector3<f64>>,
    /// Foot angular velocity in world [rad/s].
    pub foot_angular_velocity_world: Vector3<f64>,
}

/// An anchor being laid: the sum of the sole origin's world positions so far.
#[derive(Debug, Clone, Copy)]
struct Laying {
    sum_world: Vector3<f64>,
    ticks: u32,
}

/// Per-foot anchor memory.
#[derive(Debug, Clone, Copy, Default)]
pub struct LegOdometry {
    /// Sole origin in world while anchored.
    pub anchor_world: [Option<Vector3<f64>>; 2],
    /// Maximum foot angular rate for the anchor to hold [rad/s].
    pub anchor_max_foot_rate_rad_s: f64,
    /// Ticks averaged into a new anchor before it measures.
    pub lay_ticks: u32,
    laying: [Option<Laying>; 2],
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
    /// Anchors laid in one tick.
    pub fn new(anchor_max_foot_rate_rad_s: f64) -> Self {
        Self {
            anchor_world: [None; 2],
            anchor_max_foot_rate_rad_s,
            lay_ticks: 1,
            laying: [None; 2],
        }
    }

    /// Lay each anchor from the mean of `ticks` ticks (at least 1).
    pub fn with_lay_ticks(mut self, ticks: u32) -> Self {
        self.lay_ticks = ticks.max(1);
        self
    }

    pub fn release(&mut self, side: usize) {
        self.anchor_world[side] = None;
        self.laying[side] = None;
    }

    pub fn release_all(&mut self) {
        for side in 0..2 {
            self.release(side);
        }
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
                self.release(side);
                None
            } else if let Some(anchor) = self.anchor_world[side] {
                Some(anchor - sole_offset_world)
            } else {
                let l = self.laying[side].get_or_insert(Laying {
                    sum_world: Vector3::zeros(),
                    ticks: 0,
                });
                l.sum_world += p_pelvis_world + sole_offset_world;
                l.ticks += 1;
                if l.ticks >= self.lay_ticks {
                    self.anchor_world[side] = Some(l.sum_world / f64::from(l.ticks));
                    self.laying[side] = None;
                }
                None
            };
        FootMeasurement {
            pelvis_velocity_world,
            pelvis_position_world,
            foot_angular_velocity_world,
        }
    }
}
