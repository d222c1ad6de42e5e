//! Every channel the controller reads and writes, and its run loop.
//!
//! | channel | type | direction | rate | when it goes wrong |
//! |---|---|---|---|---|
//! | EST_ROBOT_STATE | bot_core.robot_state_t | in, keep-latest | 1 kHz | stale beyond `stale_after` (real time) or `lost_after` (lockstep): safe damping, counted |
//! | COMMITTED_FOOTSTEP_PLAN | foothold.footstep_plan_t | in | on demand | checked; a rejection is reported with its reason |
//! | STOP_WALKING | foothold.plan_control_t | in | on demand | stops at the next double support |
//! | ATLAS_COMMAND | bot_core.atlas_command_t | out | one per state acted on, same utime (older states left waiting are skipped) | never non-finite |
//! | CONTROLLER_STATUS | foothold.controller_status_t | out | every `status_every` ticks | |
//! | PROCESS_STATUS | foothold.process_status_t | out | 1 Hz wall | |
//!
//! Malformed packets on any input are counted (per subscription) and dropped.

use crate::core::{ControllerCore, Mode};
use crate::messages::{fill_command, fill_status, plan_from_msg};
use crate::robot_state::{JointMap, RobotState};
use anyhow::{Context, Result};
use lcm::{Delivery, Lcm, Subscription};
use lcmtypes::bot_core::{atlas_command_t, robot_state_t};
use lcmtypes::foothold::{controller_status_t, footstep_plan_t, plan_control_t, process_status_t};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::tick_stats::TickStats;

pub const EST_ROBOT_STATE: &str = "EST_ROBOT_STATE";
pub const COMMITTED_FOOTSTEP_PLAN: &str = "COMMITTED_FOOTSTEP_PLAN";
pub const STOP_WALKING: &str = "STOP_WALKING";
pub const ATLAS_COMMAND: &str = "ATLAS_COMMAND";
pub const CONTROLLER_STATUS: &str = "CONTROLLER_STATUS";
pub const PROCESS_STATUS: &str = "PROCESS_STATUS";

#[derive(Clone, Debug)]
pub struct IoSettings {
    pub url: Option<String>,
    /// Real time: EST_ROBOT_STATE older than this means safe damping (DESIGN: 20 ms).
    pub realtime: bool,
    pub stale_after: Duration,
    /// Lockstep: no state for this long (wall) means the inputs stopped.
    pub lost_after: Duration,
    pub status_every: u32,
    /// Stop after this much sim time [s].
    pub max_time: Option<f64>,
}

impl Default for IoSettings {
    fn default() -> Self {
        Self {
            url: None,
            realtime: false,
            stale_after: Duration::from_millis(20),
            lost_after: Duration::from_secs(2),
            status_every: 1,
            max_time: None,
        }
    }
}

/// Run the controller until `stop` is set (or the time limit).
pub fn run(core: &mut ControllerCore, settings: IoSettings, stop: &AtomicBool) -> Result<()> {
    let mut lcm = Lcm::new(settings.url.as_deref()).context("opening LCM")?;
    let (state_sub, states) =
        lcm.subscribe_channel::<robot_state_t>(EST_ROBOT_STATE, Delivery::KeepLatest)?;
    let (plan_sub, plans) =
        lcm.subscribe_channel::<footstep_plan_t>(COMMITTED_FOOTSTEP_PLAN, Delivery::Queue(16))?;
    let (stop_sub, stops) =
        lcm.subscribe_channel::<plan_control_t>(STOP_WALKING, Delivery::Queue(16))?;
    let subs: [&Subscription; 3] = [&state_sub, &plan_sub, &stop_sub];

    let mut state = RobotState::new();
    let mut map = JointMap::default();
    let mut command = atlas_command_t::default();
    let mut status = controller_status_t::default();
    let mut heartbeat = process_status_t {
        name: "controller".into(),
        pid: std::process::id() as i32,
        ..Default::default()
    };
    let mut last_state_wall: Option<Instant> = None;
    let mut last_heartbeat = Instant::now();
    let mut ticks_at_heartbeat = 0i64;
    let mut bad_states = 0i64;
    let full_sole = crate::sole::full_sole();
    let mut q_joints = [0.0; model::atlas::NUM_JOINTS];
    // State in to command out, and the QP solve within it [µs].
    let mut qp_failures_seen = 0i64;
    let mut tick_stats = TickStats::new(20_000);
    let mut qp_stats = TickStats::new(20_000);

    while !stop.load(Ordering::Relaxed) {
        // Drain what waits, so a tick slower than the input acts on the newest state and a
        // backlog cannot hide that the input has stopped.
        if lcm.handle_timeout(Duration::from_millis(5))? {
            lcm.handle_pending()?;
        }
        while let Ok(p) = plans.try_recv() {
            match plan_from_msg(&p.msg, &full_sole) {
                Ok((id, t, start, steps)) => match core.commit_plan(id, t, &start, steps) {
                    Ok(()) => eprintln!("controller: plan {id} accepted"),
                    Err(e) => eprintln!("controller: plan {id} rejected: {e}"),
                },
                Err(e) => {
                    core.counters.plans_rejected += 1;
                    core.last_rejection = e.to_string();
                    eprintln!("controller: plan rejected: {e}");
                }
            }
        }
        while let Ok(_s) = stops.try_recv() {
            core.stop_walking();
        }
        if let Ok(r) = states.try_recv() {
            let t0 = Instant::now();
            match state.update_from(&r.msg, &mut map) {
                Ok(()) => {
                    last_state_wall = Some(t0);
                    let cmd = core.step(&state);
                    for (j, q) in q_joints.iter_mut().enumerate() {
                        *q = state.q[7 + j];
                    }
                    fill_command(&mut command, state.utime, &q_joints, &cmd);
                    lcm.publish(ATLAS_COMMAND, &command)?;
                    let tick_us = t0.elapsed().as_secs_f64() * 1e6;
                    tick_stats.record(tick_us);
                    if core.counters.qp_failures > qp_failures_seen {
                        qp_failures_seen = core.counters.qp_failures;
                        if qp_failures_seen <= 10 {
                            eprintln!(
                                "controller: QP failed at t={:.3} s ({} so far): {}",
                                state.time, qp_failures_seen, core.last_error
                            );
                        }
                    }
                    if core.report.qp_ok {
                        qp_stats.record(core.report.qp_solve_us);
                        if core.report.qp_full_problem && core.counters.qp_full_problem_ticks <= 10
                        {
                            eprintln!(
                                "controller: the reduced QP path failed at t={:.3} s ({} so \
                                 far); solved as the full problem in {:.0} us",
                                state.time,
                                core.counters.qp_full_problem_ticks,
                                core.report.qp_solve_us
                            );
                        }
                    }
                    if core.counters.ticks % settings.status_every.max(1) as i64 == 0 {
                        let errors: u64 = subs.iter().map(|s| s.stats().decode_errors()).sum();
                        fill_status(
                            &mut status,
                            core,
                            state.utime,
                            tick_us,
                            errors as i64 + bad_states,
                            state.time,
                        );
                        lcm.publish(CONTROLLER_STATUS, &status)?;
                    }
                    if settings.max_time.is_some_and(|m| state.time >= m) {
                        break;
                    }
                }
                Err(e) => {
                    bad_states += 1;
                    if bad_states <= 10 {
                        eprintln!("controller: EST_ROBOT_STATE refused: {e}");
                    }
                    core.enter_safe_mode(&format!("bad state: {e}"), false);
                    // Answer the state anyway so a lockstep sim is not left waiting.
                    let cmd = core.damping_command();
                    fill_command(&mut command, r.msg.utime, &q_joints, &cmd);
                    lcm.publish(ATLAS_COMMAND, &command)?;
                }
            }
        }
        let limit = if settings.realtime {
            settings.stale_after
        } else {
            settings.lost_after
        };
        if let Some(t) = last_state_wall {
            if t.elapsed() > limit && core.mode() != Mode::SafeDamping {
                core.enter_safe_mode("EST_ROBOT_STATE went stale", true);
                eprintln!(
                    "controller: EST_ROBOT_STATE stale for {:?}: safe damping",
                    t.elapsed()
                );
            }
        }
        if last_heartbeat.elapsed() >= Duration::from_secs(1) {
            let dt = last_heartbeat.elapsed().as_secs_f64();
            heartbeat.utime = state.utime;
            heartbeat.wall_time = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_micros() as i64);
            heartbeat.rate_hz = (core.counters.ticks - ticks_at_heartbeat) as f64 / dt;
            heartbeat.ticks = core.counters.ticks;
            heartbeat.decode_errors = subs
                .iter()
                .map(|s| s.stats().decode_errors() as i64)
                .sum::<i64>()
                + bad_states;
            heartbeat.health = match core.mode() {
                Mode::Active => process_status_t::HEALTH_OK,
                Mode::Hold => process_status_t::HEALTH_WARN,
                Mode::SafeDamping => process_status_t::HEALTH_ERROR,
            };
            heartbeat.message = format!(
                "{} qp_failures={} qp_full_problem={} stale={} rejected_plans={} {}",
                status.state_name,
                core.counters.qp_failures,
                core.counters.qp_full_problem_ticks,
                core.counters.stale_state_events,
                core.counters.plans_rejected,
                core.last_error
            );
            lcm.publish(PROCESS_STATUS, &heartbeat)?;
            ticks_at_heartbeat = core.counters.ticks;
            last_heartbeat = Instant::now();
        }
    }
    eprintln!(
        "controller: tick (state in to command out): {}; QP solve: {}; {} ticks solved \
         as the full problem, {} failed",
        tick_stats.summary(),
        qp_stats.summary(),
        core.counters.qp_full_problem_ticks,
        core.counters.qp_failures
    );
    Ok(())
}
