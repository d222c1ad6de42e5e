//! The controller process when its input stops (issue 6): in real-time mode an
//! EST_ROBOT_STATE older than 20 ms means safe joint damping, said in PROCESS_STATUS and
//! counted; every ATLAS_COMMAND it sent is finite, within the effort limits, and
//! answers a state. The states come from this test over LCM, with no sim.

use anyhow::{ensure, Context, Result};
use foothold_tests::{private_lcm_url, ProcessGuard};
use lcm::{Delivery, Lcm};
use lcmtypes::bot_core::{atlas_command_t, robot_state_t};
use lcmtypes::foothold::process_status_t;
use model::atlas::JOINT_NAMES;
use std::time::{Duration, Instant};

/// Atlas upright with its knees bent, both feet loaded, at `utime`.
fn standing_state(utime: i64) -> robot_state_t {
    let mut m = robot_state_t {
        utime,
        num_joints: JOINT_NAMES.len() as i16,
        joint_name: JOINT_NAMES.iter().map(|n| n.to_string()).collect(),
        joint_position: JOINT_NAMES
            .iter()
            .map(|n| match &n[2..] {
                "leg_hpy" => -0.2,
                "leg_kny" => 0.4,
                "leg_aky" => -0.2,
                _ => 0.0,
            })
            .collect(),
        joint_velocity: vec![0.0; JOINT_NAMES.len()],
        joint_effort: vec![0.0; JOINT_NAMES.len()],
        ..Default::default()
    };
    m.pose.translation.z = 0.93;
    m.pose.rotation.w = 1.0;
    m.force_torque.l_foot_force_z = 780.0;
    m.force_torque.r_foot_force_z = 780.0;
    m
}

#[test]
fn stale_state_input_means_safe_damping_said_in_the_status() -> Result<()> {
    let url = private_lcm_url()?;
    let mut lcm = Lcm::new(Some(&url)).with_context(|| format!("opening {url}"))?;
    let (_c, commands) =
        lcm.subscribe_channel::<atlas_command_t>("ATLAS_COMMAND", Delivery::Queue(1 << 14))?;
    let (_p, statuses) =
        lcm.subscribe_channel::<process_status_t>("PROCESS_STATUS", Delivery::Queue(256))?;
    let _controller = ProcessGuard::spawn("controller", &["--realtime", "--stale-ms", "20"], &url)?;
    std::thread::sleep(Duration::from_millis(300));

    // 0.5 s of states at 1 kHz, then nothing.
    let start = Instant::now();
    let mut sent = 0i64;
    while start.elapsed() < Duration::from_millis(500) {
        sent += 1;
        lcm.publish("EST_ROBOT_STATE", &standing_state(sent * 1000))?;
        lcm.handle_timeout(Duration::from_micros(900))?;
    }
    let limits = {
        let m = model::atlas::model()?;
        model::atlas::joint_limits(&m)
    };
    // The 1 Hz heartbeat after the stop must say safe damping, with one stale event.
    let stopped = Instant::now();
    let mut said = None;
    let mut answered = 0;
    while stopped.elapsed() < Duration::from_secs(4) && said.is_none() {
        lcm.handle_timeout(Duration::from_millis(20))?;
        while let Ok(c) = commands.try_recv() {
            answered += 1;
            let c = c.msg;
            ensure!(
                c.utime > 0 && c.utime <= sent * 1000,
                "a command answering no state: utime {}",
                c.utime
            );
            for (j, e) in c.effort.iter().enumerate() {
                ensure!(
                    e.is_finite() && e.abs() <= limits[j].effort + 1e-6,
                    "{} effort {e} beyond its limit",
                    JOINT_NAMES[j]
                );
            }
        }
        while let Ok(s) = statuses.try_recv() {
            if s.msg.name == "controller" && stopped.elapsed() > Duration::from_millis(100) {
                said = Some(s.msg);
            }
        }
    }
    let s = said.context("no PROCESS_STATUS from the controller after its input stopped")?;
    // The controller acts on the newest state and skips older ones, so on a loaded
    // machine it answers fewer (99 of 410 beside three busy loops on two cores).
    ensure!(answered > 20, "only {answered} of {sent} states answered");
    ensure!(
        s.health == process_status_t::HEALTH_ERROR,
        "health {} after the input stopped: {}",
        s.health,
        s.message
    );
    // At least the one at the end; a loaded machine may stall this publisher too.
    let stale: i64 = s
        .message
        .split("stale=")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .with_context(|| format!("no stale count in {:?}", s.message))?;
    ensure!(stale >= 1, "the stale event is not counted: {}", s.message);
    Ok(())
}
