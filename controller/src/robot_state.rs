//! The robot state the controller works from: EST_ROBOT_STATE turned into Pinocchio's
//! configuration layout (q = [x, y, z, qx, qy, qz, qw, joints], v with the base velocity
//! in the local pelvis frame) plus the measured foot wrenches.

use lcmtypes::bot_core::robot_state_t;
use model::atlas::{JOINT_NAMES, NUM_JOINTS};
use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector2, Vector3};

/// Measured normal force and CoP of one foot (sole frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FootForce {
    pub fz: f64,
    /// None while the foot carries too little load for a CoP to mean anything.
    pub cop_sole: Option<Vector2<f64>>,
}

#[derive(Clone, Debug)]
pub struct RobotState {
    /// Sim time [s].
    pub time: f64,
    pub utime: i64,
    pub q: DVector<f64>,
    pub v: DVector<f64>,
    pub feet: [FootForce; 2],
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum StateError {
    #[error(
        "joint arrays disagree: num_joints {num}, names {names}, positions {pos}, velocities {vel}"
    )]
    Lengths {
        num: i16,
        names: usize,
        pos: usize,
        vel: usize,
    },
    #[error("joint `{0}` is missing from EST_ROBOT_STATE")]
    MissingJoint(&'static str),
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
    #[error("pelvis orientation is not a unit quaternion (norm {0})")]
    BadQuaternion(f64),
}

/// Below this normal force [N] a foot's CoP is not reported.
pub const MIN_FORCE_FOR_COP: f64 = 20.0;

/// Maps EST_ROBOT_STATE joint names to the model's order, built once per name list.
#[derive(Clone, Debug, Default)]
pub struct JointMap {
    names: Vec<String>,
    /// index into the message for each model joint
    index: [usize; NUM_JOINTS],
}

impl JointMap {
    fn rebuild(&mut self, names: &[String]) -> Result<(), StateError> {
        for (j, want) in JOINT_NAMES.iter().enumerate() {
            self.index[j] = names
                .iter()
                .position(|n| n == want)
                .ok_or(StateError::MissingJoint(want))?;
        }
        self.names = names.to_vec();
        Ok(())
    }
}

impl RobotState {
    pub fn new() -> Self {
        Self {
            time: 0.0,
            utime: 0,
            q: DVector::zeros(7 + NUM_JOINTS),
            v: DVector::zeros(6 + NUM_JOINTS),
            feet: [FootForce::default(); 2],
        }
    }

    /// Fill from a message; on error `self` may be partly written and must not be used.
    /// Allocation-free once the joint-name list has been seen.
    pub fn update_from(
        &mut self,
        msg: &robot_state_t,
        map: &mut JointMap,
    ) -> Result<(), StateError> {
        let n = msg.num_joints;
        if n < 0
            || msg.joint_name.len() != n as usize
            || msg.joint_position.len() != n as usize
            || msg.joint_velocity.len() != n as usize
        {
            return Err(StateError::Lengths {
                num: n,
                names: msg.joint_name.len(),
                pos: msg.joint_position.len(),
                vel: msg.joint_velocity.len(),
            });
        }
        if map.names != msg.joint_name {
            map.rebuild(&msg.joint_name)?;
        }
        let p = &msg.pose;
        let quat = Quaternion::new(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
        let t = [p.translation.x, p.translation.y, p.translation.z];
        let tw = &msg.twist;
        let lin = Vector3::new(
            tw.linear_velocity.x,
            tw.linear_velocity.y,
            tw.linear_velocity.z,
        );
        let ang = Vector3::new(
            tw.angular_velocity.x,
            tw.angular_velocity.y,
            tw.angular_velocity.z,
        );
        if !(t.iter().all(|v| v.is_finite()) && quat.coords.iter().all(|v| v.is_finite())) {
            return Err(StateError::NonFinite("pose"));
        }
        if !(lin.iter().chain(ang.iter()).all(|v| v.is_finite())) {
            return Err(StateError::NonFinite("twist"));
        }
        let norm = quat.norm();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(StateError::BadQuaternion(norm));
        }
        let rot = UnitQuaternion::from_quaternion(quat);
        self.q[0] = t[0];
        self.q[1] = t[1];
        self.q[2] = t[2];
        self.q[3] = rot.i;
        self.q[4] = rot.j;
        self.q[5] = rot.k;
        self.q[6] = rot.w;
        // The twist is in world axes; Pinocchio's free-flyer velocity is in the local frame.
        let lin_local = rot.inverse() * lin;
        let ang_local = rot.inverse() * ang;
        for k in 0..3 {
            self.v[k] = lin_local[k];
            self.v[3 + k] = ang_local[k];
        }
        for j in 0..NUM_JOINTS {
            let i = map.index[j];
            let (qj, vj) = (msg.joint_position[i] as f64, msg.joint_velocity[i] as f64);
            if !(qj.is_finite() && vj.is_finite()) {
                return Err(StateError::NonFinite("joints"));
            }
            self.q[7 + j] = qj;
            self.v[6 + j] = vj;
        }
        let ft = &msg.force_torque;
        let feet = [
            (ft.l_foot_force_z, ft.l_foot_torque_x, ft.l_foot_torque_y),
            (ft.r_foot_force_z, ft.r_foot_torque_x, ft.r_foot_torque_y),
        ];
        for (i, &(fz, tx, ty)) in feet.iter().enumerate() {
            let (fz, tx, ty) = (fz as f64, tx as f64, ty as f64);
            if !(fz.is_finite() && tx.is_finite() && ty.is_finite()) {
                return Err(StateError::NonFinite("force_torque"));
            }
            // Wrench about the sole origin: CoP = (-τy, τx) / Fz.
            self.feet[i] = FootForce {
                fz,
                cop_sole: (fz > MIN_FORCE_FOR_COP).then(|| Vector2::new(-ty / fz, tx / fz)),
            };
        }
        self.utime = msg.utime;
        self.time = msg.utime as f64 * 1e-6;
        Ok(())
    }

    pub fn pelvis_rotation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(Quaternion::new(self.q[6], self.q[3], self.q[4], self.q[5]))
    }
}

impl Default for RobotState {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message() -> robot_state_t {
        let mut m = robot_state_t {
            utime: 1_500_000,
            ..Default::default()
        };
        m.pose.rotation.w = (0.5f64).cos();
        m.pose.rotation.z = (0.5f64).sin(); // yaw 1 rad
        m.pose.translation.z = 0.9;
        m.twist.linear_velocity.x = 1.0; // world x
                                         // names in reverse order, to exercise the mapping
        m.num_joints = NUM_JOINTS as i16;
        m.joint_name = JOINT_NAMES.iter().rev().map(|s| s.to_string()).collect();
        m.joint_position = (0..NUM_JOINTS).map(|i| i as f32 * 0.01).collect();
        m.joint_velocity = vec![0.0; NUM_JOINTS];
        m.joint_effort = vec![0.0; NUM_JOINTS];
        m.force_torque.l_foot_force_z = 800.0;
        m.force_torque.l_foot_torque_x = 8.0;
        m.force_torque.l_foot_torque_y = -16.0;
        m
    }

    #[test]
    fn converts_to_pinocchio_layout() {
        let mut s = RobotState::new();
        let mut map = JointMap::default();
        s.update_from(&message(), &mut map).unwrap();
        assert_eq!(s.time, 1.5);
        // world-x velocity seen from a pelvis yawed by 1 rad
        assert!((s.v[0] - 1f64.cos()).abs() < 1e-9 && (s.v[1] + 1f64.sin()).abs() < 1e-9);
        // the last name in the message is the first model joint
        assert!((s.q[7] - 0.29).abs() < 1e-6);
        let cop = s.feet[0].cop_sole.unwrap();
        assert!((cop - Vector2::new(0.02, 0.01)).norm() < 1e-9);
        assert!(s.feet[1].cop_sole.is_none());
    }

    #[test]
    fn bad_messages_are_refused_with_reasons() {
        let mut s = RobotState::new();
        let mut map = JointMap::default();
        let mut m = message();
        m.joint_position[3] = f32::NAN;
        assert_eq!(
            s.update_from(&m, &mut map),
            Err(StateError::NonFinite("joints"))
        );
        let mut m = message();
        m.joint_name[0] = "nope".into();
        assert!(matches!(
            s.update_from(&m, &mut map),
            Err(StateError::MissingJoint(_))
        ));
        let mut m = message();
        m.joint_velocity.pop();
        assert!(matches!(
            s.update_from(&m, &mut map),
            Err(StateError::Lengths { .. })
        ));
        let mut m = message();
        m.pose.rotation.w = 2.0;
        assert!(matches!(
            s.update_from(&m, &mut map),
            Err(StateError::BadQuaternion(_))
        ));
    }
}
