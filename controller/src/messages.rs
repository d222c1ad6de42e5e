//! Conversions between the controller's types and its LCM messages: committed plans in,
//! joint commands and status out. Pure functions, so the io loop stays thin.

// Per-foot loops index several parallel [left, right] arrays at once.
#![allow(clippy::needless_range_loop)]

use crate::core::{ControllerCore, JointCommand, Mode};
use crate::foothold::ExplorationPhase;
use crate::polygon::ConvexPolygon;
use crate::walking::{FootholdKind, Footstep, Phase, Side};
use lcmtypes::bot_core::{atlas_command_t, position_3d_t};
use lcmtypes::foothold::{
    controller_status_t, foot_status_t, foothold_t, footstep_plan_t, footstep_t,
};
use model::atlas::{JOINT_NAMES, NUM_JOINTS};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector2};

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlanMessageError {
    #[error("plan {plan_id}: num_steps {num} but {len} steps")]
    Count { plan_id: i64, num: i32, len: usize },
    #[error("plan {plan_id}: step {index} has side {side}, not LEFT(0) or RIGHT(1)")]
    Side {
        plan_id: i64,
        index: usize,
        side: i8,
    },
    #[error("plan {plan_id}: a pose is not finite or its quaternion is not unit")]
    Pose { plan_id: i64 },
    #[error(
        "plan {plan_id} has status {status} ({reason}); only OK or PARTIAL plans can be walked"
    )]
    Status {
        plan_id: i64,
        status: i8,
        reason: String,
    },
}

pub fn pose_from_msg(p: &position_3d_t) -> Option<Isometry3<f64>> {
    let q = Quaternion::new(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
    let t = [p.translation.x, p.translation.y, p.translation.z];
    if !(t.iter().chain(q.coords.iter()).all(|v| v.is_finite())) || (q.norm() - 1.0).abs() > 1e-3 {
        return None;
    }
    Some(Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

pub fn pose_to_msg(p: &Isometry3<f64>) -> position_3d_t {
    let mut m = position_3d_t::default();
    m.translation.x = p.translation.x;
    m.translation.y = p.translation.y;
    m.translation.z = p.translation.z;
    m.rotation.w = p.rotation.w;
    m.rotation.x = p.rotation.i;
    m.rotation.y = p.rotation.j;
    m.rotation.z = p.rotation.k;
    m
}

fn kind_from_msg(k: i8) -> FootholdKind {
    match k {
        foothold_t::KIND_FULL => FootholdKind::Full,
        foothold_t::KIND_PARTIAL => FootholdKind::Partial,
        foothold_t::KIND_LINE => FootholdKind::Line,
        foothold_t::KIND_POINT => FootholdKind::Point,
        _ => FootholdKind::Unknown,
    }
}

pub fn kind_to_msg(k: FootholdKind) -> i8 {
    match k {
        FootholdKind::Full => foothold_t::KIND_FULL,
        FootholdKind::Partial => foothold_t::KIND_PARTIAL,
        FootholdKind::Line => foothold_t::KIND_LINE,
        FootholdKind::Point => foothold_t::KIND_POINT,
        FootholdKind::Unknown => foothold_t::KIND_UNKNOWN,
    }
}

fn foothold_from_msg(f: &foothold_t) -> ConvexPolygon {
    let mut pts = [Vector2::zeros(); crate::polygon::MAX_VERTICES];
    let n = f.vertices.len().min(pts.len());
    for (p, v) in pts.iter_mut().zip(f.vertices.iter()) {
        *p = Vector2::new(v[0], v[1]);
    }
    ConvexPolygon::hull(&pts[..n])
}

pub fn foothold_to_msg(p: &ConvexPolygon, kind: FootholdKind, confidence: f64) -> foothold_t {
    foothold_t {
        kind: kind_to_msg(kind),
        confidence,
        num_vertices: p.len() as i32,
        vertices: p.vertices().iter().map(|v| [v.x, v.y]).collect(),
    }
}

fn step_from_msg(
    plan_id: i64,
    index: usize,
    s: &footstep_t,
    full_sole: &ConvexPolygon,
) -> Result<Footstep, PlanMessageError> {
    let side = match s.side {
        footstep_t::LEFT => Side::Left,
        footstep_t::RIGHT => Side::Right,
        side => {
            return Err(PlanMessageError::Side {
                plan_id,
                index,
                side,
            })
        }
    };
    let sole_pose = pose_from_msg(&s.sole_pose).ok_or(PlanMessageError::Pose { plan_id })?;
    let mut foothold = foothold_from_msg(&s.expected_foothold);
    let mut kind = kind_from_msg(s.expected_foothold.kind);
    if foothold.is_empty() {
        foothold = *full_sole;
        kind = FootholdKind::Unknown;
    }
    Ok(Footstep {
        side,
        sole_pose,
        swing_time: s.swing_time,
        transfer_time: s.transfer_time,
        swing_height: s.swing_height,
        foothold,
        foothold_kind: kind,
        explore: s.explore,
    })
}

/// A committed plan: (plan id, plan time [s], start feet, steps).
pub type CommittedPlan = (i64, f64, [Isometry3<f64>; 2], Vec<Footstep>);

pub fn plan_from_msg(
    p: &footstep_plan_t,
    full_sole: &ConvexPolygon,
) -> Result<CommittedPlan, PlanMessageError> {
    if p.status != footstep_plan_t::STATUS_OK && p.status != footstep_plan_t::STATUS_PARTIAL {
        return Err(PlanMessageError::Status {
            plan_id: p.plan_id,
            status: p.status,
            reason: p.reason.clone(),
        });
    }
    if p.num_steps < 0 || p.num_steps as usize != p.steps.len() {
        return Err(PlanMessageError::Count {
            plan_id: p.plan_id,
            num: p.num_steps,
            len: p.steps.len(),
        });
    }
    let start = [
        pose_from_msg(&p.start_feet[0]).ok_or(PlanMessageError::Pose { plan_id: p.plan_id })?,
        pose_from_msg(&p.start_feet[1]).ok_or(PlanMessageError::Pose { plan_id: p.plan_id })?,
    ];
    let steps = p
        .steps
        .iter()
        .enumerate()
        .map(|(i, s)| step_from_msg(p.plan_id, i, s, full_sole))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((p.plan_id, p.utime as f64 * 1e-6, start, steps))
}

/// An ATLAS_COMMAND answering the state of `utime`, reusing `msg`'s arrays.
pub fn fill_command(msg: &mut atlas_command_t, utime: i64, q: &[f64], cmd: &JointCommand) {
    let n = NUM_JOINTS;
    if msg.joint_names.len() != n {
        *msg = atlas_command_t {
            num_joints: n as i32,
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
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
            k_effort: vec![255; n],
            desired_controller_period_ms: 1,
            utime: 0,
        };
    }
    msg.utime = utime;
    for j in 0..n {
        msg.position[j] = q.get(j).copied().unwrap_or(0.0);
        msg.velocity[j] = cmd.velocity[j];
        msg.effort[j] = cmd.effort[j];
        msg.k_qd_p[j] = cmd.k_qd_p[j];
        msg.ff_f_d[j] = if cmd.feed_forward { 1.0 } else { 0.0 };
    }
}

fn state_code(core: &ControllerCore) -> (i8, &'static str) {
    match core.mode() {
        Mode::Hold => return (controller_status_t::STATE_HOLD, "hold"),
        Mode::SafeDamping => return (controller_status_t::STATE_SAFE_DAMPING, "safe_damping"),
        Mode::Active => {}
    }
    match core.walking().map(|w| w.phase()) {
        None => (controller_status_t::STATE_WAITING, "waiting"),
        Some(Phase::Standing) => (controller_status_t::STATE_STANDING, "standing"),
        Some(Phase::Transfer { .. }) => (controller_status_t::STATE_TRANSFER, "transfer"),
        Some(Phase::Swing { .. }) => (controller_status_t::STATE_SWING, "swing"),
        Some(Phase::Explore { .. }) => (controller_status_t::STATE_EXPLORE, "explore"),
        Some(Phase::ToStanding) => (controller_status_t::STATE_TO_STANDING, "to_standing"),
    }
}

fn v2(v: Vector2<f64>) -> [f64; 2] {
    [v.x, v.y]
}

/// CONTROLLER_STATUS from the core's state after a tick.
pub fn fill_status(
    msg: &mut controller_status_t,
    core: &ControllerCore,
    utime: i64,
    tick_us: f64,
    decode_errors: i64,
    time: f64,
) {
    let r = &core.report;
    let (state, name) = state_code(core);
    msg.utime = utime;
    msg.state = state;
    // Reuse the strings' buffers: this runs every tick.
    msg.state_name.clear();
    msg.state_name.push_str(name);
    msg.plan_id = core.plan_id();
    let (step_index, num_steps) = match core.walking() {
        Some(w) => match w.phase() {
            Phase::Transfer { step } | Phase::Swing { step } | Phase::Explore { step } => {
                (step as i32, w.steps().len() as i32)
            }
            _ => (-1, w.steps().len() as i32),
        },
        None => (-1, 0),
    };
    msg.step_index = step_index;
    msg.num_steps = num_steps;
    if msg.last_plan_rejection != core.last_rejection {
        msg.last_plan_rejection.clone_from(&core.last_rejection);
    }
    msg.icp = v2(r.icp);
    msg.icp_desired = v2(r.icp_desired);
    msg.cmp_desired = v2(r.cmp_desired);
    msg.cop = v2(r.cop_world);
    msg.cop_desired = v2(r.cop_qp_world);
    msg.com = [r.com.x, r.com.y, r.com.z];
    msg.com_velocity = [r.com_velocity.x, r.com_velocity.y, r.com_velocity.z];
    let contact = core
        .last_walking_output()
        .map(|o| o.in_contact)
        .unwrap_or([false; 2]);
    for side in 0..2 {
        let f = &core.footholds()[side];
        let fs: &mut foot_status_t = &mut msg.feet[side];
        fs.in_contact = contact[side];
        fs.current_foothold = foothold_to_msg(f.foothold(), f.kind(), 1.0);
        fs.exploration_phase = match f.phase(time) {
            ExplorationPhase::None => foot_status_t::EXPLORE_NONE,
            ExplorationPhase::Waiting => foot_status_t::EXPLORE_WAITING,
            ExplorationPhase::Running => foot_status_t::EXPLORE_RUNNING,
            ExplorationPhase::Done => foot_status_t::EXPLORE_DONE,
        };
        fs.exploration_time = f.exploration_time().unwrap_or(0.0);
        fs.num_crops = f.crops() as i32;
        fs.num_contact_points = if contact[side] { 4 } else { 0 };
        fs.cop_desired = r.cop_desired_sole[side].map(v2).unwrap_or([0.0; 2]);
        fs.fz = r.foot_fz[side];
        fs.cop = r.foot_cop_sole[side].map(v2).unwrap_or([0.0; 2]);
        if let Some(k) = core.kinematics() {
            fs.sole_pose = pose_to_msg(&k.sole_pose[side]);
        }
    }
    msg.momentum_weight = r.momentum_weight;
    msg.lunging = r.lunging;
    msg.qp_status = if r.qp_ok {
        controller_status_t::QP_OK
    } else {
        controller_status_t::QP_FAILED
    };
    msg.qp_iterations = r.qp_iterations as i32;
    msg.qp_solve_us = r.qp_solve_us;
    msg.tick_us = tick_us;
    let c = &core.counters;
    msg.ticks = c.ticks;
    msg.qp_failures = c.qp_failures;
    msg.nonfinite_rejected = c.nonfinite_rejected;
    msg.stale_state_events = c.stale_state_events;
    msg.safe_mode_entries = c.safe_mode_entries;
    msg.plans_accepted = c.plans_accepted;
    msg.plans_rejected = c.plans_rejected;
    msg.decode_errors = decode_errors;
}
