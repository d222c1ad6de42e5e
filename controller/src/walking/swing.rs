//! Swing-foot trajectory: a minimum-jerk (quintic) blend from lift-off to touchdown
//! in position and orientation, plus a vertical bump of the swing height, so the foot
//! leaves and lands with zero velocity and acceleration. On a step up the foot rises
//! before it moves forward, and on a step down it moves forward before it descends, so
//! the toe or heel clears the edge of the higher surface.

use nalgebra::{UnitQuaternion, Vector3};

/// Desired sole pose and its derivatives at one instant (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingSample {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    pub angular_velocity: Vector3<f64>,
    pub angular_acceleration: Vector3<f64>,
}

/// Fraction of the swing over which the foot turns to its landing orientation.
pub const ORIENTATION_FRACTION: f64 = 0.7;

/// A height change beyond this makes a step up or down [m].
pub const STEP_HEIGHT_THRESHOLD: f64 = 0.02;
/// On a step up, the share of the swing spent rising before the foot moves forward
/// (mirrored on a step down: the foot stops moving forward that much before landing).
pub const LIFT_FRACTION: f64 = 0.15;
/// On a step up, the share of the swing over which the height change is made
/// (mirrored on a step down).
pub const RISE_FRACTION: f64 = 0.6;

#[derive(Clone, Copy, Debug)]
pub struct SwingTrajectory {
    start: Vector3<f64>,
    end: Vector3<f64>,
    start_orientation: UnitQuaternion<f64>,
    /// Rotation from start to end orientation, as a world-frame axis-angle vector.
    rotation: Vector3<f64>,
    duration: f64,
    height: f64,
    /// Phase windows [start, end] of the horizontal motion and of the height change.
    horizontal_window: [f64; 2],
    vertical_window: [f64; 2],
}

/// Minimum-jerk phase s(τ) = 10τ³ - 15τ⁴ + 6τ⁵ and its first two τ-derivatives.
fn min_jerk(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let (t2, t3) = (t * t, t * t * t);
    (
        10.0 * t3 - 15.0 * t3 * t + 6.0 * t3 * t2,
        30.0 * t2 - 60.0 * t3 + 30.0 * t3 * t,
        60.0 * t - 180.0 * t2 + 120.0 * t3,
    )
}

/// `min_jerk` run over the phase window [a, b] instead of [0, 1].
fn min_jerk_in(tau: f64, [a, b]: [f64; 2]) -> (f64, f64, f64) {
    let k = 1.0 / (b - a);
    let (s, ds, dds) = min_jerk((tau - a) * k);
    (s, ds * k, dds * k * k)
}

/// Bump b(τ) = 64 τ³ (1-τ)³, peak 1 at τ = 0.5, with zero velocity and acceleration at
/// both ends; and its first two τ-derivatives.
fn bump(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let u = 1.0 - t;
    (
        64.0 * t * t * t * u * u * u,
        192.0 * t * t * u * u * (u - t),
        384.0 * t * u * ((u - t) * (u - t) - t * u),
    )
}

impl SwingTrajectory {
    /// Lift off at `start`, touch down at `end` after `duration` [s], clearing the straight
    /// line between them by `height` [m] at mid-swing.
    pub fn new(
        start: Vector3<f64>,
        start_orientation: UnitQuaternion<f64>,
        end: Vector3<f64>,
        end_orientation: UnitQuaternion<f64>,
        duration: f64,
        height: f64,
    ) -> Self {
        let delta = end_orientation * start_orientation.inverse();
        let rise = end.z - start.z;
        let (horizontal_window, vertical_window) = if rise > STEP_HEIGHT_THRESHOLD {
            ([LIFT_FRACTION, 1.0], [0.0, RISE_FRACTION])
        } else if rise < -STEP_HEIGHT_THRESHOLD {
            ([0.0, 1.0 - LIFT_FRACTION], [1.0 - RISE_FRACTION, 1.0])
        } else {
            ([0.0, 1.0], [0.0, 1.0])
        };
        Self {
            start,
            end,
            start_orientation,
            rotation: delta.scaled_axis(),
            duration: duration.max(1e-3),
            height,
            horizontal_window,
            vertical_window,
        }
    }

    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The same swing, arriving over its landing spot `LIFT_FRACTION` of the swing before
    /// touchdown and coming straight down: for a post, where a foot still moving forward
    /// as it lands stops short of the target (3 to 4 cm on `point`).
    pub fn arriving_early(mut self) -> Self {
        self.horizontal_window[1] = self.horizontal_window[1].min(1.0 - LIFT_FRACTION);
        self
    }

    pub fn sample(&self, t: f64) -> SwingSample {
        let tau = t / self.duration;
        let (h, dh, ddh) = min_jerk_in(tau, self.horizontal_window);
        let (v, dv, ddv) = min_jerk_in(tau, self.vertical_window);
        let (b, db, ddb) = bump(tau);
        let inv_t = 1.0 / self.duration;
        let d = self.end - self.start;
        let (horizontal, vertical) = (Vector3::new(d.x, d.y, 0.0), Vector3::z() * d.z);
        let up = Vector3::z() * self.height;
        let position = self.start + horizontal * h + vertical * v + up * b;
        let velocity = (horizontal * dh + vertical * dv + up * db) * inv_t;
        let acceleration = (horizontal * ddh + vertical * ddv + up * ddb) * (inv_t * inv_t);
        // The foot turns over the first ORIENTATION_FRACTION of the swing, so that it
        // has its landing orientation before touchdown can be detected.
        let k = 1.0 / ORIENTATION_FRACTION;
        let (r, dr, ddr) = min_jerk(tau * k);
        let (dr, ddr) = (dr * k, ddr * k * k);
        let orientation =
            UnitQuaternion::from_scaled_axis(self.rotation * r) * self.start_orientation;
        SwingSample {
            position,
            velocity,
            acceleration,
            orientation,
            // A single fixed world axis: ω = θ̇ axis, ω̇ = θ̈ axis.
            angular_velocity: self.rotation * (dr * inv_t),
            angular_acceleration: self.rotation * (ddr * inv_t * inv_t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj() -> SwingTrajectory {
        SwingTrajectory::new(
            Vector3::new(0.0, 0.1, 0.0),
            UnitQuaternion::identity(),
            Vector3::new(0.3, 0.12, 0.05),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4),
            0.6,
            0.1,
        )
    }

    #[test]
    fn ends_match_and_are_at_rest() {
        let tr = traj();
        let a = tr.sample(0.0);
        let b = tr.sample(0.6);
        assert!((a.position - Vector3::new(0.0, 0.1, 0.0)).norm() < 1e-12);
        assert!((b.position - Vector3::new(0.3, 0.12, 0.05)).norm() < 1e-12);
        for s in [a, b] {
            assert!(s.velocity.norm() < 1e-12 && s.acceleration.norm() < 1e-9);
            assert!(s.angular_velocity.norm() < 1e-12);
        }
        assert!((b.orientation.euler_angles().2 - 0.4).abs() < 1e-12);
        // The turn is over by ORIENTATION_FRACTION of the swing, at rest.
        let turned = tr.sample(0.6 * ORIENTATION_FRACTION);
        assert!((turned.orientation.euler_angles().2 - 0.4).abs() < 1e-12);
        assert!(turned.angular_velocity.norm() < 1e-12);
    }

    #[test]
    fn an_early_arrival_is_over_the_target_before_it_comes_down() {
        let q = UnitQuaternion::identity();
        let end = Vector3::new(0.4, 0.0, 0.0);
        let tr = SwingTrajectory::new(Vector3::zeros(), q, end, q, 0.5, 0.1).arriving_early();
        let over = tr.sample(0.5 * (1.0 - LIFT_FRACTION));
        assert!((over.position.xy() - end.xy()).norm() < 1e-12);
        assert!(
            over.position.z > 0.01,
            "already down at {}",
            over.position.z
        );
        let landed = tr.sample(0.5);
        assert!((landed.position - end).norm() < 1e-12 && landed.velocity.norm() < 1e-12);
    }

    #[test]
    fn level_swing_clears_the_straight_line_by_the_swing_height() {
        let q = UnitQuaternion::identity();
        let tr = SwingTrajectory::new(
            Vector3::zeros(),
            q,
            Vector3::new(0.3, 0.0, 0.01),
            q,
            0.6,
            0.1,
        );
        let mid = tr.sample(0.3);
        assert!((mid.position.z - (0.005 + 0.1)).abs() < 1e-12);
        assert!((mid.position.x - 0.15).abs() < 1e-12);
    }

    /// A step up 6 cm onto a block whose face is 3 cm ahead of the toe: the toe must be
    /// above the block's top before it reaches the face, with room for tracking lag.
    #[test]
    fn step_up_rises_before_moving_forward_and_step_down_mirrors_it() {
        let q = UnitQuaternion::identity();
        let up = SwingTrajectory::new(
            Vector3::zeros(),
            q,
            Vector3::new(0.35, 0.0, 0.06),
            q,
            0.6,
            0.1,
        );
        let n = 600;
        let first_over = (0..=n)
            .map(|k| up.sample(0.6 * k as f64 / n as f64).position)
            .find(|p| p.x >= 0.03)
            .unwrap();
        assert!(
            first_over.z > 0.06 + 0.03,
            "toe at the face only {:.3} m up",
            first_over.z
        );
        let down = SwingTrajectory::new(
            Vector3::new(0.35, 0.0, 0.06),
            q,
            Vector3::zeros(),
            q,
            0.6,
            0.1,
        );
        for k in 0..=n {
            let t = 0.6 * k as f64 / n as f64;
            let (a, b) = (up.sample(t).position, down.sample(0.6 - t).position);
            assert!(
                (a - b).norm() < 1e-12,
                "the step down is not the step up reversed"
            );
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let tr = traj();
        let h = 1e-6;
        let q = UnitQuaternion::identity();
        let down = SwingTrajectory::new(
            Vector3::new(0.3, 0.0, 0.06),
            q,
            Vector3::zeros(),
            q,
            0.6,
            0.1,
        );
        for (tr, k) in (1..12).map(|k| (&tr, k)).chain((1..12).map(|k| (&down, k))) {
            let t = k as f64 * 0.05;
            let s = tr.sample(t);
            let (p, m) = (tr.sample(t + h), tr.sample(t - h));
            assert!(((p.position - m.position) / (2.0 * h) - s.velocity).norm() < 1e-6);
            assert!(((p.velocity - m.velocity) / (2.0 * h) - s.acceleration).norm() < 1e-4);
            let dq = p.orientation * m.orientation.inverse();
            assert!((dq.scaled_axis() / (2.0 * h) - s.angular_velocity).norm() < 1e-6);
        }
    }
}
