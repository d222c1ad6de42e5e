//! The foothold state estimator (DESIGN §5, issue 5).
//!
//! [`Estimator::step`] turns one ATLAS_STATE (joint encoders, foot wrenches,
//! pelvis IMU) into the robot state of EST_ROBOT_STATE and the contacts and
//! faults of ESTIMATOR_STATUS. Each algorithm has its own file:
//! - [`orientation_filter`]: pelvis orientation from the IMU;
//! - [`joint_velocity_filter`]: joint velocities, steady-state Kalman on (q, q̇);
//! - [`contact_detector`]: Schmitt trigger on F_z and CoP per foot;
//! - [`leg_odometry`]: pelvis velocity/position from the stance feet;
//! - [`base_kalman`]: fuses leg odometry with the IMU acceleration.

pub mod base_kalman;
pub mod contact_detector;
pub mod estimator;
pub mod io;
pub mod joint_velocity_filter;
pub mod kinematics;
pub mod leg_odometry;
pub mod model_kinematics;
pub mod orientation_filter;
pub mod settings;

pub use contact_detector::Wrench;
pub use estimator::{faults, Estimator, EstimatorStatus, RobotStateEstimate, SensorsIn};
pub use kinematics::{LegKinematics, SoleKinematics, LEFT, NUM_JOINTS, RIGHT};
pub use model_kinematics::ModelKinematics;
pub use orientation_filter::ImuSample;
pub use settings::EstimatorSettings;
