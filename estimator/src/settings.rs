//! Estimator settings: defaults first, a few named overrides, readable from TOML.

use serde::{Deserialize, Serialize};

/// Every tunable of the estimator, in SI units. `Default` gives values tuned
/// for the project's sim at 1 kHz; a TOML file may override any subset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorSettings {
    /// Nominal sensor period [s]; the joint filter's steady-state gain is designed for it.
    pub nominal_dt_s: f64,
    /// A step longer than this is flagged as a gap [s].
    pub max_gap_s: f64,
    /// A gap longer than this re-initialises from kinematics [s].
    pub reinit_gap_s: f64,
    /// Gravity magnitude [m/s^2]; world z is up.
    pub gravity_m_s2: f64,

    /// Rotation of the IMU frame in the pelvis link frame, `pelvis_R_imu`, as
    /// a quaternion `[w, x, y, z]`. The project's URDF has no IMU link and the
    /// sim reports the IMU in the pelvis link frame, so the default is identity.
    pub imu_in_pelvis_wxyz: [f64; 4],
    /// Complementary orientation filter: rate at which the gyro-propagated
    /// orientation is pulled towards the IMU's orientation [1/s].
    pub orientation_correction_rate_hz: f64,
    /// Gain of the gyro bias estimate on the orientation error [1/s²] (0: none).
    pub gyro_bias_rate_hz2: f64,

    /// Joint encoder position noise (1 sigma) [rad].
    pub joint_position_noise_rad: f64,
    /// Joint encoder velocity noise (1 sigma) [rad/s].
    pub joint_velocity_noise_rad_s: f64,
    /// Joint acceleration process noise, white-noise density [rad/s^2/sqrt(Hz)].
    /// Larger means less lag and less smoothing.
    pub joint_acceleration_noise: f64,

    /// Accelerometer noise density [m/s^2/sqrt(Hz)] (process noise of the base filter).
    pub accel_noise: f64,
    /// Accelerometer bias random walk [m/s^3/sqrt(Hz)].
    pub accel_bias_walk: f64,
    /// Initial accelerometer bias uncertainty (1 sigma) [m/s^2].
    pub accel_bias_initial_sigma: f64,
    /// Leg odometry velocity measurement noise (1 sigma, per axis) [m/s].
    pub odometry_velocity_noise_m_s: f64,
    /// Two feet in contact whose odometry velocities differ by more than this are
    /// not both at rest: the lighter one is taken to slide and dropped [m/s].
    pub odometry_slip_m_s: f64,
    /// Leg odometry position measurement noise against the foot anchor (1 sigma) [m].
    pub odometry_position_noise_m: f64,
    /// A foot rotating faster than this is not anchored for position [rad/s]
    /// (it rolls about an edge, e.g. during foothold exploration).
    pub anchor_max_foot_rate_rad_s: f64,
    /// A new foot anchor is the mean of this long a stillness before it measures [s].
    pub anchor_lay_s: f64,

    /// Schmitt trigger: a foot enters contact above this normal force [N].
    pub contact_on_n: f64,
    /// Schmitt trigger: a foot leaves contact below this normal force [N].
    pub contact_off_n: f64,

    /// Pelvis x, y in world assumed at (re-)initialisation [m]; z comes from
    /// the kinematics with the soles on the ground plane z = 0.
    pub initial_pelvis_xy_m: [f64; 2],
}

impl Default for EstimatorSettings {
    fn default() -> Self {
        Self {
            nominal_dt_s: 1e-3,
            max_gap_s: 5e-3,
            reinit_gap_s: 0.5,
            gravity_m_s2: 9.81,
            imu_in_pelvis_wxyz: [1.0, 0.0, 0.0, 0.0],
            orientation_correction_rate_hz: 5.0,
            gyro_bias_rate_hz2: 4.0,
            joint_position_noise_rad: 2e-4,
            joint_velocity_noise_rad_s: 0.02,
            joint_acceleration_noise: 1.0,
            accel_noise: 0.3,
            accel_bias_walk: 1e-3,
            accel_bias_initial_sigma: 0.1,
            odometry_velocity_noise_m_s: 0.03,
            odometry_slip_m_s: 0.25,
            odometry_position_noise_m: 0.005,
            anchor_max_foot_rate_rad_s: 0.3,
            anchor_lay_s: 0.1,
            contact_on_n: 80.0,
            contact_off_n: 40.0,
            initial_pelvis_xy_m: [0.0, 0.0],
        }
    }
}

/// Why a settings file was refused.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    #[error("estimator settings: {0}")]
    Parse(#[from] toml::de::Error),
    #[error("estimator settings: {field} = {value} is out of range ({why})")]
    Range {
        field: &'static str,
        value: f64,
        why: &'static str,
    },
}

impl EstimatorSettings {
    /// Parse TOML, starting from the defaults, then validate.
    pub fn from_toml(text: &str) -> Result<Self, SettingsError> {
        let s: Self = toml::from_str(text)?;
        s.validate()?;
        Ok(s)
    }

    /// Check the ranges the filters rely on.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let positive: [(&'static str, f64); 13] = [
            ("nominal_dt_s", self.nominal_dt_s),
            ("max_gap_s", self.max_gap_s),
            ("reinit_gap_s", self.reinit_gap_s),
            ("gravity_m_s2", self.gravity_m_s2),
            ("joint_position_noise_rad", self.joint_position_noise_rad),
            (
                "joint_velocity_noise_rad_s",
                self.joint_velocity_noise_rad_s,
            ),
            ("joint_acceleration_noise", self.joint_acceleration_noise),
            ("accel_noise", self.accel_noise),
            ("accel_bias_initial_sigma", self.accel_bias_initial_sigma),
            (
                "odometry_velocity_noise_m_s",
                self.odometry_velocity_noise_m_s,
            ),
            ("odometry_slip_m_s", self.odometry_slip_m_s),
            ("odometry_position_noise_m", self.odometry_position_noise_m),
            ("contact_on_n", self.contact_on_n),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(SettingsError::Range {
                    field,
                    value,
                    why: "must be finite and > 0",
                });
            }
        }
        let non_negative: [(&'static str, f64); 6] = [
            (
                "orientation_correction_rate_hz",
                self.orientation_correction_rate_hz,
            ),
            ("accel_bias_walk", self.accel_bias_walk),
            (
                "anchor_max_foot_rate_rad_s",
                self.anchor_max_foot_rate_rad_s,
            ),
            ("anchor_lay_s", self.anchor_lay_s),
            ("gyro_bias_rate_hz2", self.gyro_bias_rate_hz2),
            ("contact_off_n", self.contact_off_n),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SettingsError::Range {
                    field,
                    value,
                    why: "must be finite and >= 0",
                });
            }
        }
        if self.contact_off_n > self.contact_on_n {
            return Err(SettingsError::Range {
                field: "contact_off_n",
                value: self.contact_off_n,
                why: "must not exceed contact_on_n (Schmitt trigger)",
            });
        }
        if self.reinit_gap_s < self.max_gap_s {
            return Err(SettingsError::Range {
                field: "reinit_gap_s",
                value: self.reinit_gap_s,
                why: "must be at least max_gap_s",
            });
        }
        let n = self
            .imu_in_pelvis_wxyz
            .iter()
            .map(|c| c * c)
            .sum::<f64>()
            .sqrt();
        if !(n.is_finite() && (n - 1.0).abs() < 1e-6) {
            return Err(SettingsError::Range {
                field: "imu_in_pelvis_wxyz",
                value: n,
                why: "must be a unit quaternion",
            });
        }
        Ok(())
    }
}
