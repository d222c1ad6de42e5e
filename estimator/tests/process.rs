//! The estimator binary over LCM, fed by this test: it answers every
//! ATLAS_STATE with EST_ROBOT_STATE and ESTIMATOR_STATUS of the same utime,
//! flags bad messages, counts undecodable packets in PROCESS_STATUS, and a
//! restarted process re-initialises from kinematics.

mod support;

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crossbeam_channel::Receiver;
use estimator::faults;
use lcm::{Delivery, Lcm, Received};
use lcmtypes::bot_core::{quaternion_t, robot_state_t};
use lcmtypes::foothold::{atlas_state_t, estimator_status_t, imu_t, process_status_t, wrench_t};
use support::*;

const URL: &str = "udpm://239.255.76.67:17720?ttl=0";

struct Guard(Child);
impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn spawn() -> Guard {
    Guard(
        Command::new(env!("CARGO_BIN_EXE_estimator"))
            .args(["--lcm-url", URL, "--run-for-s", "120"])
            .stdout(Stdio::null())
            .spawn()
            .expect("spawn the estimator binary"),
    )
}

fn to_lcm(m: &Message) -> atlas_state_t {
    let w = |i: usize| wrench_t {
        force: m.wrench[i].force,
        torque: m.wrench[i].torque,
    };
    let o = m.imu.orientation_wxyz;
    atlas_state_t {
        utime: m.utime,
        num_joints: m.q.len() as i16,
        joint_name: m.names.iter().take(m.q.len()).cloned().collect(),
        joint_position: m.q.clone(),
        joint_velocity: if m.qd.len() == m.q.len() {
            m.qd.clone()
        } else {
            vec![0.0; m.q.len()]
        },
        joint_effort: vec![0.0; m.q.len()],
        foot_wrench: [w(0), w(1)],
        imu: imu_t {
            orientation: quaternion_t {
                w: o[0],
                x: o[1],
                y: o[2],
                z: o[3],
            },
            angular_velocity: m.imu.angular_velocity_imu,
            linear_acceleration: m.imu.linear_acceleration_imu,
        },
    }
}

struct Link {
    lcm: Lcm,
    est: Receiver<Received<robot_state_t>>,
    status: Receiver<Received<estimator_status_t>>,
    proc_status: Receiver<Received<process_status_t>>,
}

impl Link {
    /// Publish one state and wait for its answer (both messages, same utime).
    fn exchange(
        &mut self,
        m: &atlas_state_t,
        timeout: Duration,
    ) -> Option<(robot_state_t, estimator_status_t)> {
        self.lcm.publish("ATLAS_STATE", m).unwrap();
        let deadline = Instant::now() + timeout;
        let mut est = None;
        let mut st = None;
        while Instant::now() < deadline {
            self.lcm.handle_timeout(Duration::from_millis(2)).unwrap();
            while let Ok(r) = self.est.try_recv() {
                if r.msg.utime == m.utime {
                    est = Some(r.msg);
                }
            }
            while let Ok(r) = self.status.try_recv() {
                if r.msg.utime == m.utime {
                    st = Some(r.msg);
                }
            }
            if est.is_some() && st.is_some() {
                return est.zip(st);
            }
        }
        None
    }
}

#[test]
fn the_process_answers_flags_and_recovers() {
    let mut lcm = Lcm::new(Some(URL)).expect("LCM on the test URL");
    let (_a, est) = lcm
        .subscribe_channel::<robot_state_t>("EST_ROBOT_STATE", Delivery::Queue(4096))
        .unwrap();
    let (_b, status) = lcm
        .subscribe_channel::<estimator_status_t>("ESTIMATOR_STATUS", Delivery::Queue(4096))
        .unwrap();
    let (_c, proc_status) = lcm
        .subscribe_channel::<process_status_t>("PROCESS_STATUS", Delivery::Queue(256))
        .unwrap();
    let mut link = Link {
        lcm,
        est,
        status,
        proc_status,
    };
    let mut process = spawn();

    let mut robot = SwayRobot::new();
    let mut rng = Noise::new(17);
    let mut message = |k: i64| {
        let truth = robot.truth(k * 1000);
        let m = sense(
            &truth,
            robot.accel_world(k as f64 * 1e-3),
            &SensorNoise::typical(),
            &mut rng,
            [900.0, 890.0],
        );
        (m, truth)
    };

    // The process may still be subscribing: repeat the first state until answered.
    let (m0, _) = message(0);
    let startup = Instant::now();
    let first = loop {
        if let Some(a) = link.exchange(&to_lcm(&m0), Duration::from_millis(200)) {
            break a;
        }
        assert!(
            startup.elapsed() < Duration::from_secs(20),
            "the estimator never answered"
        );
    };
    assert!(first.1.faults & faults::REINITIALISED != 0);

    // Lockstep: every state is answered with its own utime.
    let mut rtt = Vec::new();
    let mut k = 1;
    while k < 1500 {
        let (m, truth) = message(k);
        let t0 = Instant::now();
        let (e, s) = link
            .exchange(&to_lcm(&m), Duration::from_secs(2))
            .unwrap_or_else(|| panic!("no answer to tick {k}"));
        rtt.push(t0.elapsed().as_secs_f64() * 1e6);
        assert_eq!(s.faults, 0, "tick {k}");
        assert_eq!(e.num_joints, 30);
        assert_eq!(e.joint_name[21], "l_leg_kny");
        assert_eq!(s.in_contact, [true, true]);
        let v = &e.twist.linear_velocity;
        let dv = ((v.x - truth.v_world.x).powi(2)
            + (v.y - truth.v_world.y).powi(2)
            + (v.z - truth.v_world.z).powi(2))
        .sqrt();
        if k > 500 {
            assert!(dv < 0.06, "tick {k}: velocity error {dv}");
        }
        k += 1;
    }
    rtt.sort_by(|a, b| a.total_cmp(b));
    eprintln!(
        "round trip ATLAS_STATE -> EST_ROBOT_STATE over LCM: median {:.0} us, p99 {:.0} us",
        rtt[rtt.len() / 2],
        rtt[rtt.len() * 99 / 100]
    );

    // Bad messages: each answered, each flagged.
    let (mut m, _) = message(k);
    m.q[20] = f64::NAN;
    let (_, s) = link
        .exchange(&to_lcm(&m), Duration::from_secs(2))
        .expect("answer to a NaN message");
    assert!(s.faults & faults::NONFINITE != 0);
    k += 1;
    let (mut m, _) = message(k);
    m.q.clear();
    let (_, s) = link
        .exchange(&to_lcm(&m), Duration::from_secs(2))
        .expect("answer to empty arrays");
    assert!(s.faults & faults::MISSING_SENSOR != 0);
    k += 1;
    // Undecodable packets on ATLAS_STATE are counted, not answered.
    for _ in 0..3 {
        link.lcm
            .publish_raw("ATLAS_STATE", b"not an atlas_state_t")
            .unwrap();
    }
    let (m, _) = message(k);
    let (_, s) = link
        .exchange(&to_lcm(&m), Duration::from_secs(2))
        .expect("answer after garbage");
    assert_eq!(s.faults, 0);
    k += 1;
    // Time backwards (the sim restarted): re-initialised.
    let (m, truth) = message(k - 1000);
    let (e, s) = link
        .exchange(&to_lcm(&m), Duration::from_secs(2))
        .expect("answer to time going backwards");
    assert_eq!(s.faults, faults::TIME_BACKWARDS | faults::REINITIALISED);
    assert!((e.pose.translation.z - truth.p_world.z).abs() < 2e-3);
    k -= 999;

    // The heartbeat reports the decode errors and the faults.
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut beat = None;
    while Instant::now() < deadline && beat.is_none() {
        let (m, _) = message(k);
        link.exchange(&to_lcm(&m), Duration::from_secs(2))
            .expect("answer");
        k += 1;
        while let Ok(r) = link.proc_status.try_recv() {
            if r.msg.name == "estimator" && r.msg.decode_errors >= 3 {
                beat = Some(r.msg);
            }
        }
    }
    let beat = beat.expect("PROCESS_STATUS with the decode errors within 5 s");
    assert_eq!(beat.pid, process.0.id() as i32);
    assert!(beat.ticks > 1000);

    // Restart the process mid-session: it re-initialises from kinematics.
    drop(process);
    process = spawn();
    let (m, truth) = message(k);
    let startup = Instant::now();
    let (e, s) = loop {
        if let Some(a) = link.exchange(&to_lcm(&m), Duration::from_millis(200)) {
            break a;
        }
        assert!(
            startup.elapsed() < Duration::from_secs(20),
            "the restarted estimator never answered"
        );
    };
    assert_eq!(s.faults, faults::REINITIALISED);
    assert_eq!(s.messages, 1, "a fresh process");
    assert!(
        (e.pose.translation.z - truth.p_world.z).abs() < 2e-3,
        "height from kinematics"
    );
    let q = &e.pose.rotation;
    let r =
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
    assert!(r.angle_to(&truth.world_r_pelvis) < 0.5f64.to_radians());
    drop(process);
}
