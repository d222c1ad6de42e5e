//! The joint servo law of `bot_core.atlas_command_t` (DESIGN §2):
//! τ = k_q_p (q_d − q) + k_q_i ∫(q_d − q) + k_qd_p (qd_d − qd) + k_f_p (f_d − f)
//!     + ff_qd qd + ff_qd_d qd_d + ff_f_d f_d + ff_const, clamped to the effort limit.
//! `k_effort` and `desired_controller_period_ms` are carried but not used.

use lcmtypes::bot_core::atlas_command_t;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CommandError {
    #[error("num_joints {num} but {field} has {len} entries")]
    Length {
        num: i32,
        field: &'static str,
        len: usize,
    },
    #[error("unknown joint {0:?}")]
    UnknownJoint(String),
    #[error("joint {joint}: {field} is not finite")]
    NotFinite { joint: String, field: &'static str },
}

/// Servo state: the joint map of the last command and the integrators.
#[derive(Clone, Debug)]
pub struct JointServo {
    /// Sim joint index (contract order) per command entry, cached by names.
    map: Vec<usize>,
    names: Vec<String>,
    integral: Vec<f64>,
}

/// What the servo reads about each joint (contract order).
pub struct JointFeedback<'a> {
    pub q: &'a [f64],
    pub qd: &'a [f64],
    /// The torque applied last tick (the "f" of the law).
    pub effort: &'a [f64],
    pub effort_limit: &'a [f64],
}

impl JointServo {
    pub fn new(joints: usize) -> Self {
        JointServo {
            map: Vec::with_capacity(joints),
            names: Vec::with_capacity(joints),
            integral: vec![0.0; joints],
        }
    }

    pub fn reset(&mut self) {
        self.integral.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Checks a command and maps its joints (allocates only when the names change).
    pub fn accept(
        &mut self,
        cmd: &atlas_command_t,
        joint_names: &[&str],
    ) -> Result<(), CommandError> {
        let n = cmd.num_joints;
        let fields: [(&'static str, usize); 12] = [
            ("joint_names", cmd.joint_names.len()),
            ("position", cmd.position.len()),
            ("velocity", cmd.velocity.len()),
            ("effort", cmd.effort.len()),
            ("k_q_p", cmd.k_q_p.len()),
            ("k_q_i", cmd.k_q_i.len()),
            ("k_qd_p", cmd.k_qd_p.len()),
            ("k_f_p", cmd.k_f_p.len()),
            ("ff_qd", cmd.ff_qd.len()),
            ("ff_qd_d", cmd.ff_qd_d.len()),
            ("ff_f_d", cmd.ff_f_d.len()),
            ("ff_const", cmd.ff_const.len()),
        ];
        for (field, len) in fields {
            if n < 0 || len != n as usize {
                return Err(CommandError::Length { num: n, field, len });
            }
        }
        if self.names != cmd.joint_names {
            let mut map = Vec::with_capacity(cmd.joint_names.len());
            for name in &cmd.joint_names {
                let i = joint_names
                    .iter()
                    .position(|j| j == name)
                    .ok_or_else(|| CommandError::UnknownJoint(name.clone()))?;
                map.push(i);
            }
            self.map = map;
            self.names = cmd.joint_names.clone();
        }
        for k in 0..n as usize {
            let values = [
                ("position", cmd.position[k]),
                ("velocity", cmd.velocity[k]),
                ("effort", cmd.effort[k]),
                ("k_q_p", cmd.k_q_p[k]),
                ("k_q_i", cmd.k_q_i[k]),
                ("k_qd_p", cmd.k_qd_p[k]),
                ("k_f_p", cmd.k_f_p[k]),
                ("ff_qd", cmd.ff_qd[k]),
                ("ff_qd_d", cmd.ff_qd_d[k]),
                ("ff_f_d", cmd.ff_f_d[k]),
                ("ff_const", cmd.ff_const[k]),
            ];
            if let Some((field, _)) = values.iter().find(|(_, v)| !v.is_finite()) {
                return Err(CommandError::NotFinite {
                    joint: cmd.joint_names[k].clone(),
                    field,
                });
            }
        }
        Ok(())
    }

    /// Torques (contract order) for an accepted command; joints it does not
    /// name get zero. Advances the integrators by `dt`.
    pub fn torques(&mut self, cmd: &atlas_command_t, fb: &JointFeedback, dt: f64, tau: &mut [f64]) {
        tau.iter_mut().for_each(|t| *t = 0.0);
        for (k, &i) in self.map.iter().enumerate() {
            let e = cmd.position[k] - fb.q[i];
            if cmd.k_q_i[k] != 0.0 {
                self.integral[i] += e * dt;
            }
            let t = cmd.k_q_p[k] * e
                + cmd.k_q_i[k] * self.integral[i]
                + cmd.k_qd_p[k] * (cmd.velocity[k] - fb.qd[i])
                + cmd.k_f_p[k] * (cmd.effort[k] - fb.effort[i])
                + cmd.ff_qd[k] * fb.qd[i]
                + cmd.ff_qd_d[k] * cmd.velocity[k]
                + cmd.ff_f_d[k] * cmd.effort[k]
                + cmd.ff_const[k];
            let limit = fb.effort_limit[i];
            tau[i] = t.clamp(-limit, limit);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(names: &[&str]) -> atlas_command_t {
        let n = names.len();
        atlas_command_t {
            utime: 0,
            num_joints: n as i32,
            joint_names: names.iter().map(|s| s.to_string()).collect(),
            position: vec![0.0; n],
            velocity: vec![0.0; n],
            effort: vec![0.0; n],
            k_q_p: vec![0.0; n],
            k_q_i: vec![0.0; n],
            k_qd_p: vec![0.0; n],
            k_f_p: vec![0.0; n],
            ff_qd: vec![0.0; n],
            ff_qd_d: vec![0.0; n],
            ff_f_d: vec![0.0; n],
            ff_const: vec![0.0; n],
            k_effort: vec![0; n],
            desired_controller_period_ms: 1,
        }
    }

    #[test]
    fn every_term_of_the_law() {
        let names = ["a", "b"];
        let mut c = command(&["b"]);
        c.position[0] = 1.0;
        c.velocity[0] = 2.0;
        c.effort[0] = 3.0;
        c.k_q_p[0] = 10.0;
        c.k_q_i[0] = 100.0;
        c.k_qd_p[0] = 1.0;
        c.k_f_p[0] = 0.5;
        c.ff_qd[0] = 0.25;
        c.ff_qd_d[0] = 4.0;
        c.ff_f_d[0] = 2.0;
        c.ff_const[0] = -7.0;
        let mut servo = JointServo::new(2);
        servo.accept(&c, &names).unwrap();
        let fb = JointFeedback {
            q: &[0.0, 0.5],
            qd: &[0.0, 1.0],
            effort: &[0.0, 1.0],
            effort_limit: &[100.0, 100.0],
        };
        let mut tau = [9.0; 2];
        servo.torques(&c, &fb, 0.01, &mut tau);
        // 10*0.5 + 100*(0.5*0.01) + 1*(2-1) + 0.5*(3-1) + 0.25*1 + 4*2 + 2*3 - 7
        let expected = 5.0 + 0.5 + 1.0 + 1.0 + 0.25 + 8.0 + 6.0 - 7.0;
        assert_eq!(tau[0], 0.0);
        assert!((tau[1] - expected).abs() < 1e-12, "{}", tau[1]);
        // The effort limit clamps.
        let fb = JointFeedback {
            effort_limit: &[100.0, 2.0],
            ..fb
        };
        servo.torques(&c, &fb, 0.01, &mut tau);
        assert_eq!(tau[1], 2.0);
    }

    #[test]
    fn bad_commands_are_rejected() {
        let mut servo = JointServo::new(1);
        let mut c = command(&["a"]);
        c.k_q_p.clear();
        assert!(matches!(
            servo.accept(&c, &["a"]),
            Err(CommandError::Length { field: "k_q_p", .. })
        ));
        let c = command(&["zz"]);
        assert_eq!(
            servo.accept(&c, &["a"]),
            Err(CommandError::UnknownJoint("zz".into()))
        );
        let mut c = command(&["a"]);
        c.ff_const[0] = f64::NAN;
        assert!(matches!(
            servo.accept(&c, &["a"]),
            Err(CommandError::NotFinite { .. })
        ));
    }
}
