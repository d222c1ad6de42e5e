//! Geometric foot rotation detection (paper §III): the foot plane tilted by more than a
//! threshold against the ground plane; the line of rotation is where the two planes
//! meet, through the measured CoP. The ground normal is the terrain's when it is known,
//! world up otherwise (IHMC hard-coded flat ground).

use super::line_of_rotation::LineOfRotation;
use nalgebra::{UnitQuaternion, Vector2, Vector3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeometricDetectorSettings {
    /// Tilt between the foot and ground planes that counts as rotation [rad] (~10°).
    pub angle_threshold: f64,
}

impl Default for GeometricDetectorSettings {
    fn default() -> Self {
        Self {
            angle_threshold: 10f64.to_radians(),
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct GeometricRotationDetector {
    pub settings: GeometricDetectorSettings,
}

impl GeometricRotationDetector {
    pub fn new(settings: GeometricDetectorSettings) -> Self {
        Self { settings }
    }

    /// The tilt angle [rad] and, above the threshold, the line of rotation (sole frame).
    pub fn update(
        &self,
        sole_orientation: &UnitQuaternion<f64>,
        ground_normal_world: &Vector3<f64>,
        cop_sole: &Vector2<f64>,
    ) -> (f64, Option<LineOfRotation>) {
        let n = ground_normal_world
            .try_normalize(1e-12)
            .unwrap_or_else(Vector3::z);
        // The ground normal seen from the sole frame; the sole normal is +z there.
        let n_sole = sole_orientation.inverse() * n;
        let angle = n_sole.z.clamp(-1.0, 1.0).acos();
        if angle < self.settings.angle_threshold || !cop_sole.iter().all(|v| v.is_finite()) {
            return (angle, None);
        }
        // Intersection direction of the planes: z_sole × n, which lies in the sole plane.
        let dir = Vector3::z().cross(&n_sole);
        let line = dir.xy().try_normalize(1e-9).map(|d| LineOfRotation {
            point: *cop_sole,
            direction: d,
        });
        (angle, line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tilt_about_the_sole_x_axis_gives_a_line_along_x() {
        let det = GeometricRotationDetector::new(GeometricDetectorSettings::default());
        let q = UnitQuaternion::from_euler_angles(0.3, 0.0, 0.0);
        let (angle, line) = det.update(&q, &Vector3::z(), &Vector2::new(0.0, 0.01));
        assert!((angle - 0.3).abs() < 1e-12);
        let line = line.unwrap();
        assert!(line.direction.x.abs() > 0.999);
        let (_, none) = det.update(
            &UnitQuaternion::from_euler_angles(0.1, 0.0, 0.0),
            &Vector3::z(),
            &Vector2::zeros(),
        );
        assert!(none.is_none());
    }

    #[test]
    fn a_known_sloped_ground_is_not_rotation() {
        let det = GeometricRotationDetector::new(GeometricDetectorSettings::default());
        let slope = UnitQuaternion::from_euler_angles(0.0, 0.4, 0.0);
        let (angle, line) = det.update(&slope, &(slope * Vector3::z()), &Vector2::zeros());
        assert!(angle < 1e-9 && line.is_none());
    }
}
