//! A trivial joint-space PD hold that answers each ATLAS_STATE with an
//! ATLAS_COMMAND carrying the gains (the sim's servo closes the loop):
//! for the stand test and the benchmark, not for walking.

use lcmtypes::bot_core::atlas_command_t;
use lcmtypes::foothold::atlas_state_t;

use crate::atlas::JOINT_NAMES;

/// Per-joint gains, contract order.
#[derive(Clone, Debug)]
pub struct PdGains {
    pub kp: [f64; 30],
    pub kd: [f64; 30],
}

impl Default for PdGains {
    /// DESIGN §6's measured stable set: legs and back Kp 5000 / Kd 50,
    /// ankles Kd 10 (unstable from 15), soft arms and neck, wry2 locked.
    fn default() -> Self {
        let mut kp = [0.0; 30];
        let mut kd = [0.0; 30];
        for (k, name) in JOINT_NAMES.iter().enumerate() {
            let (p, d) = if name.contains("_leg_ak") {
                (5000.0, 10.0)
            } else if name.contains("_leg_") || name.starts_with("back_") {
                (5000.0, 50.0)
            } else if name.ends_with("wry2") {
                (0.0, 0.0)
            } else if name.contains("_arm_wr") || name.starts_with("neck") {
                (50.0, 1.0)
            } else {
                (300.0, 5.0)
            };
            kp[k] = p;
            kd[k] = d;
        }
        PdGains { kp, kd }
    }
}

/// Holds a joint posture; one command buffer reused for every answer.
pub struct PdHold {
    cmd: atlas_command_t,
}

impl PdHold {
    pub fn new(gains: &PdGains, target: &[f64; 30]) -> Self {
        let n = 30;
        let cmd = atlas_command_t {
            utime: 0,
            num_joints: n as i32,
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            position: target.to_vec(),
            velocity: vec![0.0; n],
            effort: vec![0.0; n],
            k_q_p: gains.kp.to_vec(),
            k_q_i: vec![0.0; n],
            k_qd_p: gains.kd.to_vec(),
            k_f_p: vec![0.0; n],
            ff_qd: vec![0.0; n],
            ff_qd_d: vec![0.0; n],
            ff_f_d: vec![0.0; n],
            ff_const: vec![0.0; n],
            k_effort: vec![255; n],
            desired_controller_period_ms: 1,
        };
        PdHold { cmd }
    }

    /// The command answering `state` (same utime, as lockstep requires).
    pub fn answer(&mut self, state: &atlas_state_t) -> &atlas_command_t {
        self.cmd.utime = state.utime;
        &self.cmd
    }
}

/// The stand target: the scenario's start joints, contract order.
pub fn start_posture(scenario: &scenario::Scenario) -> [f64; 30] {
    let mut q = [0.0; 30];
    for (k, name) in JOINT_NAMES.iter().enumerate() {
        if let Some(v) = scenario.robot.joints.get(*name) {
            q[k] = *v;
        }
    }
    q
}
