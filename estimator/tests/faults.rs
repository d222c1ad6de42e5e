//! Fault injection: every kind of bad input is flagged, never panics, and the
//! estimator recovers (re-initialising from kinematics where it must).

mod support;

use estimator::{faults, Estimator, EstimatorSettings, RobotStateEstimate};
use support::*;

const WEIGHT: [f64; 2] = [900.0, 890.0];

type Spoiler = Box<dyn Fn(&mut Message)>;

struct Rig {
    robot: SwayRobot,
    est: Estimator<LegChain>,
    rng: Noise,
    k: i64,
}

impl Rig {
    fn new() -> Self {
        Self {
            robot: SwayRobot::new(),
            est: Estimator::new(EstimatorSettings::default(), LegChain, joint_names()).unwrap(),
            rng: Noise::new(5),
            k: 0,
        }
    }
    fn message(&mut self, utime: i64) -> (Message, Truth) {
        let truth = self.robot.truth(utime);
        let msg = sense(
            &truth,
            self.robot.accel_world(utime as f64 * 1e-6),
            &SensorNoise::typical(),
            &mut self.rng,
            WEIGHT,
        );
        (msg, truth)
    }
    /// Run `n` good ticks; returns the faults of the last one.
    fn good(&mut self, n: i64) -> i32 {
        let mut f = 0;
        for _ in 0..n {
            let (msg, _) = self.message(self.k * 1000);
            f = self.est.step(&msg.view()).1.faults;
            self.k += 1;
        }
        f
    }
    /// One tick with the message altered by `spoil`.
    fn bad(&mut self, spoil: impl FnOnce(&mut Message)) -> (RobotStateEstimate, i32) {
        let (mut msg, _) = self.message(self.k * 1000);
        spoil(&mut msg);
        self.k += 1;
        let (out, st) = self.est.step(&msg.view());
        (out.clone(), st.faults)
    }
}

fn assert_finite(out: &RobotStateEstimate) {
    let v = out
        .pelvis_position_world
        .iter()
        .chain(out.pelvis_linear_velocity_world.iter())
        .chain(out.pelvis_angular_velocity_world.iter())
        .chain(out.pelvis_orientation_world.coords.iter())
        .chain(out.joint_position.iter())
        .chain(out.joint_velocity.iter())
        .chain(out.joint_effort.iter());
    for x in v {
        assert!(x.is_finite(), "non-finite output {out:?}");
    }
}

/// After a fault, a second of good data brings the estimate back to truth.
fn assert_recovers(rig: &mut Rig) {
    assert_eq!(rig.good(1000), 0, "clean again after the fault");
    let (msg, truth) = rig.message(rig.k * 1000);
    let (out, st) = rig.est.step(&msg.view());
    rig.k += 1;
    assert_eq!(st.faults, 0);
    assert!(
        (out.pelvis_linear_velocity_world - truth.v_world).norm() < 0.05,
        "velocity recovered"
    );
    assert!(out.pelvis_orientation_world.angle_to(&truth.world_r_pelvis) < 0.5f64.to_radians());
    assert!((out.pelvis_position_world.z - truth.p_world.z).abs() < 0.01);
}

#[test]
fn nan_in_each_input_is_flagged_and_ignored() {
    let spoilers: Vec<(&str, Spoiler)> = vec![
        ("joint position", Box::new(|m| m.q[20] = f64::NAN)),
        ("joint velocity", Box::new(|m| m.qd[27] = f64::INFINITY)),
        ("joint effort", Box::new(|m| m.tau[3] = f64::NAN)),
        ("foot force", Box::new(|m| m.wrench[0].force[2] = f64::NAN)),
        (
            "foot torque",
            Box::new(|m| m.wrench[1].torque[1] = f64::NEG_INFINITY),
        ),
        (
            "imu orientation",
            Box::new(|m| m.imu.orientation_wxyz[2] = f64::NAN),
        ),
        (
            "imu gyro",
            Box::new(|m| m.imu.angular_velocity_imu[0] = f64::NAN),
        ),
        (
            "imu accel",
            Box::new(|m| m.imu.linear_acceleration_imu[2] = f64::NAN),
        ),
    ];
    for (what, spoil) in spoilers {
        let mut rig = Rig::new();
        rig.good(800);
        for _ in 0..20 {
            let (out, f) = rig.bad(&spoil);
            assert!(f & faults::NONFINITE != 0, "{what}: flags {f:#x}");
            assert!(f & faults::REINITIALISED == 0, "{what}: no re-init needed");
            assert_finite(&out);
            assert!(out.valid);
        }
        assert_recovers(&mut rig);
        let (msg, _) = rig.message(rig.k * 1000);
        assert!(
            rig.est.step(&msg.view()).1.rejected >= 20,
            "{what}: counted"
        );
    }
}

#[test]
fn missing_or_short_arrays_are_flagged() {
    let spoilers: Vec<(&str, Spoiler)> = vec![
        (
            "all joints empty",
            Box::new(|m| {
                m.names.clear();
                m.q.clear();
                m.qd.clear();
                m.tau.clear();
            }),
        ),
        ("positions short", Box::new(|m| m.q.truncate(12))),
        ("velocities empty", Box::new(|m| m.qd.clear())),
        ("efforts empty", Box::new(|m| m.tau.clear())),
        (
            "a joint name unknown",
            Box::new(|m| m.names[21] = "l_leg_knee".into()),
        ),
        (
            "imu zero quaternion",
            Box::new(|m| m.imu.orientation_wxyz = [0.0; 4]),
        ),
    ];
    for (what, spoil) in spoilers {
        let mut rig = Rig::new();
        rig.good(800);
        for _ in 0..50 {
            let (out, f) = rig.bad(&spoil);
            assert!(f & faults::MISSING_SENSOR != 0, "{what}: flags {f:#x}");
            assert_finite(&out);
        }
        assert_recovers(&mut rig);
    }
}

#[test]
fn velocities_missing_for_a_while_still_track() {
    // Positions alone keep the joint filter (and so the odometry) going.
    let mut rig = Rig::new();
    rig.good(800);
    for _ in 0..500 {
        let (out, f) = rig.bad(|m| m.qd.clear());
        assert_eq!(f, faults::MISSING_SENSOR);
        assert_finite(&out);
    }
    let (msg, truth) = rig.message(rig.k * 1000);
    let (out, _) = rig.est.step(
        &{
            let mut m = msg.clone();
            m.qd.clear();
            m
        }
        .view(),
    );
    assert!((out.pelvis_linear_velocity_world - truth.v_world).norm() < 0.05);
    for i in 18..30 {
        assert!(
            (out.joint_velocity[i] - truth.qd[i]).abs() < 0.2,
            "joint {i}"
        );
    }
}

#[test]
fn permuted_joint_names_are_mapped_not_flagged() {
    let mut rig = Rig::new();
    rig.good(300);
    let (msg, truth) = rig.message(rig.k * 1000);
    let mut m = msg.clone();
    let perm: Vec<usize> = (0..30).rev().collect();
    m.names = perm.iter().map(|&i| msg.names[i].clone()).collect();
    m.q = perm.iter().map(|&i| msg.q[i]).collect();
    m.qd = perm.iter().map(|&i| msg.qd[i]).collect();
    m.tau = perm.iter().map(|&i| i as f64).collect();
    let (out, st) = rig.est.step(&m.view());
    assert_eq!(st.faults, 0);
    for i in 0..30 {
        assert!(
            (out.joint_position[i] - truth.q[i]).abs() < 1e-3,
            "joint {i} in URDF order"
        );
        assert_eq!(out.joint_effort[i], i as f64);
    }
}

#[test]
fn time_going_backwards_reinitialises() {
    let mut rig = Rig::new();
    rig.good(1500);
    // The sim restarted: time back to 0.2 s.
    rig.k = 200;
    let (out, f) = rig.bad(|_| {});
    assert_eq!(f, faults::TIME_BACKWARDS | faults::REINITIALISED);
    assert_finite(&out);
    let truth = rig.robot.truth((rig.k - 1) * 1000);
    assert!(
        (out.pelvis_position_world.z - truth.p_world.z).abs() < 2e-3,
        "z from kinematics"
    );
    assert!(out.pelvis_orientation_world.angle_to(&truth.world_r_pelvis) < 0.5f64.to_radians());
    assert_recovers(&mut rig);
}

#[test]
fn gaps_are_flagged_and_long_gaps_reinitialise() {
    let mut rig = Rig::new();
    rig.good(800);
    rig.k += 20; // 20 ms without messages
    let (out, f) = rig.bad(|_| {});
    assert_eq!(f, faults::GAP);
    assert_finite(&out);
    assert_recovers(&mut rig);

    rig.k += 2000; // 2 s without messages
    let (out, f) = rig.bad(|_| {});
    assert_eq!(f, faults::GAP | faults::REINITIALISED);
    assert_finite(&out);
    assert_recovers(&mut rig);
}

#[test]
fn a_restarted_process_initialises_from_kinematics_mid_session() {
    let mut rig = Rig::new();
    rig.good(1234);
    // A new process: a fresh estimator sees the session mid-way.
    rig.est = Estimator::new(EstimatorSettings::default(), LegChain, joint_names()).unwrap();
    let (out, f) = rig.bad(|_| {});
    assert_eq!(f, faults::REINITIALISED);
    let truth = rig.robot.truth((rig.k - 1) * 1000);
    assert!((out.pelvis_position_world.z - truth.p_world.z).abs() < 2e-3);
    assert!(
        (out.pelvis_linear_velocity_world - truth.v_world).norm() < 0.05,
        "velocity from the legs at once"
    );
    assert_recovers(&mut rig);
}

#[test]
fn bad_first_messages_wait_for_a_usable_one() {
    let mut rig = Rig::new();
    for _ in 0..10 {
        let (out, f) = rig.bad(|m| m.q.clear());
        assert!(f & faults::MISSING_SENSOR != 0);
        assert!(!out.valid);
        assert_finite(&out);
    }
    let (out, f) = rig.bad(|_| {});
    assert_eq!(f, faults::REINITIALISED);
    assert!(out.valid);
    assert_recovers(&mut rig);
}

#[test]
fn garbage_never_panics() {
    // Random lengths, random non-finite values, random time.
    let mut rig = Rig::new();
    let mut rng = Noise::new(99);
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e308,
        -1e308,
        0.0,
    ];
    for i in 0..3000 {
        let (mut m, _) = rig.message(rig.k * 1000);
        rig.k += 1;
        let pick = |rng: &mut Noise, n: usize| ((rng.gauss(1.0).abs() * 1e6) as usize) % n;
        match pick(&mut rng, 6) {
            0 => m.q.truncate(pick(&mut rng, 31)),
            1 => {
                let j = pick(&mut rng, 30);
                m.qd[j] = specials[pick(&mut rng, 6)];
            }
            2 => m.imu.orientation_wxyz[pick(&mut rng, 4)] = specials[pick(&mut rng, 6)],
            3 => m.wrench[pick(&mut rng, 2)].force[pick(&mut rng, 3)] = specials[pick(&mut rng, 6)],
            4 => m.utime = (rng.gauss(1.0) * 1e7) as i64,
            _ => m.names.truncate(pick(&mut rng, 30)),
        }
        let (out, _) = rig.est.step(&m.view());
        if out.valid {
            assert_finite(out);
        }
        let _ = i;
    }
    assert_recovers(&mut rig);
}
