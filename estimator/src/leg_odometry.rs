//! Leg odometry: pelvis velocity and position from the feet in contact, through
//! the leg kinematics, assuming a foot in contact does not slide.
//!
//! - Velocity: the point of the foot under its CoP is at rest, so
//!   `v_pelvis = -ω × (R r_cop) - R (J_v q̇ + J_ω q̇ × r_cop/sole)`. Using the CoP
//!   rather than the sole origin keeps this right when the foot rolls about an
//!   edge (partial footholds): points on the line of rotation stay still.
//! - Position: a point of the sole, the CoP where the anchor is laid, is anchored in
//!   world. It holds while the foot is still, and while the foot rolls about a line
//!   through it (a foot exploring a line rocks about it); a foot rolling about any
//!   other line lets it go, and it is laid afresh once the foot is still. Laid at the
//!   sole origin and let go at every roll, the anchors of two feet on stones both
//!   rocking left the position to the integrated velocity: 0.2 to 0.5 mm of drift per
//!   explored stone on `random-lines`.
//! - A new anchor is the mean of its first ticks: laid from one tick, it took that
//!   tick's joint noise and the position estimate's wobble for good.

use nalgebra::{Matrix3, Vector3, Vector6};

use crate::kinematics::SoleKinematics;

/// What one stance foot says about the pelvis.
#[derive(Debug, Clone, Copy, Default)]
pub struct FootMeasurement {
    pub pelvis_velocity_world: Vector3<f64>,
    /// `None` when the foot is not anchored (laying a new anchor, or rolling about a
    /// line away from it).
    pub pelvis_position_world: Option<Vector3<f64>>,
    /// Foot angular velocity in world [rad/s].
    pub foot_angular_velocity_world: Vector3<f64>,
}

/// A sole point fixed in world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    /// The point in the sole frame (z = 0).
    pub point_sole: Vector3<f64>,
    /// Where it is in world.
    pub world: Vector3<f64>,
}

/// An anchor being laid: its sole point, and the sum of its world positions so far.
#[derive(Debug, Clone, Copy)]
struct Laying {
    point_sole: Vector3<f64>,
    sum_world: Vector3<f64>,
    ticks: u32,
}

/// Per-foot anchor memory.
#[derive(Debug, Clone, Copy, Default)]
pub struct LegOdometry {
    pub anchors: [Option<Anchor>; 2],
    /// A foot turning faster than this is rolling [rad/s].
    pub anchor_max_foot_rate_rad_s: f64,
    /// A rolling foot keeps its anchor when the anchor is this close to the line of
    /// rotation through the CoP [m].
    pub axis_tolerance_m: f64,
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
    /// Anchors laid in one tick, let go at any roll.
    pub fn new(anchor_max_foot_rate_rad_s: f64) -> Self {
        Self {
            anchors: [None; 2],
            anchor_max_foot_rate_rad_s,
            axis_tolerance_m: 0.0,
            lay_ticks: 1,
            laying: [None; 2],
        }
    }

    /// Lay each anchor from the mean of `ticks` ticks (at least 1).
    pub fn with_lay_ticks(mut self, ticks: u32) -> Self {
        self.lay_ticks = ticks.max(1);
        self
    }

    /// Keep an anchor through a roll about a line within `tolerance` of it.
    pub fn with_axis_tolerance(mut self, tolerance: f64) -> Self {
        self.axis_tolerance_m = tolerance;
        self
    }

    pub fn release(&mut self, side: usize) {
        self.anchors[side] = None;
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
        let cop_sole = Vector3::new(foot.cop_sole[0], foot.cop_sole[1], 0.0);
        let cop_offset_pelvis = sole_r * cop_sole;
        let r_cop_pelvis = sole_p + cop_offset_pelvis;
        let v_cop_rel_pelvis = v_sole_rel + w_foot_rel.cross(&cop_offset_pelvis);
        let pelvis_velocity_world = -omega_world.cross(&(world_r_pelvis * r_cop_pelvis))
            - world_r_pelvis * v_cop_rel_pelvis;
        let foot_angular_velocity_world = omega_world + world_r_pelvis * w_foot_rel;

        // A sole point relative to the pelvis, in world axes.
        let offset_world =
            |point_sole: &Vector3<f64>| world_r_pelvis * (sole_p + sole_r * point_sole);
        let rate = foot_angular_velocity_world.norm();
        let rolling = rate > self.anchor_max_foot_rate_rad_s;
        // Distance of a sole point from the line of rotation through the CoP.
        let off_axis = |point_sole: &Vector3<f64>| {
            let lever = world_r_pelvis * (sole_r * (point_sole - cop_sole));
            lever.cross(&(foot_angular_velocity_world / rate)).norm()
        };

        let pelvis_position_world = match self.anchors[side] {
            Some(a) if !rolling || off_axis(&a.point_sole) <= self.axis_tolerance_m => {
                Some(a.world - offset_world(&a.point_sole))
            }
            Some(_) => {
                self.release(side);
                None
            }
            None if rolling => {
                self.laying[side] = None;
                None
            }
            None => {
                let l = self.laying[side].get_or_insert(Laying {
                    point_sole: cop_sole,
                    sum_world: Vector3::zeros(),
                    ticks: 0,
                });
                l.sum_world += p_pelvis_world + offset_world(&l.point_sole);
                l.ticks += 1;
                if l.ticks >= self.lay_ticks {
                    self.anchors[side] = Some(Anchor {
                        point_sole: l.point_sole,
                        world: l.sum_world / f64::from(l.ticks),
                    });
                    self.laying[side] = None;
                }
                None
            }
        };
        FootMeasurement {
            pelvis_velocity_world,
            pelvis_position_world,
            foot_angular_velocity_world,
        }
    }
}
