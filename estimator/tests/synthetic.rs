//! The core against synthetic data with known truth: a swaying Atlas whose
//! legs are solved by IK so the feet stay anchored, sensed with noise.

mod support;

use estimator::{
    faults, Estimator, EstimatorSettings, LegKinematics, ModelKinematics, SoleKinematics,
};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use support::*;

/// The test chain itself against Pinocchio's foot placements and Jacobians
/// (shared/reference/pinocchio_atlas_vectors.json), so "truth" below is Atlas.
#[test]
fn leg_chain_matches_pinocchio_reference() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/reference/pinocchio_atlas_vectors.json"
    );
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {path}: {e}"));
    let doc: serde_json::Value = serde_json::from_str(&text).expect("reference json");
    let vectors = doc["vectors"].as_array().expect("vectors");
    assert!(!vectors.is_empty());
    let f = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    for vec in vectors {
        let q = f(&vec["q"]);
        let base = Isometry3::from_parts(
            Translation3::new(q[0], q[1], q[2]),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5])),
        );
        let mut qj = [0.0; 30];
        qj.copy_from_slice(&q[7..37]);
        for (side, name) in [(0, "l_foot"), (1, "r_foot")] {
            let s = LegChain::sole(side, &qj);
            let foot = base * s.pelvis_t_sole * Translation3::new(0.0, 0.0, -SOLE_Z_IN_FOOT);
            let want_p = Vector3::from_column_slice(&f(&vec["feet"][name]["translation"]));
            let r = f(&vec["feet"][name]["rotation_rowmajor"]);
            let want_r = Matrix3::from_row_slice(&r);
            assert!(
                (foot.translation.vector - want_p).norm() < 1e-9,
                "{name} position"
            );
            assert!(
                (foot.rotation.to_rotation_matrix().into_inner() - want_r).norm() < 1e-9,
                "{name} rotation"
            );
            // Jacobian: the angular rows for the leg joints are the joint axes
            // in world; the linear rows (about the ankle) follow.
            let jac = f(&vec["feet"][name]["jacobian_local_world_aligned_rowmajor_6xnv"]);
            let rb = base.rotation.to_rotation_matrix().into_inner();
            let ankle_offset_pelvis =
                s.pelvis_t_sole.rotation * Vector3::new(0.0, 0.0, -SOLE_Z_IN_FOOT);
            for j in 0..6 {
                let col = 6 + 18 + 6 * side + j;
                let w = rb * s.jacobian_pelvis.fixed_view::<3, 1>(3, j).into_owned();
                let v_sole = s.jacobian_pelvis.fixed_view::<3, 1>(0, j).into_owned();
                let v_ankle = rb
                    * (v_sole
                        + s.jacobian_pelvis
                            .fixed_view::<3, 1>(3, j)
                            .cross(&ankle_offset_pelvis));
                for k in 0..3 {
                    assert!(
                        (jac[k * 36 + col] - v_ankle[k]).abs() < 1e-9,
                        "{name} J lin {j}"
                    );
                    assert!(
                        (jac[(3 + k) * 36 + col] - w[k]).abs() < 1e-9,
                        "{name} J ang {j}"
                    );
                }
            }
        }
    }
}

/// The product's kinematics (the `model` crate) against the independent chain.
#[test]
fn model_kinematics_match_the_independent_chain() {
    let mut mk = ModelKinematics::atlas().expect("atlas model");
    assert_eq!(mk.leg_joints(), LegChain.leg_joints());
    let mut rng = Noise::new(3);
    let mut out = [SoleKinematics::default(); 2];
    for _ in 0..200 {
        let mut q = [0.0; 30];
        for v in q.iter_mut() {
            *v = rng.gauss(0.6);
        }
        mk.soles(&q, &mut out);
        for (side, got) in out.iter().enumerate() {
            let want = LegChain::sole(side, &q);
            assert!(
                (got.pelvis_t_sole.translation.vector - want.pelvis_t_sole.translation.vector)
                    .norm()
                    < 1e-12
            );
            assert!(
                got.pelvis_t_sole
                    .rotation
                    .angle_to(&want.pelvis_t_sole.rotation)
                    < 1e-9
            );
            assert!(
                (got.jacobian_pelvis - want.jacobian_pelvis).norm() < 1e-12,
                "jacobian {side}"
            );
        }
    }
}

struct Errors {
    velocity_rms_m_s: f64,
    orientation_max_deg: f64,
    position_max_m: f64,
    omega_rms_rad_s: f64,
    joint_velocity_rms_rad_s: f64,
    raw_joint_velocity_rms_rad_s: f64,
}

/// Run the estimator along `robot` for `seconds` and measure its errors
/// (after a 0.5 s settling time).
fn run(robot: &mut SwayRobot, seconds: f64, noise: SensorNoise, seed: u64) -> Errors {
    run_with(LegChain, robot, seconds, noise, seed)
}

/// Both feet loaded, as in double support.
fn both_feet(_t: f64) -> [f64; 2] {
    [900.0, 890.0]
}

fn run_with<K: LegKinematics>(
    kin: K,
    robot: &mut SwayRobot,
    seconds: f64,
    noise: SensorNoise,
    seed: u64,
) -> Errors {
    run_loaded(kin, robot, seconds, noise, seed, both_feet)
}

fn run_loaded<K: LegKinematics>(
    kin: K,
    robot: &mut SwayRobot,
    seconds: f64,
    noise: SensorNoise,
    seed: u64,
    load: fn(f64) -> [f64; 2],
) -> Errors {
    let mut est = Estimator::new(EstimatorSettings::default(), kin, joint_names()).unwrap();
    let mut rng = Noise::new(seed);
    let n = (seconds * 1000.0) as i64;
    let (mut sv, mut sw, mut sj, mut sjr, mut count) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut ori_max, mut pos_max) = (0.0f64, 0.0f64);
    let p_offset = robot.truth(0).p_world;
    for k in 0..=n {
        let utime = k * 1000;
        let truth = robot.truth(utime);
        let t = utime as f64 * 1e-6;
        let weight = load(t);
        let msg = sense(&truth, robot.accel_world(t), &noise, &mut rng, weight);
        let (out, status) = est.step(&msg.view());
        assert_eq!(
            out.utime, utime,
            "the estimate answers the message it came from"
        );
        if k == 0 {
            assert_eq!(status.faults, faults::REINITIALISED);
        } else {
            assert_eq!(status.faults, 0, "tick {k}");
        }
        // The Schmitt trigger follows the load (the sensed force is noisy).
        for (side, w) in weight.iter().enumerate() {
            if *w > 100.0 {
                assert!(status.in_contact[side], "tick {k} side {side}");
            } else if *w < 10.0 {
                assert!(!status.in_contact[side], "tick {k} side {side}");
            }
        }
        if utime < 500_000 {
            continue;
        }
        count += 1.0;
        sv += (out.pelvis_linear_velocity_world - truth.v_world).norm_squared();
        sw += (out.pelvis_angular_velocity_world - truth.omega_world).norm_squared();
        for i in 18..30 {
            sj += (out.joint_velocity[i] - truth.qd[i]).powi(2) / 12.0;
            sjr += (msg.qd[i] - truth.qd[i]).powi(2) / 12.0;
        }
        ori_max = ori_max.max(
            out.pelvis_orientation_world
                .angle_to(&truth.world_r_pelvis)
                .to_degrees(),
        );
        // Initialisation puts the soles on z = 0 at the configured x, y; compare displacements.
        let d_est = out.pelvis_position_world - Vector3::new(0.0, 0.0, 0.0);
        let d_true = truth.p_world - Vector3::new(p_offset.x, p_offset.y, 0.0);
        pos_max = pos_max.max((d_est - d_true).norm());
    }
    Errors {
        velocity_rms_m_s: (sv / count).sqrt(),
        orientation_max_deg: ori_max,
        position_max_m: pos_max,
        omega_rms_rad_s: (sw / count).sqrt(),
        joint_velocity_rms_rad_s: (sj / count).sqrt(),
        raw_joint_velocity_rms_rad_s: (sjr / count).sqrt(),
    }
}

#[test]
fn noiseless_sway_is_tracked_exactly() {
    let mut robot = SwayRobot::new();
    let e = run(&mut robot, 3.0, SensorNoise::none(), 1);
    assert!(
        e.velocity_rms_m_s < 2e-3,
        "velocity rms {}",
        e.velocity_rms_m_s
    );
    assert!(
        e.orientation_max_deg < 0.01,
        "orientation {}",
        e.orientation_max_deg
    );
    assert!(e.position_max_m < 1e-3, "position {}", e.position_max_m);
}

#[test]
fn noisy_sway_meets_the_issue_accuracy() {
    let mut robot = SwayRobot::new();
    let e = run(&mut robot, 10.0, SensorNoise::typical(), 7);
    eprintln!(
        "sway, typical noise: v rms {:.4} m/s, orientation max {:.3} deg, position max {:.4} m, \
         omega rms {:.4} rad/s, leg qd rms {:.4} rad/s (raw {:.4})",
        e.velocity_rms_m_s,
        e.orientation_max_deg,
        e.position_max_m,
        e.omega_rms_rad_s,
        e.joint_velocity_rms_rad_s,
        e.raw_joint_velocity_rms_rad_s
    );
    assert!(
        e.velocity_rms_m_s < 0.02,
        "velocity rms {}",
        e.velocity_rms_m_s
    );
    assert!(
        e.orientation_max_deg < 0.5,
        "orientation {}",
        e.orientation_max_deg
    );
    assert!(e.position_max_m < 0.01, "position {}", e.position_max_m);
    assert!(
        e.joint_velocity_rms_rad_s < e.raw_joint_velocity_rms_rad_s,
        "the joint filter must beat the raw encoder velocity"
    );
}

#[test]
fn standing_still_drifts_less_than_a_centimetre_in_10_s() {
    let mut robot = SwayRobot::new();
    robot.amplitude_y_m = 0.0;
    robot.amplitude_z_m = 0.0;
    robot.wobble_rad = 0.0;
    // Freeze the small forward drift term too: a truly still robot.
    let mut still = robot;
    still.period_s = 1e9;
    let e = run(&mut still, 10.0, SensorNoise::typical(), 11);
    eprintln!(
        "standing: position max {:.5} m, v rms {:.4}",
        e.position_max_m, e.velocity_rms_m_s
    );
    assert!(e.position_max_m < 0.01, "drift {}", e.position_max_m);
}

#[test]
fn noisy_sway_through_the_model_crate() {
    let mut robot = SwayRobot::new();
    let e = run_with(
        ModelKinematics::atlas().unwrap(),
        &mut robot,
        5.0,
        SensorNoise::typical(),
        8,
    );
    assert!(
        e.velocity_rms_m_s < 0.02,
        "velocity rms {}",
        e.velocity_rms_m_s
    );
    assert!(
        e.orientation_max_deg < 0.5,
        "orientation {}",
        e.orientation_max_deg
    );
    assert!(e.position_max_m < 0.01, "position {}", e.position_max_m);
}

/// Alternating single support: each foot in turn unloaded for 0.4 s (as if
/// lifted a hair), so contacts come and go and anchors are re-laid.
fn alternating(t: f64) -> [f64; 2] {
    match ((t / 0.4) as i64) % 3 {
        0 => [1790.0, 0.0],
        1 => [895.0, 895.0],
        _ => [0.0, 1790.0],
    }
}

#[test]
fn alternating_single_support_keeps_the_accuracy() {
    let mut robot = SwayRobot::new();
    let e = run_loaded(
        LegChain,
        &mut robot,
        10.0,
        SensorNoise::typical(),
        21,
        alternating,
    );
    eprintln!(
        "alternating support: v rms {:.4} m/s, position max {:.4} m",
        e.velocity_rms_m_s, e.position_max_m
    );
    assert!(
        e.velocity_rms_m_s < 0.02,
        "velocity rms {}",
        e.velocity_rms_m_s
    );
    assert!(e.position_max_m < 0.01, "position {}", e.position_max_m);
}
