//! Swing-foot trajectory: a minimum-jerk (quintic) blend from lift-off to touchdown
//! in position and orientation, plus a vertical bump of the swing height, so the foot
//! leaves and lands with zero velocity and acceleration.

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

#[derive(Clone, Copy, Debug)]
pub struct SwingTrajectory {
    start: Vector3<f64>,
    end: Vector3<f64>,
    start_orientation: UnitQuaternion<f64>,
    /// Rotation from start to end orientation, as a world-frame axis-angle vector.
    rotation: Vector3<f64>,
    duration: f64,
    height: f64,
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
        Self {
            start,
            end,
            start_orientation,
            rotation: delta.scaled_axis(),
            duration: duration.max(1e-3),
            height,
        }
    }

    pub fn duration(&self) -> f64 {
        self.duration
    }

    pub fn sample(&self, t: f64) -> SwingSample {
        let tau = t / self.duration;
        let (s, ds, dds) = min_jerk(tau);
        let (b, db, ddb) = bump(tau);
        let inv_t = 1.0 / self.duration;
        let up = Vector3::z() * self.height;
        let delta = self.end - self.start;
        let position = self.start + delta * s + up * b;
        let velocity = (delta * ds + up * db) * inv_t;
        let acceleration = (delta * dds + up * ddb) * (inv_t * inv_t);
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
        // mid-swing clears the straight line by the swing height
        let mid = tr.sample(0.3);
        assert!((mid.position.z - (0.025 + 0.1)).abs() < 1e-12);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let tr = traj();
        let h = 1e-6;
        for k in 1..12 {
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
