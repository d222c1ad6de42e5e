//! Operator commands against a stand-in session on LCM: a thread that
//! publishes SIM_TRUTH, CONTROLLER_STATUS and TERRAIN_MAP, answers plan
//! requests (first with a foreign answer, then the right one), and records
//! what the commands send. The real planner and controller are exercised by
//! the end-to-end tests once they exist; here the protocol is the subject.

use std::process::{Command, Output};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use lcm::Delivery;
use lcmtypes::bot_core::position_3d_t;
use lcmtypes::foothold::{
    controller_status_t, foothold_t, footstep_plan_request_t, footstep_plan_t, footstep_t,
    plan_control_t, sim_command_t, sim_truth_t, terrain_map_t, terrain_object_t,
};
use lcmtypes::Message;

fn url(port: u16) -> String {
    format!("udpm://239.255.76.67:{port}?ttl=0")
}

fn pose(x: f64, y: f64, yaw: f64) -> position_3d_t {
    let mut p = position_3d_t::default();
    p.translation.x = x;
    p.translation.y = y;
    p.rotation.w = (yaw / 2.0).cos();
    p.rotation.z = (yaw / 2.0).sin();
    p
}

#[derive(Default)]
struct Seen {
    requests: Vec<footstep_plan_request_t>,
    answered: Vec<footstep_plan_t>,
    committed: Vec<Vec<u8>>,
    stops: Vec<plan_control_t>,
    pushes: Vec<sim_command_t>,
}

/// The plan the stand-in planner makes for a goal: steps every 0.25 m, the
/// second one on a line foothold, or NO_PATH beyond 5 m.
fn answer(req: &footstep_plan_request_t) -> footstep_plan_t {
    let gx = req.goal[0];
    if gx > 5.0 {
        return footstep_plan_t {
            plan_id: 900,
            request_id: req.request_id,
            status: footstep_plan_t::STATUS_NO_PATH,
            reason: "goal beyond the terrain".into(),
            start_feet: req.start_feet.clone(),
            ..Default::default()
        };
    }
    let n = ((gx / 0.25).ceil() as i32).max(1) + 1;
    let steps = (0..n)
        .map(|i| {
            let side = if i % 2 == 0 {
                footstep_t::LEFT
            } else {
                footstep_t::RIGHT
            };
            let y = if side == footstep_t::LEFT {
                0.11
            } else {
                -0.11
            };
            let x = ((i + 1) as f64 * 0.25).min(gx);
            let expected = if i == 1 {
                foothold_t {
                    kind: foothold_t::KIND_LINE,
                    confidence: 0.8,
                    num_vertices: 2,
                    vertices: vec![[0.04, -0.06], [0.04, 0.06]],
                }
            } else {
                foothold_t {
                    kind: foothold_t::KIND_FULL,
                    confidence: 1.0,
                    num_vertices: 4,
                    vertices: vec![
                        [-0.09, -0.067],
                        [0.17, -0.067],
                        [0.17, 0.067],
                        [-0.09, 0.067],
                    ],
                }
            };
            footstep_t {
                id: i,
                side,
                sole_pose: pose(x, y, 0.0),
                swing_time: 0.6,
                transfer_time: 0.25,
                swing_height: 0.1,
                expected_foothold: expected,
                explore: i == 1,
                feasible: true,
                reason: String::new(),
            }
        })
        .collect::<Vec<_>>();
    footstep_plan_t {
        utime: 1,
        plan_id: 500 + req.request_id % 100,
        request_id: req.request_id,
        status: footstep_plan_t::STATUS_OK,
        reason: String::new(),
        start_feet: req.start_feet.clone(),
        num_steps: steps.len() as i32,
        steps,
        planning_time: 0.012,
        cost: 3.5,
    }
}

/// Feet the stand-in controller reports (and, 1 cm off, the sim's truth).
fn controller_feet() -> [position_3d_t; 2] {
    [pose(0.0, 0.1115, 0.0), pose(0.0, -0.1115, 0.0)]
}

fn stand_in_session(
    port: u16,
    stop: Arc<AtomicBool>,
    seen: Arc<Mutex<Seen>>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let mut lcm = lcm::Lcm::new(Some(&url(port))).expect("LCM on the loopback route");
        let (_a, requests) = lcm
            .subscribe_channel::<footstep_plan_request_t>(
                "FOOTSTEP_PLAN_REQUEST",
                Delivery::Queue(16),
            )
            .unwrap();
        let (_b, committed) = lcm
            .subscribe_channel::<footstep_plan_t>("COMMITTED_FOOTSTEP_PLAN", Delivery::Queue(16))
            .unwrap();
        let (_c, stops) = lcm
            .subscribe_channel::<plan_control_t>("STOP_WALKING", Delivery::Queue(16))
            .unwrap();
        let (_d, pushes) = lcm
            .subscribe_channel::<sim_command_t>("SIM_COMMAND", Delivery::Queue(16))
            .unwrap();
        let mut status = controller_status_t {
            plan_id: 77,
            ..Default::default()
        };
        for (f, p) in status.feet.iter_mut().zip(controller_feet()) {
            f.sole_pose = p;
            f.in_contact = true;
        }
        let mut truth = sim_truth_t::default();
        for (f, p) in truth.feet.iter_mut().zip(controller_feet()) {
            f.sole_pose = p;
            f.sole_pose.translation.x += 0.01;
        }
        let block = terrain_object_t {
            id: 1,
            kind: terrain_object_t::KIND_BLOCK,
            pose: {
                let mut p = pose(0.5, 0.1, 0.3);
                p.translation.z = 0.05;
                p
            },
            size: [0.4, 0.2, 0.15],
        };
        let terrain = terrain_map_t {
            utime: 1,
            map_id: 1,
            num_objects: 1,
            objects: vec![block],
            ..Default::default()
        };
        let mut last_slow = Instant::now() - Duration::from_secs(1);
        while !stop.load(Ordering::Relaxed) {
            lcm.publish("CONTROLLER_STATUS", &status).unwrap();
            lcm.publish("SIM_TRUTH", &truth).unwrap();
            if last_slow.elapsed() > Duration::from_millis(300) {
                lcm.publish("TERRAIN_MAP", &terrain).unwrap();
                last_slow = Instant::now();
            }
            lcm.handle_timeout(Duration::from_millis(20)).unwrap();
            let mut s = seen.lock().unwrap();
            for r in requests.try_iter() {
                // Someone else's answer first: the command must skip it.
                let mut foreign = answer(&r.msg);
                foreign.request_id += 1;
                foreign.steps.truncate(1);
                foreign.num_steps = foreign.steps.len() as i32;
                lcm.publish("FOOTSTEP_PLAN_RESPONSE", &foreign).unwrap();
                let a = answer(&r.msg);
                lcm.publish("FOOTSTEP_PLAN_RESPONSE", &a).unwrap();
                s.requests.push(r.msg);
                s.answered.push(a);
            }
            for c in committed.try_iter() {
                s.committed.push(c.msg.encode().unwrap());
            }
            s.stops.extend(stops.try_iter().map(|r| r.msg));
            s.pushes.extend(pushes.try_iter().map(|r| r.msg));
        }
    })
}

fn foothold(port: u16, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_foothold"))
        .args(["--lcm-url", &url(port)])
        .args(args)
        .output()
        .expect("foothold runs")
}

fn wait_for(seen: &Mutex<Seen>, what: &str, f: impl Fn(&Seen) -> bool) {
    let deadline = Instant::now() + Duration::from_secs(3);
    while !f(&seen.lock().unwrap()) {
        assert!(
            Instant::now() < deadline,
            "stand-in session never saw {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "a PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |o: usize| u32::from_be_bytes(bytes[o..o + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn plan_commit_stop_push_against_a_session() {
    let port = 17830;
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("foothold-operator-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let seen = Arc::new(Mutex::new(Seen::default()));
    let session = stand_in_session(port, stop.clone(), seen.clone());
    std::thread::sleep(Duration::from_millis(300));

    let plan_file = dir.join("plan.json");
    let png = dir.join("plan.png");
    let out = foothold(
        port,
        &[
            "plan",
            "--goal",
            "1.0,0,0",
            "--save",
            plan_file.to_str().unwrap(),
            "--png",
            png.to_str().unwrap(),
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "plan failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    {
        let s = seen.lock().unwrap();
        assert_eq!(s.requests.len(), 1);
        let r = &s.requests[0];
        assert_eq!(r.mode, footstep_plan_request_t::MODE_GOAL);
        assert_eq!(r.goal, [1.0, 0.0, 0.0]);
        // The controller's estimate, not the sim's truth (1 cm off).
        assert_eq!(r.start_feet[0].translation.x, 0.0);
        assert_eq!(r.start_feet[1].translation.y, -0.1115);
        let a = &s.answered[0];
        assert!(stdout.contains(&format!("plan {}", a.plan_id)), "{stdout}");
        // One table row per step of the right answer (the foreign one had 1).
        let rows = stdout
            .lines()
            .filter(|l| l.contains(" left ") || l.contains(" right "))
            .count();
        assert_eq!(rows, a.steps.len(), "{stdout}");
        assert!(
            stdout.contains(" line "),
            "the expected line foothold is shown: {stdout}"
        );
    }
    let (w, h) = png_size(&std::fs::read(&png).expect("a plan picture"));
    assert_eq!((w, h), (1200, 900));

    // Commit the saved plan: byte-identical to what the planner sent.
    let out = foothold(port, &["commit", plan_file.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "commit: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    wait_for(&seen, "COMMITTED_FOOTSTEP_PLAN", |s| {
        !s.committed.is_empty()
    });
    {
        let s = seen.lock().unwrap();
        assert_eq!(s.committed[0], s.answered[0].encode().unwrap());
    }

    // A refused plan is reported, saved, and not committed.
    let bad = dir.join("bad.json");
    let out = foothold(
        port,
        &[
            "plan",
            "--goal",
            "9,0,0",
            "--save",
            bad.to_str().unwrap(),
            "--png",
            dir.join("bad.png").to_str().unwrap(),
        ],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("goal beyond the terrain"));
    let out = foothold(port, &["commit", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not committing"));

    // An edited plan file that no longer fits the type is refused.
    let text = std::fs::read_to_string(&plan_file).unwrap();
    std::fs::write(
        dir.join("edited.json"),
        text.replace("\"swing_time\"", "\"swing_tme\""),
    )
    .unwrap();
    let out = foothold(port, &["commit", dir.join("edited.json").to_str().unwrap()]);
    assert!(!out.status.success());

    let out = foothold(port, &["stop", "--reason", "test"]);
    assert!(
        out.status.success(),
        "stop: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    wait_for(&seen, "STOP_WALKING", |s| !s.stops.is_empty());

    let out = foothold(
        port,
        &[
            "push",
            "0,-80,5",
            "--duration",
            "0.25",
            "--point",
            "0,0,0.1",
        ],
    );
    assert!(
        out.status.success(),
        "push: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    wait_for(&seen, "SIM_COMMAND", |s| !s.pushes.is_empty());
    let out = foothold(
        port,
        &["push", "0,60,0", "--duration", "0.1", "--at", "12.5"],
    );
    assert!(
        out.status.success(),
        "push --at: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    wait_for(&seen, "SIM_COMMAND at a sim time", |s| s.pushes.len() >= 2);
    let out = foothold(
        port,
        &[
            "push",
            "0,60,0",
            "--duration",
            "0.1",
            "--after-lift-off",
            "right",
            "--delay",
            "0.05",
        ],
    );
    assert!(
        out.status.success(),
        "push --after-lift-off: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    wait_for(&seen, "SIM_COMMAND after a lift-off", |s| {
        s.pushes.len() >= 3
    });

    stop.store(true, Ordering::Relaxed);
    session.join().unwrap();
    let s = seen.lock().unwrap();
    assert_eq!(s.committed.len(), 1, "only the good plan was committed");
    assert_eq!(s.stops[0].command, plan_control_t::STOP);
    assert_eq!(s.stops[0].plan_id, 77, "stop names the plan being walked");
    assert_eq!(s.stops[0].reason, "test");
    let p = &s.pushes[0];
    assert_eq!(p.command, sim_command_t::PUSH);
    assert_eq!(p.force, [0.0, -80.0, 5.0]);
    assert_eq!(p.point, [0.0, 0.0, 0.1]);
    assert_eq!(p.duration, 0.25);
    assert_eq!(p.body, "pelvis");
    let at = &s.pushes[1];
    assert_eq!(at.command, sim_command_t::PUSH_AT);
    assert_eq!(at.utime, 12_500_000, "the start sim time rides in utime");
    assert_eq!(at.force, [0.0, 60.0, 0.0]);
    let lift_off = &s.pushes[2];
    assert_eq!(lift_off.command, sim_command_t::PUSH_AFTER_LIFT_OFF);
    assert_eq!(lift_off.foot, sim_command_t::RIGHT);
    assert_eq!(lift_off.delay, 0.05);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_session_is_a_clear_error_within_the_timeout() {
    let t0 = Instant::now();
    let out = foothold(17831, &["plan", "--goal", "1,0,0", "--timeout", "1"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no CONTROLLER_STATUS or SIM_TRUTH"), "{err}");
    assert!(t0.elapsed() < Duration::from_secs(5));
    let out = foothold(17831, &["push", "1,2", "--duration", "1"]);
    assert!(!out.status.success());
    let out = foothold(17831, &["push", "1,2,3", "--duration", "-1"]);
    assert!(!out.status.success());
    // a delay needs a lift-off to count from, and cannot be negative
    let out = foothold(
        17831,
        &["push", "1,2,3", "--duration", "1", "--delay", "0.1"],
    );
    assert!(!out.status.success());
    let out = foothold(
        17831,
        &[
            "push",
            "1,2,3",
            "--duration",
            "1",
            "--after-lift-off",
            "left",
            "--delay=-1",
        ],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--delay"));
}
