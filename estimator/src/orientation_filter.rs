//! Pelvis orientation from the IMU: the IMU's orientation mapped into the pelvis
//! link frame, smoothed by a complementary filter that propagates with the gyro
//! and is pulled towards the IMU's own orientation at a fixed rate.

use nalgebra::{UnitQuaternion, Vector3};

/// The IMU frame to pelvis frame transform and the filter state.
#[derive(Debug, Clone)]
pub struct OrientationFilter {
    /// `pelvis_R_imu`.
    pub pelvis_r_imu: UnitQuaternion<f64>,
    /// Correction rate towards the measured orientation [1/s].
    pub correction_rate_hz: f64,
    /// The estimate, `world_R_pelvis`.
    pub world_r_pelvis: UnitQuaternion<f64>,
}

/// One IMU sample, in the IMU frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// `world_R_imu`, `[w, x, y, z]`.
    pub orientation_wxyz: [f64; 4],
    /// [rad/s], IMU frame.
    pub angular_velocity_imu: [f64; 3],
    /// Specific force [m/s^2], IMU frame (+g upwards at rest).
    pub linear_acceleration_imu: [f64; 3],
}

impl Default for ImuSample {
    fn default() -> Self {
        Self {
            orientation_wxyz: [1.0, 0.0, 0.0, 0.0],
            angular_velocity_imu: [0.0; 3],
            linear_acceleration_imu: [0.0; 3],
        }
    }
}

/// The IMU sample checked and mapped into the pelvis frame.
#[derive(Debug, Clone, Copy)]
pub struct ImuInPelvis {
    /// `world_R_pelvis` as the IMU reports it, if the quaternion is usable.
    pub world_r_pelvis: Option<UnitQuaternion<f64>>,
    /// Pelvis angular velocity in pelvis axes, if finite.
    pub angular_velocity_pelvis: Option<Vector3<f64>>,
    /// Specific force in pelvis axes, if finite.
    pub specific_force_pelvis: Option<Vector3<f64>>,
}

impl OrientationFilter {
    pub fn new(pelvis_r_imu: UnitQuaternion<f64>, correction_rate_hz: f64) -> Self {
        Self {
            pelvis_r_imu,
            correction_rate_hz,
            world_r_pelvis: UnitQuaternion::identity(),
        }
    }

    /// Validate an IMU sample and express it in the pelvis frame. A quaternion
    /// is usable when finite and of norm within 10% of one (it is renormalised).
    pub fn to_pelvis(&self, imu: &ImuSample) -> ImuInPelvis {
        let [w, x, y, z] = imu.orientation_wxyz;
        let qn = (w * w + x * x + y * y + z * z).sqrt();
        let world_r_pelvis = if qn.is_finite() && (qn - 1.0).abs() < 0.1 {
            let world_r_imu = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
                w / qn,
                x / qn,
                y / qn,
                z / qn,
            ));
            Some(world_r_imu * self.pelvis_r_imu.inverse())
        } else {
            None
        };
        let vec = |a: [f64; 3]| {
            let v = Vector3::from(a);
            v.iter()
                .all(|c| c.is_finite())
                .then(|| self.pelvis_r_imu * v)
        };
        ImuInPelvis {
            world_r_pelvis,
            angular_velocity_pelvis: vec(imu.angular_velocity_imu),
            specific_force_pelvis: vec(imu.linear_acceleration_imu),
        }
    }

    /// Start from the IMU's orientation.
    pub fn reset(&mut self, world_r_pelvis: UnitQuaternion<f64>) {
        self.world_r_pelvis = world_r_pelvis;
    }

    /// Propagate with the gyro (if present) and correct towards the measured
    /// orientation (if present). Returns the estimate.
    pub fn update(
        &mut self,
        dt: f64,
        measured: Option<UnitQuaternion<f64>>,
        angular_velocity_pelvis: Option<Vector3<f64>>,
    ) -> UnitQuaternion<f64> {
        if let Some(w) = angular_velocity_pelvis {
            self.world_r_pelvis *= UnitQuaternion::from_scaled_axis(w * dt);
        }
        if let Some(m) = measured {
            // Without a gyro there is nothing to smooth with: take the measurement.
            let alpha = if angular_velocity_pelvis.is_some() {
                1.0 - (-self.correction_rate_hz * dt).exp()
            } else {
                1.0
            };
            self.world_r_pelvis = self.world_r_pelvis.try_slerp(&m, alpha, 1e-12).unwrap_or(m);
        }
        self.world_r_pelvis.renormalize_fast();
        self.world_r_pelvis
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imu_frame_maps_into_pelvis_frame() {
        // IMU mounted yawed 90 deg in the pelvis; pelvis itself rolled 0.2 rad.
        let pelvis_r_imu = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let f = OrientationFilter::new(pelvis_r_imu, 5.0);
        let world_r_pelvis = UnitQuaternion::from_euler_angles(0.2, 0.0, 0.0);
        let world_r_imu = world_r_pelvis * pelvis_r_imu;
        let w_pelvis = Vector3::new(0.1, -0.3, 0.5);
        let w_imu = pelvis_r_imu.inverse() * w_pelvis;
        let q = world_r_imu.quaternion();
        let m = f.to_pelvis(&ImuSample {
            orientation_wxyz: [q.w, q.i, q.j, q.k],
            angular_velocity_imu: w_imu.into(),
            linear_acceleration_imu: [0.0, 0.0, 9.81],
        });
        assert!(m.world_r_pelvis.unwrap().angle_to(&world_r_pelvis) < 1e-12);
        assert!((m.angular_velocity_pelvis.unwrap() - w_pelvis).norm() < 1e-12);
    }

    #[test]
    fn bad_quaternions_are_refused() {
        let f = OrientationFilter::new(UnitQuaternion::identity(), 5.0);
        for q in [[0.0; 4], [f64::NAN, 0.0, 0.0, 1.0], [2.0, 0.0, 0.0, 0.0]] {
            let m = f.to_pelvis(&ImuSample {
                orientation_wxyz: q,
                ..Default::default()
            });
            assert!(m.world_r_pelvis.is_none(), "{q:?}");
        }
    }

    #[test]
    fn gyro_propagation_follows_constant_rate() {
        let mut f = OrientationFilter::new(UnitQuaternion::identity(), 0.0);
        let w = Vector3::new(0.0, 0.0, 0.5);
        for _ in 0..1000 {
            f.update(1e-3, None, Some(w));
        }
        let want = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5);
        assert!(f.world_r_pelvis.angle_to(&want) < 1e-9);
    }
}
