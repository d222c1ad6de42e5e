//! Every channel the estimator process reads and writes, in one place, and the
//! conversions between LCM messages and the pure core's types.
//!
//! | channel | type | direction | rate | when the input goes stale |
//! |---|---|---|---|---|
//! | ATLAS_STATE | foothold.atlas_state_t | in | 1 kHz | nothing is published (the answer is driven by the input) |
//! | EST_ROBOT_STATE | bot_core.robot_state_t | out | once per ATLAS_STATE, same utime | - |
//! | ESTIMATOR_STATUS | foothold.estimator_status_t | out | once per ATLAS_STATE | - |
//! | PROCESS_STATUS | foothold.process_status_t | out | 1 Hz (wall clock) | health WARN/ERROR, rate 0 |

use lcmtypes::bot_core::{force_torque_t, robot_state_t};
use lcmtypes::foothold::{atlas_state_t, estimator_status_t, process_status_t};

use crate::contact_detector::Wrench;
use crate::estimator::{EstimatorStatus, RobotStateEstimate, SensorsIn};
use crate::kinematics::NUM_JOINTS;
use crate::orientation_filter::ImuSample;

pub const ATLAS_STATE: &str = "ATLAS_STATE";
pub const EST_ROBOT_STATE: &str = "EST_ROBOT_STATE";
pub const ESTIMATOR_STATUS: &str = "ESTIMATOR_STATUS";
pub const PROCESS_STATUS: &str = "PROCESS_STATUS";

/// The process name in PROCESS_STATUS.
pub const PROCESS_NAME: &str = "estimator";

/// Borrow a decoded ATLAS_STATE as the core's input (no copy of the arrays).
pub fn sensors_from_atlas_state(m: &atlas_state_t) -> SensorsIn<'_> {
    let w = |i: usize| Wrench {
        force: m.foot_wrench[i].force,
        torque: m.foot_wrench[i].torque,
    };
    let o = &m.imu.orientation;
    SensorsIn {
        utime: m.utime,
        joint_name: &m.joint_name,
        joint_position: &m.joint_position,
        joint_velocity: &m.joint_velocity,
        joint_effort: &m.joint_effort,
        foot_wrench_sole: [w(0), w(1)],
        imu: ImuSample {
            orientation_wxyz: [o.w, o.x, o.y, o.z],
            angular_velocity_imu: m.imu.angular_velocity,
            linear_acceleration_imu: m.imu.linear_acceleration,
        },
    }
}

/// An EST_ROBOT_STATE with its joint names and arrays allocated once.
pub fn robot_state_template(joint_names: &[String; NUM_JOINTS]) -> robot_state_t {
    robot_state_t {
        num_joints: NUM_JOINTS as i16,
        joint_name: joint_names.to_vec(),
        joint_position: vec![0.0; NUM_JOINTS],
        joint_velocity: vec![0.0; NUM_JOINTS],
        joint_effort: vec![0.0; NUM_JOINTS],
        ..Default::default()
    }
}

/// The foot wrenches in DRC's `force_torque_t` (sole frame; hands unsensed: 0).
pub fn force_torque(w: &[Wrench; 2]) -> force_torque_t {
    force_torque_t {
        l_foot_force_z: w[0].force[2] as f32,
        l_foot_torque_x: w[0].torque[0] as f32,
        l_foot_torque_y: w[0].torque[1] as f32,
        r_foot_force_z: w[1].force[2] as f32,
        r_foot_torque_x: w[1].torque[0] as f32,
        r_foot_torque_y: w[1].torque[1] as f32,
        ..Default::default()
    }
}

/// Fill a template from [`robot_state_template`] (no allocation).
pub fn fill_robot_state(e: &RobotStateEstimate, out: &mut robot_state_t) {
    out.utime = e.utime;
    let p = &e.pelvis_position_world;
    out.pose.translation.x = p.x;
    out.pose.translation.y = p.y;
    out.pose.translation.z = p.z;
    let q = e.pelvis_orientation_world.quaternion();
    out.pose.rotation.w = q.w;
    out.pose.rotation.x = q.i;
    out.pose.rotation.y = q.j;
    out.pose.rotation.z = q.k;
    let v = &e.pelvis_linear_velocity_world;
    let w = &e.pelvis_angular_velocity_world;
    out.twist.linear_velocity.x = v.x;
    out.twist.linear_velocity.y = v.y;
    out.twist.linear_velocity.z = v.z;
    out.twist.angular_velocity.x = w.x;
    out.twist.angular_velocity.y = w.y;
    out.twist.angular_velocity.z = w.z;
    for i in 0..NUM_JOINTS {
        out.joint_position[i] = e.joint_position[i] as f32;
        out.joint_velocity[i] = e.joint_velocity[i] as f32;
        out.joint_effort[i] = e.joint_effort[i] as f32;
    }
    out.force_torque = force_torque(&e.foot_wrench_sole);
}

pub fn estimator_status(s: &EstimatorStatus) -> estimator_status_t {
    estimator_status_t {
        utime: s.utime,
        in_contact: s.in_contact,
        fz: s.fz,
        cop: s.cop_sole,
        faults: s.faults,
        messages: s.messages,
        rejected: s.rejected,
        reinitialisations: s.reinitialisations,
        process_us: s.process_us,
        gyro_bias: s.gyro_bias_pelvis,
    }
}

/// What the last second looked like, for PROCESS_STATUS.
#[derive(Debug, Clone, Default)]
pub struct Heartbeat {
    pub utime: i64,
    pub wall_time_us: i64,
    pub rate_hz: f64,
    pub ticks: i64,
    pub decode_errors: i64,
    /// OR of the faults seen over the last second.
    pub faults_seen: i32,
    pub valid: bool,
    /// Wall time since the last ATLAS_STATE [s] (`None`: none yet).
    pub input_age_s: Option<f64>,
}

/// PROCESS_STATUS: ERROR while there is no valid estimate, WARN when inputs
/// were faulty in the last second or stopped coming, else OK.
pub fn process_status(h: &Heartbeat) -> process_status_t {
    let stale = h.input_age_s.filter(|&a| a > 1.0);
    let (health, message) = if h.ticks > 0 && !h.valid {
        (
            process_status_t::HEALTH_ERROR,
            "no usable sensors yet: not initialised".to_string(),
        )
    } else if h.faults_seen != 0 {
        (
            process_status_t::HEALTH_WARN,
            format!(
                "input faults in the last second: {}",
                fault_names(h.faults_seen)
            ),
        )
    } else if h.ticks == 0 {
        (
            process_status_t::HEALTH_WARN,
            "waiting for ATLAS_STATE".to_string(),
        )
    } else if let Some(age) = stale {
        (
            process_status_t::HEALTH_WARN,
            format!("no ATLAS_STATE for {age:.1} s"),
        )
    } else {
        (process_status_t::HEALTH_OK, "ok".to_string())
    };
    process_status_t {
        utime: h.utime,
        wall_time: h.wall_time_us,
        name: PROCESS_NAME.to_string(),
        pid: std::process::id() as i32,
        health,
        message,
        rate_hz: h.rate_hz,
        ticks: h.ticks,
        decode_errors: h.decode_errors,
    }
}

/// Human-readable fault bits, e.g. "nonfinite gap".
pub fn fault_names(f: i32) -> String {
    use crate::estimator::faults::*;
    let names = [
        (MISSING_SENSOR, "missing-sensor"),
        (NONFINITE, "nonfinite"),
        (TIME_BACKWARDS, "time-backwards"),
        (REINITIALISED, "reinitialised"),
        (GAP, "gap"),
    ];
    let v: Vec<&str> = names
        .iter()
        .filter(|(b, _)| f & b != 0)
        .map(|(_, n)| *n)
        .collect();
    v.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcmtypes::Message;

    #[test]
    fn robot_state_round_trips_through_the_wire() {
        let names: [String; NUM_JOINTS] = model::atlas::JOINT_NAMES.map(String::from);
        let mut e = RobotStateEstimate {
            utime: 123_000,
            pelvis_position_world: nalgebra::Vector3::new(0.1, -0.2, 0.9),
            pelvis_orientation_world: nalgebra::UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
            pelvis_linear_velocity_world: nalgebra::Vector3::new(0.5, 0.0, -0.1),
            ..Default::default()
        };
        e.joint_position[21] = 1.25;
        e.foot_wrench_sole[1] = Wrench {
            force: [1.0, 2.0, 800.0],
            torque: [3.0, -4.0, 5.0],
        };
        let mut m = robot_state_template(&names);
        fill_robot_state(&e, &mut m);
        let back = robot_state_t::decode(&m.encode().unwrap()).unwrap();
        assert_eq!(back.utime, 123_000);
        assert_eq!(back.joint_name[21], "l_leg_kny");
        assert_eq!(back.joint_position[21], 1.25);
        assert_eq!(back.force_torque.r_foot_force_z, 800.0);
        assert_eq!(back.force_torque.r_foot_torque_y, -4.0);
        let q = e.pelvis_orientation_world.quaternion();
        assert_eq!((back.pose.rotation.w, back.pose.rotation.x), (q.w, q.i));
        assert_eq!(back.twist.linear_velocity.x, 0.5);
    }

    #[test]
    fn heartbeat_health_follows_the_inputs() {
        let mut h = Heartbeat::default();
        assert_eq!(process_status(&h).health, process_status_t::HEALTH_WARN);
        h.ticks = 10;
        assert_eq!(process_status(&h).health, process_status_t::HEALTH_ERROR);
        h.valid = true;
        h.input_age_s = Some(0.001);
        assert_eq!(process_status(&h).health, process_status_t::HEALTH_OK);
        h.input_age_s = Some(3.0);
        let s = process_status(&h);
        assert_eq!(s.health, process_status_t::HEALTH_WARN);
        assert!(s.message.contains("no ATLAS_STATE"), "{}", s.message);
        h.input_age_s = Some(0.0);
        h.faults_seen = crate::faults::GAP | crate::faults::NONFINITE;
        let s = process_status(&h);
        assert_eq!(s.health, process_status_t::HEALTH_WARN);
        assert!(s.message.contains("nonfinite gap"), "{}", s.message);
        assert_eq!(s.name, "estimator");
    }

    #[test]
    fn atlas_state_view_maps_every_field() {
        let mut m = atlas_state_t {
            utime: 42,
            joint_position: vec![0.5; 30],
            ..Default::default()
        };
        m.foot_wrench[1].force = [1.0, 2.0, 3.0];
        m.imu.orientation.w = 0.5;
        m.imu.orientation.z = -0.5;
        m.imu.angular_velocity = [0.1, 0.2, 0.3];
        let v = sensors_from_atlas_state(&m);
        assert_eq!(v.utime, 42);
        assert_eq!(v.joint_position.len(), 30);
        assert_eq!(v.foot_wrench_sole[1].force, [1.0, 2.0, 3.0]);
        assert_eq!(v.imu.orientation_wxyz, [0.5, 0.0, 0.0, -0.5]);
        assert_eq!(v.imu.angular_velocity_imu, [0.1, 0.2, 0.3]);
    }
}
