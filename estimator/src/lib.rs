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
//!
//! The robot model enters through [`LegKinematics`] ([`ModelKinematics`] in
//! the product); [`io`] declares the channels and converts messages; the
//! `estimator` binary is the process.
//!
//! Assumptions, stated once:
//! - the IMU frame is the pelvis link frame (the URDF has no IMU link and the
//!   sim reports it there); a fixed rotation can be configured
//!   (`imu_in_pelvis_wxyz`), a lever arm cannot;
//! - at (re-)initialisation the soles in contact are on the plane z = 0 and
//!   the pelvis x, y is `initial_pelvis_xy_m`: after a restart mid-session the
//!   horizontal position is not recoverable from the sensors, the height,
//!   orientation and velocity are;
//! - a foot in contact does not slide; a rolling foot (about an edge) gives
//!   velocity through its CoP but no position anchor.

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
