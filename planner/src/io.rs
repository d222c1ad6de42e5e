//! The planner process's interface, declared in one place, and its step
//! core [`PlannerNode`] that turns received bytes into answers without
//! knowing about sockets.
//!
//! | channel | type | direction | when |
//! |---|---|---|---|
//! | FOOTSTEP_PLAN_REQUEST | foothold.footstep_plan_request_t | in | on demand |
//! | TERRAIN_MAP | foothold.terrain_map_t | in | 1 Hz and on change; the latest is kept |
//! | FOOTSTEP_PLAN_RESPONSE | foothold.footstep_plan_t | out | one per request, malformed ones included |
//! | PROCESS_STATUS | foothold.process_status_t | out | 1 Hz |
//!
//! A request that cannot be decoded is answered with STATUS_BAD_REQUEST
//! and request_id -1. A request for the map's terrain before any
//! TERRAIN_MAP arrived is held for the first map, at most [`MAP_WAIT`],
//! and then answered with STATUS_BAD_REQUEST. The map never goes stale:
//! the planner plans on the last one it got, and says which.

use std::panic::{catch_unwind, AssertUnwindSafe};

use lcmtypes::bot_core::position_3d_t;
use lcmtypes::foothold::{
    foothold_t, footstep_plan_request_t, footstep_plan_t, footstep_t, planner_parameters_t,
    process_status_t, terrain_map_t,
};
use lcmtypes::Message;
use scenario::terrain_map::{from_position, from_terrain_map, to_position};
use scenario::{FootholdKind, TerrainGeometry};

use crate::parameters::{ParameterError, PlannerParameters};
use crate::types::{
    FootPose, FootholdPrior, OperatorStep, Plan, PlanRequest, PlanStatus, PlannedStep, Side, Task,
};

pub const FOOTSTEP_PLAN_REQUEST: &str = "FOOTSTEP_PLAN_REQUEST";
pub const TERRAIN_MAP: &str = "TERRAIN_MAP";
pub const FOOTSTEP_PLAN_RESPONSE: &str = "FOOTSTEP_PLAN_RESPONSE";
pub const PROCESS_STATUS: &str = "PROCESS_STATUS";
/// PROCESS_STATUS period [s].
pub const STATUS_PERIOD: f64 = 1.0;
/// The process name in PROCESS_STATUS.
pub const PROCESS_NAME: &str = "planner";
/// How long a request for the map's terrain waits for the first TERRAIN_MAP [s]: a
/// session's first request can come before the planner has heard the sim's first map
/// (the walk test once got "no TERRAIN_MAP received yet" so).
pub const MAP_WAIT: f64 = 3.0;
/// At most this many requests wait for a map; more are answered at once.
pub const MAX_HELD_REQUESTS: usize = 16;

/// Parameters from a message: a field of 0 means the one in `defaults`; negative or
/// non-finite values are errors naming the field.
pub fn parameters_from_msg(
    m: &planner_parameters_t,
    defaults: &PlannerParameters,
) -> Result<PlannerParameters, ParameterError> {
    let mut p = defaults.clone();
    let fields: [(&'static str, f64, &mut f64); 11] = [
        ("max_step_length", m.max_step_length, &mut p.max_step_length),
        ("max_step_width", m.max_step_width, &mut p.max_step_width),
        ("min_step_width", m.min_step_width, &mut p.min_step_width),
        ("max_step_yaw", m.max_step_yaw, &mut p.max_step_yaw),
        ("max_step_height", m.max_step_height, &mut p.max_step_height),
        ("swing_time", m.swing_time, &mut p.swing_time),
        ("transfer_time", m.transfer_time, &mut p.transfer_time),
        ("swing_height", m.swing_height, &mut p.swing_height),
        (
            "min_foothold_area",
            m.min_foothold_area,
            &mut p.min_foothold_area,
        ),
        (
            "heuristic_weight",
            m.heuristic_weight,
            &mut p.heuristic_weight,
        ),
        ("time_budget", m.time_budget, &mut p.time_budget),
    ];
    for (name, v, slot) in fields {
        if !v.is_finite() || v < 0.0 {
            return Err(ParameterError {
                name,
                reason: format!("must be 0 (default) or positive and finite, got {v}"),
            });
        }
        if v > 0.0 {
            *slot = v;
        }
    }
    match m.max_steps {
        0 => {}
        n if n < 0 => {
            return Err(ParameterError {
                name: "max_steps",
                reason: format!("must be 0 (default) or positive, got {n}"),
            })
        }
        n => p.max_steps = n as usize,
    }
    // A request's own width limit is a limit: no second, wider search.
    if m.max_step_width > 0.0 && m.max_step_width != defaults.max_step_width {
        p.wide_step_width = 0.0;
    }
    // A request's swing time below the fast swing pulls the fast swing down with it.
    if m.swing_time > 0.0 {
        p.fast_swing_time = p.fast_swing_time.min(p.swing_time);
    }
    // A narrower maximum width moves the nominal width inside the range.
    p.nominal_step_width = p
        .nominal_step_width
        .clamp(p.min_step_width, p.max_step_width.max(p.min_step_width));
    p.validate()?;
    Ok(p)
}

/// The parameters as a message (all fields set).
pub fn parameters_to_msg(p: &PlannerParameters) -> planner_parameters_t {
    planner_parameters_t {
        max_step_length: p.max_step_length,
        max_step_width: p.max_step_width,
        min_step_width: p.min_step_width,
        max_step_yaw: p.max_step_yaw,
        max_step_height: p.max_step_height,
        swing_time: p.swing_time,
        transfer_time: p.transfer_time,
        swing_height: p.swing_height,
        min_foothold_area: p.min_foothold_area,
        heuristic_weight: p.heuristic_weight,
        time_budget: p.time_budget,
        max_steps: p.max_steps as i32,
    }
}

fn yaw_of(p: &position_3d_t) -> f64 {
    let q = &p.rotation;
    (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z))
}

fn foot_from_msg(p: &position_3d_t, what: &str) -> Result<FootPose, String> {
    from_position(p).map_err(|e| format!("{what}: {e}"))?;
    Ok(FootPose::new(
        p.translation.x,
        p.translation.y,
        p.translation.z,
        yaw_of(p),
    ))
}

/// A flat sole pose as a message pose.
pub fn foot_to_msg(f: &FootPose) -> position_3d_t {
    to_position(&scenario::model::flat_pose(f.x, f.y, f.z, f.yaw))
}

/// A request from its message; the error is the reason for STATUS_BAD_REQUEST.
pub fn request_from_msg(m: &footstep_plan_request_t) -> Result<PlanRequest, String> {
    let start_feet = [
        foot_from_msg(&m.start_feet[0], "start_feet[LEFT]")?,
        foot_from_msg(&m.start_feet[1], "start_feet[RIGHT]")?,
    ];
    let task = match m.mode {
        footstep_plan_request_t::MODE_GOAL => {
            let [x, y, yaw] = m.goal;
            if !(x.is_finite() && y.is_finite() && yaw.is_finite()) {
                return Err(format!("goal [{x}, {y}, {yaw}] is not finite"));
            }
            Task::Goal { x, y, yaw }
        }
        footstep_plan_request_t::MODE_CHECK_STEPS => {
            if m.num_steps < 0 || m.num_steps as usize != m.steps.len() {
                return Err(format!(
                    "num_steps is {} but {} steps are present",
                    m.num_steps,
                    m.steps.len()
                ));
            }
            if m.steps.is_empty() {
                return Err("MODE_CHECK_STEPS with no steps".into());
            }
            let mut steps = Vec::with_capacity(m.steps.len());
            for (i, s) in m.steps.iter().enumerate() {
                let side = Side::from_index(s.side)
                    .ok_or_else(|| format!("steps[{i}].side is {}, not LEFT or RIGHT", s.side))?;
                let f = foot_from_msg(&s.sole_pose, &format!("steps[{i}].sole_pose"))?;
                steps.push(OperatorStep {
                    side,
                    x: f.x,
                    y: f.y,
                    yaw: f.yaw,
                });
            }
            Task::CheckSteps(steps)
        }
        other => {
            return Err(format!(
                "mode {other} is neither MODE_GOAL nor MODE_CHECK_STEPS"
            ))
        }
    };
    Ok(PlanRequest {
        request_id: m.request_id,
        start_feet,
        first_side: Side::from_index(m.first_side),
        task,
        foothold_prior: FootholdPrior::Terrain,
    })
}

/// What a TERRAIN_MAP says of the footholds.
fn foothold_prior(code: i8) -> Result<FootholdPrior, String> {
    match code {
        terrain_map_t::FOOTHOLDS_FROM_MAP => Ok(FootholdPrior::Terrain),
        terrain_map_t::FOOTHOLDS_UNKNOWN => Ok(FootholdPrior::Unknown),
        other => Err(format!(
            "footholds {other} is neither FOOTHOLDS_FROM_MAP nor FOOTHOLDS_UNKNOWN"
        )),
    }
}

fn foothold_to_msg(s: &PlannedStep) -> foothold_t {
    foothold_t {
        kind: s.foothold.kind.code(),
        confidence: s.foothold.confidence,
        num_vertices: s.foothold.vertices_sole.len() as i32,
        vertices: s.foothold.vertices_sole.clone(),
    }
}

/// A plan as its message.
pub fn plan_to_msg(plan: &Plan, request_id: i64, plan_id: i64, utime: i64) -> footstep_plan_t {
    let steps: Vec<footstep_t> = plan
        .steps
        .iter()
        .enumerate()
        .map(|(i, s)| footstep_t {
            id: i as i32,
            side: s.side.index() as i8,
            sole_pose: foot_to_msg(&s.pose),
            swing_time: s.swing_time,
            transfer_time: s.transfer_time,
            swing_height: s.swing_height,
            expected_foothold: foothold_to_msg(s),
            explore: s.explore,
            feasible: s.feasible,
            reason: ascii(&s.reason),
        })
        .collect();
    footstep_plan_t {
        utime,
        plan_id,
        request_id,
        status: plan.status.code(),
        reason: ascii(&plan.reason),
        start_feet: [
            foot_to_msg(&plan.start_feet[0]),
            foot_to_msg(&plan.start_feet[1]),
        ],
        num_steps: steps.len() as i32,
        steps,
        planning_time: plan.planning_time,
        cost: plan.cost,
    }
}

/// Channel and field strings stay ASCII (DESIGN §2).
fn ascii(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii() { c } else { '?' })
        .collect()
}

/// Counters the status message reports.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Counters {
    pub requests: u64,
    pub answered_ok: u64,
    pub answered_failure: u64,
    pub decode_errors: u64,
    pub maps: u64,
    pub bad_maps: u64,
}

/// A request for the map's terrain that came before any map.
struct HeldRequest {
    bytes: Vec<u8>,
    utime: i64,
    /// Wall time it came [s].
    since: f64,
}

/// The planner's step core: the latest map, and one answer per request.
pub struct PlannerNode {
    /// What a request's parameters of 0 stand for.
    defaults: PlannerParameters,
    map: Option<(i64, TerrainGeometry, FootholdPrior)>,
    held: Vec<HeldRequest>,
    next_plan_id: i64,
    pub counters: Counters,
    last_message: String,
}

impl Default for PlannerNode {
    fn default() -> Self {
        Self::new()
    }
}

impl PlannerNode {
    pub fn new() -> Self {
        Self::with_defaults(PlannerParameters::default())
    }

    /// A node whose requests default to `defaults` (checked when planning).
    pub fn with_defaults(defaults: PlannerParameters) -> Self {
        PlannerNode {
            defaults,
            map: None,
            held: Vec::new(),
            next_plan_id: 1,
            counters: Counters::default(),
            last_message: "waiting for requests".into(),
        }
    }

    /// Keeps a received TERRAIN_MAP (if it decodes and is valid).
    pub fn on_terrain_map(&mut self, bytes: &[u8]) -> Result<(), String> {
        let m = terrain_map_t::decode(bytes).map_err(|e| {
            self.counters.decode_errors += 1;
            format!("malformed TERRAIN_MAP: {e}")
        })?;
        let objects = from_terrain_map(&m).map_err(|e| {
            self.counters.bad_maps += 1;
            format!("TERRAIN_MAP {} rejected: {e}", m.map_id)
        })?;
        let prior = foothold_prior(m.footholds).map_err(|e| {
            self.counters.bad_maps += 1;
            format!("TERRAIN_MAP {} rejected: {e}", m.map_id)
        })?;
        self.counters.maps += 1;
        self.map = Some((m.map_id, TerrainGeometry::new(&objects), prior));
        Ok(())
    }

    /// The id of the map in use, if any.
    pub fn map_id(&self) -> Option<i64> {
        self.map.as_ref().map(|(id, _, _)| *id)
    }

    /// Takes a FOOTSTEP_PLAN_REQUEST that came at wall time `now` [s] and answers it, or
    /// holds it (no answer yet) when it asks for the map's terrain before any map came:
    /// [`PlannerNode::due_answers`] answers it once a map is in, or after [`MAP_WAIT`].
    pub fn take_request(&mut self, bytes: &[u8], utime: i64, now: f64) -> Option<footstep_plan_t> {
        let wants_map = footstep_plan_request_t::decode(bytes)
            .is_ok_and(|m| m.terrain_source == footstep_plan_request_t::TERRAIN_FROM_MAP);
        if wants_map && self.map.is_none() && self.held.len() < MAX_HELD_REQUESTS {
            self.held.push(HeldRequest {
                bytes: bytes.to_vec(),
                utime,
                since: now,
            });
            self.last_message = format!("{} requests wait for a TERRAIN_MAP", self.held.len());
            return None;
        }
        Some(self.on_request(bytes, utime))
    }

    /// The answers to held requests that are due at wall time `now` [s]: all of them once
    /// a map is in, and those that have waited [`MAP_WAIT`] without one.
    pub fn due_answers(&mut self, now: f64) -> Vec<footstep_plan_t> {
        let mut answers = Vec::new();
        for h in std::mem::take(&mut self.held) {
            if self.map.is_some() || now - h.since >= MAP_WAIT {
                answers.push(self.on_request(&h.bytes, h.utime));
            } else {
                self.held.push(h);
            }
        }
        answers
    }

    /// Answers one FOOTSTEP_PLAN_REQUEST at once. Never panics: malformed input and
    /// even an internal failure give a plan with a failure status and reason.
    /// The plan carries the request's `utime` (the operator's sim time), so the
    /// controller judges its age on the robot's clock; `utime` is the fallback for
    /// requests too broken to read.
    pub fn on_request(&mut self, bytes: &[u8], utime: i64) -> footstep_plan_t {
        let utime = footstep_plan_request_t::decode(bytes).map_or(utime, |r| r.utime);
        self.counters.requests += 1;
        let plan_id = self.next_plan_id;
        self.next_plan_id += 1;
        let started = std::time::Instant::now();
        let (request_id, plan) = match catch_unwind(AssertUnwindSafe(|| self.answer(bytes))) {
            Ok(r) => r,
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                (
                    -1,
                    Plan::failure(
                        PlanStatus::BadRequest,
                        format!("internal planner error: {what}"),
                        unset_feet(),
                    ),
                )
            }
        };
        let mut plan = plan;
        if plan.planning_time == 0.0 {
            plan.planning_time = started.elapsed().as_secs_f64();
        }
        if plan.status == PlanStatus::Ok {
            self.counters.answered_ok += 1;
        } else {
            self.counters.answered_failure += 1;
        }
        self.last_message = format!(
            "request {request_id}: {:?} with {} steps in {:.1} ms",
            plan.status,
            plan.steps.len(),
            plan.planning_time * 1e3
        );
        plan_to_msg(&plan, request_id, plan_id, utime)
    }

    fn answer(&mut self, bytes: &[u8]) -> (i64, Plan) {
        let m = match footstep_plan_request_t::decode(bytes) {
            Ok(m) => m,
            Err(e) => {
                self.counters.decode_errors += 1;
                return (
                    -1,
                    Plan::failure(
                        PlanStatus::BadRequest,
                        format!("malformed FOOTSTEP_PLAN_REQUEST: {e}"),
                        unset_feet(),
                    ),
                );
            }
        };
        let request = match request_from_msg(&m) {
            Ok(r) => r,
            Err(e) => {
                return (
                    m.request_id,
                    Plan::failure(PlanStatus::BadRequest, e, unset_feet()),
                )
            }
        };
        let params = match parameters_from_msg(&m.parameters, &self.defaults) {
            Ok(p) => p,
            Err(e) => {
                return (
                    m.request_id,
                    Plan::failure(PlanStatus::BadParameters, e.to_string(), request.start_feet),
                )
            }
        };
        let inline;
        let mut request = request;
        let terrain = match m.terrain_source {
            footstep_plan_request_t::TERRAIN_INLINE => match from_terrain_map(&m.terrain)
                .map_err(|e| e.to_string())
                .and_then(|objects| Ok((objects, foothold_prior(m.terrain.footholds)?)))
            {
                Ok((objects, prior)) => {
                    inline = TerrainGeometry::new(&objects);
                    request.foothold_prior = prior;
                    &inline
                }
                Err(e) => {
                    return (
                        m.request_id,
                        Plan::failure(
                            PlanStatus::BadRequest,
                            format!("inline terrain: {e}"),
                            request.start_feet,
                        ),
                    )
                }
            },
            footstep_plan_request_t::TERRAIN_FROM_MAP => match &self.map {
                Some((_, t, prior)) => {
                    request.foothold_prior = *prior;
                    t
                }
                None => {
                    let why = format!(
                        "no TERRAIN_MAP received (a held request waits up to {MAP_WAIT} s); \
                         send one or put the terrain inline"
                    );
                    let failure = Plan::failure(PlanStatus::BadRequest, why, request.start_feet);
                    return (m.request_id, failure);
                }
            },
            other => {
                return (
                    m.request_id,
                    Plan::failure(
                        PlanStatus::BadRequest,
                        format!("terrain_source {other} is unknown"),
                        request.start_feet,
                    ),
                )
            }
        };
        (m.request_id, crate::plan::plan(&request, terrain, &params))
    }

    /// The heartbeat.
    pub fn status(&self, utime: i64, wall_time: i64, rate_hz: f64, ticks: i64) -> process_status_t {
        let health = if self.map.is_none() {
            process_status_t::HEALTH_WARN
        } else {
            process_status_t::HEALTH_OK
        };
        let c = &self.counters;
        process_status_t {
            utime,
            wall_time,
            name: PROCESS_NAME.into(),
            pid: std::process::id() as i32,
            health,
            message: ascii(&format!(
                "map {}; {} requests ({} ok, {} failed); {}",
                self.map_id()
                    .map_or("none".to_string(), |id| id.to_string()),
                c.requests,
                c.answered_ok,
                c.answered_failure,
                self.last_message
            )),
            rate_hz,
            ticks,
            decode_errors: c.decode_errors as i64,
        }
    }
}

fn unset_feet() -> [FootPose; 2] {
    [FootPose::new(0.0, 0.0, 0.0, 0.0); 2]
}

/// The kind of a foothold message.
pub fn foothold_kind(m: &foothold_t) -> Option<FootholdKind> {
    FootholdKind::from_code(m.kind)
}
