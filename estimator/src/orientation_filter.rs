//! Pelvis orientation from the IMU: the IMU's orientation mapped into the pelvis
//! link frame, smoothed by a complementary filter that propagates with the gyro
//! and is pulled towards the IMU's own orientation at a fixed rate. Right after a
//! reset the pull is the mean of the samples so far, until the fixed rate pulls harder:
//! started from one sample, the estimate kept that sample's noise for the filter's
//! time constant, and the feet anchored meanwhile kept it for the walk (1.5 mrad of
//! pitch, 1.3 mm of pelvis x on `random-lines` seed 3).
//!
//! The gyro's bias is estimated from the same pull (the integral term of a Mahony
//! filter) and taken off every rate the estimator uses. Leg odometry takes the pelvis
//! velocity through `ω × r` with `r` the leg, about 1 m, so the sim's default bias,
//! 5e-4 rad/s, made 0.45 mm/s of velocity error: the estimate ran 5 mm ahead in x
//! and 3 mm off in y by the end of a `random-lines` walk.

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
    /// Measurements taken since the last reset, the reset's own included.
    samples: u32,
    /// Gain of the bias estimate on the orientation error [1/s²]; 0 estimates none.
    pub bias_rate_hz2: f64,
    /// The gyro's estimated bias, pelvis axes [rad/s].
    pub gyro_bias_pelvis: Vector3<f64>,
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
            samples: 0,
            bias_rate_hz2: 0.0,
            gyro_bias_pelvis: Vector3::zeros(),
        }
    }

    /// Estimate the gyro's bias with gain `rate` [1/s²].
    pub fn with_bias_rate(mut self, rate: f64) -> Self {
        self.bias_rate_hz2 = rate;
        self
    }

    /// Validate an IMU sample and express it in the pelvis frame, the rate less the
    /// estimated bias. A quaternion is usable when finite and of norm within 10% of one
    /// (it is renormalised).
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
            angular_velocity_pelvis: vec(imu.angular_velocity_imu)
                .map(|w| w - self.gyro_bias_pelvis),
            specific_force_pelvis: vec(imu.linear_acceleration_imu),
        }
    }

    /// Start from the IMU's orientation; the bias estimate is the IMU's and is kept.
    pub fn reset(&mut self, world_r_pelvis: UnitQuaternion<f64>) {
        self.world_r_pelvis = world_r_pelvis;
        self.samples = 1;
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
            self.samples = self.samples.saturating_add(1);
            let alpha = if angular_velocity_pelvis.is_some() {
                let mean = 1.0 / f64::from(self.samples);
                let pull = 1.0 - (-self.correction_rate_hz * dt).exp();
                if pull >= mean {
                    // the error in pelvis axes; a gyro reading high runs ahead of it
                    let error = (self.world_r_pelvis.inverse() * m).scaled_axis();
                    self.gyro_bias_pelvis -= error * (self.bias_rate_hz2 * dt);
                }
                pull.max(mean)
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

    /// A still pelvis seen through an IMU whose samples sit 1 mrad either side of the
    /// truth: the estimate is their mean within the first 200 samples, where the 5 Hz pull
    /// alone would keep a third of the first sample's error; after them the pull is the
    /// fixed rate's again.
    #[test]
    fn after_a_reset_the_estimate_is_the_mean_of_the_samples() {
        let truth = UnitQuaternion::from_euler_angles(0.01, -0.02, 0.3);
        let off = |sign: f64| truth * UnitQuaternion::from_euler_angles(0.0, sign * 1e-3, 0.0);
        let mut f = OrientationFilter::new(UnitQuaternion::identity(), 5.0);
        f.reset(off(1.0));
        for k in 1..200 {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            f.update(1e-3, Some(off(sign)), Some(Vector3::zeros()));
        }
        let err = f.world_r_pelvis.angle_to(&truth);
        assert!(err < 1e-8, "{err} rad off the mean after 200 samples");

        for _ in 0..800 {
            f.update(1e-3, Some(truth), Some(Vector3::zeros()));
        }
        let moved = truth * UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1);
        f.update(1e-3, Some(moved), Some(Vector3::zeros()));
        let fraction = f.world_r_pelvis.angle_to(&truth) / 0.1;
        let alpha = 1.0 - (-5.0f64 * 1e-3).exp();
        assert!(
            (fraction - alpha).abs() < 1e-6,
            "pulled {fraction} of a step, the 5 Hz rate's {alpha}"
        );
    }

    /// A still pelvis whose gyro reads 5e-4 rad/s on each axis: within 10 s the bias is
    /// found, and the rate `to_pelvis` gives is the true one, zero.
    #[test]
    fn a_still_gyro_s_bias_is_found_and_taken_off() {
        let truth = UnitQuaternion::from_euler_angles(0.02, -0.01, 0.7);
        let mut f = OrientationFilter::new(UnitQuaternion::identity(), 5.0).with_bias_rate(4.0);
        f.reset(truth);
        let q = truth.quaternion();
        let sample = ImuSample {
            orientation_wxyz: [q.w, q.i, q.j, q.k],
            angular_velocity_imu: [5e-4; 3],
            linear_acceleration_imu: [0.0, 0.0, 9.81],
        };
        let raw = f.to_pelvis(&sample).angular_velocity_pelvis.unwrap();
        assert!(
            (raw - Vector3::repeat(5e-4)).norm() < 1e-15,
            "no bias known yet"
        );
        for _ in 0..10_000 {
            let m = f.to_pelvis(&sample);
            f.update(1e-3, m.world_r_pelvis, m.angular_velocity_pelvis);
        }
        let rate = f.to_pelvis(&sample).angular_velocity_pelvis.unwrap();
        assert!(rate.norm() < 1e-6, "{rate:?} rad/s left");
        assert!(f.world_r_pelvis.angle_to(&truth) < 1e-6);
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
