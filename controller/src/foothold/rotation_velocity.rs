//! Velocity-based foot rotation detection (paper §III): the sole-plane angular velocity,
//! low-pass filtered, exceeds a threshold while the line of rotation stays stable. The
//! line passes through the measured CoP along ω.

use super::line_of_rotation::LineOfRotation;
use nalgebra::{UnitQuaternion, Vector2, Vector3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityDetectorSettings {
    /// Low-pass break frequency for ω [Hz] (~16).
    pub filter_hz: f64,
    /// Rotation speed that counts as rotating [rad/s] (~0.5).
    pub omega_threshold: f64,
    /// The line direction may change at most this much per tick to count as stable [rad].
    pub max_direction_change: f64,
    /// Ticks the line must stay stable.
    pub stable_ticks: u32,
}

impl Default for VelocityDetectorSettings {
    fn default() -> Self {
        Self {
            filter_hz: 16.0,
            omega_threshold: 0.5,
            max_direction_change: 0.05,
            stable_ticks: 5,
        }
    }
}

#[derive(Clone, Debug)]
pub struct VelocityRotationDetector {
    settings: VelocityDetectorSettings,
    omega_sole: Vector2<f64>,
    last_direction: Option<Vector2<f64>>,
    stable: u32,
}

impl VelocityRotationDetector {
    pub fn new(settings: VelocityDetectorSettings) -> Self {
        Self {
            settings,
            omega_sole: Vector2::zeros(),
            last_direction: None,
            stable: 0,
        }
    }

    pub fn reset(&mut self) {
        self.omega_sole = Vector2::zeros();
        self.last_direction = None;
        self.stable = 0;
    }

    /// Filtered sole-plane angular velocity (sole frame) [rad/s].
    pub fn filtered_omega(&self) -> Vector2<f64> {
        self.omega_sole
    }

    /// Update with the foot's angular velocity in world axes and the sole orientation;
    /// returns the line of rotation when the foot is rotating.
    pub fn update(
        &mut self,
        dt: f64,
        omega_world: &Vector3<f64>,
        sole_orientation: &UnitQuaternion<f64>,
        cop_sole: &Vector2<f64>,
    ) -> Option<LineOfRotation> {
        if !(omega_world.iter().all(|v| v.is_finite()) && cop_sole.iter().all(|v| v.is_finite())) {
            return None;
        }
        let w = sole_orientation.inverse() * omega_world;
        let a = {
            let k = 2.0 * std::f64::consts::PI * self.settings.filter_hz * dt;
            k / (1.0 + k)
        };
        self.omega_sole += (w.xy() - self.omega_sole) * a;
        let speed = self.omega_sole.norm();
        if speed < self.settings.omega_threshold {
            self.stable = 0;
            self.last_direction = None;
            return None;
        }
        let dir = self.omega_sole / speed;
        match self.last_direction {
            Some(prev)
                if prev.dot(&dir).clamp(-1.0, 1.0).acos() <= self.settings.max_direction_change =>
            {
                self.stable += 1
            }
            _ => self.stable = 0,
        }
        self.last_direction = Some(dir);
        (self.stable >= self.settings.stable_ticks).then_some(LineOfRotation {
            point: *cop_sole,
            direction: dir,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_rotation_is_detected_along_omega_through_the_cop() {
        let mut d = VelocityRotationDetector::new(VelocityDetectorSettings::default());
        let yaw = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5);
        // rotating about the sole's x axis at 1 rad/s, expressed in world
        let w_world = yaw * Vector3::new(1.0, 0.0, 0.0);
        let cop = Vector2::new(0.05, -0.02);
        let mut found = None;
        for _ in 0..200 {
            found = d.update(1e-3, &w_world, &yaw, &cop).or(found);
        }
        let line = found.expect("rotation detected");
        assert!((line.direction - Vector2::new(1.0, 0.0)).norm() < 1e-3);
        assert_eq!(line.point, cop);
    }

    #[test]
    fn slow_or_noisy_rotation_is_not() {
        let mut d = VelocityRotationDetector::new(VelocityDetectorSettings::default());
        let q = UnitQuaternion::identity();
        for _ in 0..200 {
            assert!(d
                .update(1e-3, &Vector3::new(0.3, 0.0, 5.0), &q, &Vector2::zeros())
                .is_none());
        }
        // a direction that flips every tick never stabilises
        for k in 0..200 {
            let s = if k % 2 == 0 { 1.0 } else { -1.0 };
            assert!(d
                .update(
                    1e-3,
                    &Vector3::new(3.0 * s, 3.0, 0.0),
                    &q,
                    &Vector2::zeros()
                )
                .is_none());
        }
    }
}
