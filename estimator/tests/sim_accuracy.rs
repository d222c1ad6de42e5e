//! Multi-process accuracy against SIM_TRUTH (issue 5): the `sim` process
//! (lockstep, its default sensor noise on), the `estimator` process, and this
//! test as the PD helper. The helper answers each EST_ROBOT_STATE with an
//! ATLAS_COMMAND of the same utime, the way the controller does, so the
//! estimator is in the loop. The robot stands still for 10 s, then sways
//! sideways and bobs for 6 s.
//!
//! Needs the sim binary in the same target directory:
//! `cargo build --release -p sim --bins`, then
//! `cargo test --release -p estimator --test sim_accuracy -- --nocapture`.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use lcm::{Delivery, Lcm};
use lcmtypes::bot_core::{atlas_command_t, robot_state_t};
use lcmtypes::foothold::{atlas_state_t, estimator_status_t, process_status_t, sim_truth_t};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

const STAND_S: f64 = 10.5;
const END_S: f64 = 16.5;
const SETTLE_S: f64 = 0.5;

struct Guard(&'static str, Child);
impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.1.kill();
        let _ = self.1.wait();
        eprintln!("stopped {}", self.0);
    }
}

fn sim_binary() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("target/<profile>");
    let p = dir.join("sim");
    assert!(
        p.exists(),
        "the sim binary is missing at {}: build it first with `cargo build {}-p sim --bins`",
        p.display(),
        if dir.ends_with("release") {
            "--release "
        } else {
            ""
        }
    );
    p
}

const NAMES: [&str; 30] = model::atlas::JOINT_NAMES;

/// Joint PD targets: the scenario's standing pose, then a lateral sway
/// (hip and ankle roll together keep the soles flat) and a knee bob.
fn posture(t: f64, stand: &[f64; 30]) -> [f64; 30] {
    let mut q = *stand;
    if t > STAND_S {
        let s = t - STAND_S;
        let ramp = (s / 1.0).min(1.0);
        let w = 2.0 * std::f64::consts::PI / 2.0;
        let roll = 0.05 * ramp * (w * s).sin();
        let bob = 0.08 * ramp * (0.5 - 0.5 * (2.0 * w * s).cos());
        for side in ["l", "r"] {
            for (name, d) in [
                ("leg_hpx", roll),
                ("leg_akx", -roll),
                ("leg_kny", bob),
                ("leg_hpy", -0.5 * bob),
                ("leg_aky", -0.5 * bob),
            ] {
                let k = NAMES
                    .iter()
                    .position(|n| *n == format!("{side}_{name}"))
                    .unwrap();
                q[k] += d;
            }
        }
    }
    q
}

fn command_template(stand: &[f64; 30]) -> atlas_command_t {
    let n = 30;
    let mut kp = vec![0.0; n];
    let mut kd = vec![0.0; n];
    for (k, name) in NAMES.iter().enumerate() {
        // DESIGN §6's stable joint PD set; wry2 locked by the sim.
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
    atlas_command_t {
        utime: 0,
        num_joints: n as i32,
        joint_names: NAMES.iter().map(|s| s.to_string()).collect(),
        position: stand.to_vec(),
        velocity: vec![0.0; n],
        effort: vec![0.0; n],
        k_q_p: kp,
        k_q_i: vec![0.0; n],
        k_qd_p: kd,
        k_f_p: vec![0.0; n],
        ff_qd: vec![0.0; n],
        ff_qd_d: vec![0.0; n],
        ff_f_d: vec![0.0; n],
        ff_const: vec![0.0; n],
        k_effort: vec![255; n],
        desired_controller_period_ms: 1,
    }
}

fn quat(q: &lcmtypes::bot_core::quaternion_t) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))
}
fn v3(v: &lcmtypes::bot_core::vector_3d_t) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// What one multi-process session recorded.
struct Session {
    est: Vec<robot_state_t>,
    truth: HashMap<i64, sim_truth_t>,
    /// Estimates older than the newest ATLAS_STATE by more than one tick.
    stale: usize,
    /// Faults other than REINITIALISED seen in ESTIMATOR_STATUS.
    status_faults: i32,
    /// utimes of ESTIMATOR_STATUS with REINITIALISED.
    reinitialised_at: Vec<i64>,
    statuses: usize,
    both_in_contact: usize,
    process_status_seen: usize,
    /// The gyro bias ESTIMATOR_STATUS reported last while standing.
    gyro_bias_standing: Option<[f64; 3]>,
}

fn spawn_estimator(url: &str) -> Guard {
    Guard(
        "estimator",
        Command::new(env!("CARGO_BIN_EXE_estimator"))
            .args(["--lcm-url", url, "--run-for-s", "600"])
            .stdout(Stdio::null())
            .spawn()
            .expect("spawn estimator"),
    )
}

/// Run sim + estimator with this test as the PD helper; optionally kill and
/// restart the estimator process once sim time passes `restart_at_s`.
fn run_session(url: &str, restart_at_s: Option<f64>) -> Session {
    let start_joints = scenario::model::RobotStart::default().joints;
    let mut stand = [0.0; 30];
    for (k, n) in NAMES.iter().enumerate() {
        stand[k] = start_joints.get(*n).copied().unwrap_or(0.0);
    }

    let mut lcm = Lcm::new(Some(url))
        .expect("LCM on the test URL (is the route 239.255.0.0/16 dev lo installed?)");
    let q = Delivery::Queue(1 << 16);
    let (_s1, est_rx) = lcm
        .subscribe_channel::<robot_state_t>("EST_ROBOT_STATE", q)
        .unwrap();
    let (_s2, truth_rx) = lcm
        .subscribe_channel::<sim_truth_t>("SIM_TRUTH", q)
        .unwrap();
    let (_s3, atlas_rx) = lcm
        .subscribe_channel::<atlas_state_t>("ATLAS_STATE", q)
        .unwrap();
    let (_s4, status_rx) = lcm
        .subscribe_channel::<estimator_status_t>("ESTIMATOR_STATUS", q)
        .unwrap();
    let (_s5, proc_rx) = lcm
        .subscribe_channel::<process_status_t>("PROCESS_STATUS", Delivery::Queue(1024))
        .unwrap();

    let mut estimator = Some(spawn_estimator(url));
    let mut restart_at_s = restart_at_s;
    let mut sim = Guard(
        "sim",
        Command::new(sim_binary())
            .args([
                "--lcm-url",
                url,
                "--scenario",
                "flat",
                "--lockstep",
                "--max-time",
                &END_S.to_string(),
                "--startup-timeout",
                "60",
                "--command-timeout",
                "30",
            ])
            .stdout(Stdio::null())
            .spawn()
            .expect("spawn sim"),
    );

    let mut cmd = command_template(&stand);
    let mut out = Session {
        est: Vec::new(),
        truth: HashMap::new(),
        stale: 0,
        status_faults: 0,
        reinitialised_at: Vec::new(),
        statuses: 0,
        both_in_contact: 0,
        process_status_seen: 0,
        gyro_bias_standing: None,
    };
    let mut latest_atlas = i64::MIN;
    let deadline = Instant::now() + Duration::from_secs(900);
    loop {
        assert!(
            Instant::now() < deadline,
            "multi-process run did not finish in 900 s"
        );
        lcm.handle_timeout(Duration::from_millis(5)).unwrap();
        while let Ok(r) = atlas_rx.try_recv() {
            latest_atlas = latest_atlas.max(r.msg.utime);
        }
        while let Ok(r) = truth_rx.try_recv() {
            out.truth.insert(r.msg.utime, r.msg);
        }
        while let Ok(r) = status_rx.try_recv() {
            out.statuses += 1;
            if r.msg.faults & estimator_status_t::FAULT_REINITIALISED != 0 {
                out.reinitialised_at.push(r.msg.utime);
            }
            out.status_faults |= r.msg.faults & !estimator_status_t::FAULT_REINITIALISED;
            if r.msg.in_contact == [true, true] {
                out.both_in_contact += 1;
            }
            if (r.msg.utime as f64) * 1e-6 < STAND_S {
                out.gyro_bias_standing = Some(r.msg.gyro_bias);
            }
        }
        while let Ok(r) = proc_rx.try_recv() {
            if r.msg.name == "estimator" {
                out.process_status_seen += 1;
            }
        }
        while let Ok(r) = est_rx.try_recv() {
            let m = r.msg;
            // At most one tick old: the estimate answers the newest sensor message.
            if m.utime < latest_atlas - 1000 {
                out.stale += 1;
            }
            if restart_at_s.is_some_and(|t| m.utime as f64 * 1e-6 >= t) {
                // Kill the process instead of answering; the sim waits in
                // lockstep, republishing its state for the new process.
                restart_at_s = None;
                drop(estimator.take());
                estimator = Some(spawn_estimator(url));
                continue;
            }
            cmd.utime = m.utime;
            cmd.position = posture(m.utime as f64 * 1e-6, &stand).to_vec();
            lcm.publish("ATLAS_COMMAND", &cmd).unwrap();
            out.est.push(m);
        }
        if let Ok(Some(status)) = sim.1.try_wait() {
            assert!(status.success(), "sim exited with {status}");
            break;
        }
    }
    let t_end = Instant::now() + Duration::from_millis(300);
    while Instant::now() < t_end {
        lcm.handle_timeout(Duration::from_millis(10)).unwrap();
        while let Ok(r) = truth_rx.try_recv() {
            out.truth.insert(r.msg.utime, r.msg);
        }
    }
    drop(estimator);
    out
}

#[test]
fn accuracy_against_sim_truth_with_default_noise() {
    let session = run_session("udpm://239.255.76.67:17710?ttl=0", None);
    let Session {
        est,
        truth,
        stale,
        status_faults,
        statuses,
        both_in_contact: in_contact_ticks,
        process_status_seen: proc_seen,
        gyro_bias_standing,
        ..
    } = &session;
    let (stale, status_faults, statuses, in_contact_ticks, proc_seen) = (
        *stale,
        *status_faults,
        *statuses,
        *in_contact_ticks,
        *proc_seen,
    );
    // Pair estimates with truth by utime.
    let mut pairs = Vec::new();
    for e in est {
        if let Some(t) = truth.get(&e.utime) {
            pairs.push((e, t));
        }
    }
    assert!(
        pairs.len() as f64 > 0.9 * END_S * 1000.0,
        "only {} estimate/truth pairs of {} estimates",
        pairs.len(),
        est.len()
    );
    assert!(
        !pairs.iter().any(|(_, t)| t.fallen),
        "the robot fell: the PD helper failed, not the estimator"
    );

    let (mut sv, mut n) = (0.0, 0.0);
    let mut ori_max = 0.0f64;
    let (mut sv_stand, mut n_stand, mut sv_sway, mut n_sway) = (0.0, 0.0, 0.0, 0.0);
    let mut drift_max = 0.0f64;
    let mut base: Option<(Vector3<f64>, Vector3<f64>)> = None;
    let mut sway_speed_max = 0.0f64;
    for (e, t) in &pairs {
        let time = e.utime as f64 * 1e-6;
        if time < SETTLE_S {
            continue;
        }
        let dv =
            (v3(&e.twist.linear_velocity) - v3(&t.pelvis_twist.linear_velocity)).norm_squared();
        sv += dv;
        n += 1.0;
        if time < STAND_S {
            sv_stand += dv;
            n_stand += 1.0;
            let pe = v3(&e.pose.translation);
            let pt = v3(&t.pelvis_pose.translation);
            let (pe0, pt0) = *base.get_or_insert((pe, pt));
            drift_max = drift_max.max(((pe - pe0) - (pt - pt0)).norm());
        } else {
            sv_sway += dv;
            n_sway += 1.0;
            sway_speed_max = sway_speed_max.max(v3(&t.pelvis_twist.linear_velocity).norm());
        }
        ori_max = ori_max.max(
            quat(&e.pose.rotation)
                .angle_to(&quat(&t.pelvis_pose.rotation))
                .to_degrees(),
        );
    }
    let rms = (sv / n).sqrt();
    eprintln!(
        "sim accuracy: {} pairs; pelvis velocity rms error {:.4} m/s (standing {:.4}, swaying {:.4}; sway speed up to {:.3} m/s); \
         orientation error max {:.3} deg; standing drift max {:.4} m over {:.1} s; stale estimates {stale}; \
         ESTIMATOR_STATUS {statuses} (both feet in contact {in_contact_ticks}); PROCESS_STATUS {proc_seen}; faults seen {status_faults:#x}",
        pairs.len(),
        rms,
        (sv_stand / n_stand).sqrt(),
        (sv_sway / n_sway).sqrt(),
        sway_speed_max,
        ori_max,
        drift_max,
        STAND_S - SETTLE_S
    );
    assert!(
        sway_speed_max > 0.05,
        "the sway must actually move the pelvis ({sway_speed_max} m/s)"
    );
    assert!(rms < 0.02, "pelvis velocity rms error {rms} m/s");
    assert!(ori_max < 0.5, "orientation error {ori_max} deg");
    assert!(drift_max < 0.01, "standing drift {drift_max} m");
    assert_eq!(stale, 0, "estimates more than one tick old");
    assert!(proc_seen >= 1, "no PROCESS_STATUS from the estimator");
    // The run stops on the last estimate; its status may still be in flight.
    assert!(
        statuses <= est.len() && est.len() - statuses <= 1,
        "one ESTIMATOR_STATUS per estimate: {statuses} statuses for {} estimates",
        est.len()
    );
    assert_eq!(status_faults, 0, "faults flagged on clean sim input");
    // The sim adds its default bias to each gyro axis (IMU and pelvis axes coincide);
    // after 10 s standing the estimate has found it (about 10 % noise).
    let bias = scenario::model::SensorNoise::default()
        .imu_angular_velocity
        .bias;
    let found = gyro_bias_standing.expect("an ESTIMATOR_STATUS while standing");
    eprintln!("gyro bias: the sim's {bias:e} rad/s per axis, estimated {found:?}");
    assert!(
        found.iter().all(|b| (b - bias).abs() < 0.4 * bias.abs()),
        "gyro bias estimated {found:?} rad/s, the sim's is {bias:e} per axis"
    );
}

/// The estimator process killed and restarted mid-session: the new process
/// re-initialises from kinematics and is accurate again at once.
#[test]
fn a_restarted_estimator_reinitialises_mid_session() {
    let restart_s = 5.0;
    let s = run_session("udpm://239.255.76.67:17711?ttl=0", Some(restart_s));
    assert_eq!(s.stale, 0);
    assert_eq!(s.status_faults, 0, "no faults but the re-initialisations");
    assert_eq!(
        s.reinitialised_at.len(),
        2,
        "at start and after the restart: {:?}",
        s.reinitialised_at
    );
    let t_re = s.reinitialised_at[1];
    assert!(
        (t_re as f64 * 1e-6 - restart_s).abs() < 0.01,
        "re-initialised at {t_re}"
    );
    let after: Vec<_> = s
        .est
        .iter()
        .filter(|e| e.utime >= t_re)
        .filter_map(|e| s.truth.get(&e.utime).map(|t| (e, t)))
        .collect();
    assert!(after.len() > 5000);
    let (e0, t0) = after[0];
    let dz = (e0.pose.translation.z - t0.pelvis_pose.translation.z).abs();
    let dori = quat(&e0.pose.rotation)
        .angle_to(&quat(&t0.pelvis_pose.rotation))
        .to_degrees();
    let (mut sv, mut n) = (0.0, 0.0);
    for (e, t) in &after {
        sv += (v3(&e.twist.linear_velocity) - v3(&t.pelvis_twist.linear_velocity)).norm_squared();
        n += 1.0;
    }
    let rms = (sv / n).sqrt();
    eprintln!("after the restart: height error {dz:.4} m, orientation error {dori:.3} deg, velocity rms {rms:.4} m/s over {} ticks", after.len());
    assert!(dz < 0.005, "height from kinematics: error {dz} m");
    assert!(dori < 0.5, "orientation from the IMU: error {dori} deg");
    assert!(rms < 0.02, "velocity rms after restart {rms}");
}
