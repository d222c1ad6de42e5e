//! Physics checks of the Bullet world against invariants (issue 4).

mod common;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::contact_truth::{sole_pose, FootTruth};
use sim::world::{TerrainBox, World, WorldSettings};
use sim::{atlas, RobotModel};

use common::*;

#[test]
fn model_matches_the_urdf_summary() {
    let model = atlas_model();
    // Reference summary: 182.41684 kg, 30 joints, root pelvis.
    assert!(
        (model.total_mass() - 182.41684).abs() < 1e-3,
        "{}",
        model.total_mass()
    );
    assert_eq!(model.num_links(), 30);
    assert_eq!(model.base_link, "pelvis");
    for name in atlas::JOINT_NAMES {
        assert!(model.joint_index(name).is_some(), "{name}");
    }
    assert!(model.joints[model.joint_index("l_arm_wry2").unwrap()].locked);
}

/// Free fall of the whole articulated Atlas: v = g t to 0.1 %, and the
/// position follows semi-implicit Euler, z = -g (t² + dt t)/2.
#[test]
fn free_fall_matches_g() {
    let model = atlas_model();
    let settings = WorldSettings::default();
    let mut world = World::new(&settings, &model, &[]).unwrap();
    let q = stand_q(&model);
    world.set_joints(&q, &vec![0.0; q.len()]);
    world.set_base(&base_at(Isometry3::translation(0.0, 0.0, 10.0)));
    let c0 = world.momentum().com_world;
    let steps = 1000;
    for _ in 0..steps {
        world.step();
    }
    let m = world.momentum();
    let t = steps as f64 * settings.dt;
    let g = 9.81;
    let vz = m.com_velocity_world.z;
    let rel = (vz + g * t).abs() / (g * t);
    eprintln!("free fall: vz = {vz:.6} m/s after {t} s, relative error {rel:.2e}");
    assert!(rel < 1e-3, "vz {vz}");
    let dz = m.com_world.z - c0.z;
    let expected = -0.5 * g * (t * t + settings.dt * t);
    assert!(
        (dz - expected).abs() < 1e-3 * expected.abs(),
        "dz {dz} vs {expected}"
    );
    assert!(m.com_velocity_world.xy().norm() < 1e-9);
}

/// Momentum drift of a floating Atlas without gravity over 1 s of random
/// joint torques (internal forces): (linear, angular about the CoM), each
/// relative to its initial value, and the largest joint speed seen.
fn momentum_drift(dt: f64) -> (f64, f64, f64) {
    let model = atlas_model();
    let mut settings = WorldSettings::default().gravity([0.0; 3]);
    settings.dt = dt;
    let mut world = World::new(&settings, &model, &[]).unwrap();
    let q = stand_q(&model);
    world.set_joints(&q, &vec![0.0; q.len()]);
    let mut base = base_at(Isometry3::translation(0.3, -0.2, 5.0));
    base.linear_velocity_world = Vector3::new(0.3, -0.2, 0.1);
    base.angular_velocity_world = Vector3::new(0.2, 0.5, -0.3);
    world.set_base(&base);
    let m0 = world.momentum();
    let about_com = |m: &sim::Momentum| m.angular - m.com_world.cross(&m.linear);
    let l0 = about_com(&m0);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let n = model.num_links();
    let (mut tau, mut qn, mut qdn) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut err_lin, mut err_ang, mut max_qd) = (0.0f64, 0.0f64, 0.0f64);
    let steps = (1.0 / dt).round() as usize;
    for step in 0..steps {
        // New torques every 10 ms, up to 1 % of the effort limit (capped
        // at 100 N m): the light arm links then reach about 5 rad/s.
        if step % (steps / 100) == 0 {
            for (t, j) in tau.iter_mut().zip(&model.joints) {
                let limit = j.effort_limit.min(100.0);
                *t = if j.locked {
                    0.0
                } else {
                    rng.random_range(-0.01..0.01) * limit
                };
            }
            world.set_joint_torques(&tau);
        }
        world.step();
        world.joints(&mut qn, &mut qdn);
        max_qd = qdn.iter().fold(max_qd, |a, b| a.max(b.abs()));
        let m = world.momentum();
        err_lin = err_lin.max((m.linear - m0.linear).norm() / m0.linear.norm());
        err_ang = err_ang.max((about_com(&m) - l0).norm() / l0.norm());
    }
    (err_lin, err_ang, max_qd)
}

/// Without gravity the torques are internal, so the total momentum stays.
/// Bullet integrates positions with semi-implicit Euler, so the drift is
/// first order in dt: halving dt must halve it, which tells integrator
/// error from a leak.
#[test]
fn floating_atlas_conserves_momentum() {
    let (lin, ang, max_qd) = momentum_drift(1e-3);
    let (lin_half, ang_half, _) = momentum_drift(0.5e-3);
    eprintln!(
        "momentum drift over 1 s (joint speeds up to {max_qd:.1} rad/s): dt 1 ms: linear {lin:.2e}, \
         angular {ang:.2e}; dt 0.5 ms: linear {lin_half:.2e}, angular {ang_half:.2e}"
    );
    assert!(
        max_qd > 2.0,
        "the torques must move the joints ({max_qd} rad/s)"
    );
    assert!(lin < 1e-3, "linear {lin}");
    assert!(ang < 1e-3, "angular {ang}");
    for (full, half) in [(lin, lin_half), (ang, ang_half)] {
        let ratio = half / full;
        assert!(
            (0.35..0.65).contains(&ratio),
            "drift not first order in dt: ratio {ratio}"
        );
    }
}

/// The Atlas foot's two collision boxes as a free body.
fn sole_box_body(mass: f64) -> RobotModel {
    let id = UnitQuaternion::identity();
    let pose = |x: f64, z: f64| sim_pose(&Isometry3::from_parts(Translation3::new(x, 0.0, z), id));
    RobotModel::single_body(
        mass,
        [1.0, 1.0, 1.0],
        &[
            (pose(0.023, -0.049119), [0.227, 0.133887, 0.05]),
            (pose(0.1225, -0.0641), [0.1, 0.08, 0.02]),
        ],
    )
}

fn sim_pose(iso: &Isometry3<f64>) -> sim::world::SimPoseValue {
    sim::world::pose_value(iso)
}

/// Clips the line p + s d to the sole's main rectangle; returns its two ends.
fn clip_to_sole(p: [f64; 2], d: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let bounds = [
        (atlas::SOLE_MAIN_X[0], atlas::SOLE_MAIN_X[1]),
        (-atlas::SOLE_MAIN_HALF_WIDTH, atlas::SOLE_MAIN_HALF_WIDTH),
    ];
    for k in 0..2 {
        if d[k].abs() > 1e-12 {
            let a = (bounds[k].0 - p[k]) / d[k];
            let b = (bounds[k].1 - p[k]) / d[k];
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
    }
    let at = |s: f64| [p[0] + s * d[0], p[1] + s * d[1]];
    (at(lo), at(hi))
}

/// A sole held flat on the edge of a cinder block tilted 45°: the true
/// contact polygon is the segment where the edge crosses the sole.
#[test]
fn sole_on_a_45_degree_edge_gives_the_crossing_segment() {
    // Block 0.40 x 0.20 x 0.15 rolled 45° about its long axis, yawed 60°,
    // so its top edge runs at 60° to the foot's x axis, through (0.02, 0.01).
    let (l, w, h) = (0.40, 0.20, 0.15);
    let yaw = 60f64.to_radians();
    let edge_point = Vector3::new(0.02, 0.01, 0.0);
    // Rolled 45°, the box's (y, z) diagonal's top corner is the highest point:
    // the corner at (+w/2, +h/2) sits at height of the rotated corner.
    let roll = UnitQuaternion::from_euler_angles(45f64.to_radians(), 0.0, 0.0);
    let corner_local = Vector3::new(0.0, w / 2.0, h / 2.0);
    // Pick the roll sign so this corner is the top one, then put it on the edge line.
    let rot = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw) * roll;
    let corner_world = rot * corner_local;
    let centre = edge_point - corner_world;
    let block = TerrainBox {
        pose_world: Isometry3::from_parts(Translation3::from(centre), rot),
        size: [l, w, h],
    };
    // Check the corner is the top of the box: every other corner lies lower.
    for sy in [-1.0, 1.0] {
        for sz in [-1.0, 1.0] {
            let c = centre + rot * Vector3::new(0.0, sy * w / 2.0, sz * h / 2.0);
            assert!(c.z <= 1e-12, "corner above the edge: {c:?}");
        }
    }
    let ground = TerrainBox {
        pose_world: Isometry3::translation(0.0, 0.0, -0.5),
        size: [4.0, 4.0, 0.2],
    };
    let mass = 90.0;
    let body = sole_box_body(mass);
    let settings = WorldSettings::default();
    let mut world = World::new(&settings, &body, &[block, ground]).unwrap();
    // Foot frame so that its sole plane lies on the edge.
    let start = Isometry3::translation(0.0, 0.0, -atlas::SOLE_Z_IN_FOOT + 1e-4);
    world.set_base(&base_at(start));
    let mut truth = FootTruth::default();
    let (kp, kd) = (4000.0, 80.0);
    for _ in 0..1000 {
        // Hold the sole flat and level (a PD torque on orientation only).
        let b = world.base();
        let err = b.pose_world.rotation.scaled_axis();
        let torque = -kp * err - kd * b.angular_velocity_world;
        world.add_external_torque(-1, &torque);
        world.step();
    }
    let b = world.base();
    truth.update(
        world.contacts(),
        -1,
        &sole_pose(&b.pose_world, atlas::SOLE_Z_IN_FOOT),
    );
    eprintln!(
        "edge contact: polygon {:?}, normal force {:.2} N (weight {:.2} N)",
        truth.polygon_sole,
        truth.normal_force,
        mass * 9.81
    );
    assert_eq!(
        truth.polygon_sole.len(),
        2,
        "a line contact has two vertices"
    );
    // Expected: the edge line in the sole frame, clipped to the sole.
    let to_sole = truth.sole_pose_world.inverse();
    let p = to_sole * Point3::from(edge_point);
    let d = to_sole.rotation * (rot * Vector3::x());
    let (e0, e1) = clip_to_sole([p.x, p.y], [d.x, d.y]);
    let dist = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let (v0, v1) = (truth.polygon_sole[0], truth.polygon_sole[1]);
    let err = (dist(v0, e0).max(dist(v1, e1))).min(dist(v0, e1).max(dist(v1, e0)));
    eprintln!(
        "expected segment {e0:?} -> {e1:?}; worst end-point error {:.2} mm",
        err * 1e3
    );
    assert!(err < 5e-3, "segment error {err} m");
    assert!((truth.normal_force - mass * 9.81).abs() < 0.02 * mass * 9.81);
    assert!(truth.force_sole.z > 0.0);
}

/// Two worlds fed the same inputs stay bit-identical, contacts included.
#[test]
fn identical_runs_are_deterministic() {
    let model = atlas_model();
    let ground = TerrainBox {
        pose_world: Isometry3::translation(0.0, 0.0, -0.05),
        size: [10.0, 10.0, 0.1],
    };
    let run = || {
        let mut world = World::new(
            &WorldSettings::default(),
            &model,
            std::slice::from_ref(&ground),
        )
        .unwrap();
        let q = stand_q(&model);
        world.set_joints(&q, &vec![0.0; q.len()]);
        world.set_base(&base_at(Isometry3::translation(0.0, 0.0, 1.0)));
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut tau = vec![0.0; model.num_links()];
        let mut trace = Vec::new();
        let (mut qn, mut qdn) = (vec![0.0; q.len()], vec![0.0; q.len()]);
        for step in 0..1500 {
            if step % 20 == 0 {
                for t in tau.iter_mut() {
                    *t = rng.random_range(-20.0..20.0);
                }
                world.set_joint_torques(&tau);
            }
            world.step();
            world.joints(&mut qn, &mut qdn);
            let b = world.base();
            trace.push((b, qn.clone(), world.contacts().len()));
        }
        trace
    };
    let a = run();
    let b = run();
    assert!(a.iter().any(|s| s.2 > 0), "the robot must touch the ground");
    assert!(a == b, "two identical runs diverged");
}

/// The ground's wrench on a foot (the F/T sensor's reading) balances what
/// holds the foot still: the weight, a sideways push (friction opposes it),
/// and the push's moment (the CoP moves). Checks the friction sign.
#[test]
fn foot_wrench_balances_the_load() {
    let mass = 50.0;
    let body = sole_box_body(mass);
    let ground = TerrainBox {
        pose_world: Isometry3::translation(0.0, 0.0, -0.05),
        size: [2.0, 2.0, 0.1],
    };
    let mut world = World::new(&WorldSettings::default(), &body, &[ground]).unwrap();
    world.set_base(&base_at(Isometry3::translation(
        0.0,
        0.0,
        -atlas::SOLE_Z_IN_FOOT,
    )));
    // 100 N along +x at the sole centre height: below μ m g = 392 N, so it sticks.
    let push = Vector3::new(100.0, 0.0, 0.0);
    let mut truth = FootTruth::default();
    for _ in 0..1000 {
        let b = world.base();
        let at = b.pose_world * Point3::new(0.023, 0.0, atlas::SOLE_Z_IN_FOOT + 0.05);
        world.add_external_force(-1, &push, &at);
        world.step();
    }
    let b = world.base();
    truth.update(
        world.contacts(),
        -1,
        &sole_pose(&b.pose_world, atlas::SOLE_Z_IN_FOOT),
    );
    eprintln!(
        "foot wrench (sole frame): force {:?}, torque {:?}; base x {:.2e} m",
        truth.force_sole.as_slice(),
        truth.torque_sole.as_slice(),
        b.pose_world.translation.x
    );
    assert!(b.pose_world.translation.x.abs() < 1e-3, "the foot slid");
    let f = truth.force_sole;
    assert!((f.z - mass * 9.81).abs() < 0.01 * mass * 9.81, "fz {}", f.z);
    assert!(
        (f.x + 100.0).abs() < 1.0,
        "friction must oppose the push: fx {}",
        f.x
    );
    assert!(f.y.abs() < 1.0);
    // Moment balance about the sole origin: the push acts 0.05 m above the
    // sole (gravity acts on the sole's normal), so the ground's torque is
    // -0.05 * 100 about y and the CoP, -tau_y / f_z, sits 5 N m / f_z ahead.
    let cop_x = -truth.torque_sole.y / f.z;
    let expected = 100.0 * 0.05 / f.z;
    eprintln!("CoP x {cop_x:.4} m, expected {expected:.4} m");
    assert!((cop_x - expected).abs() < 2e-3, "CoP {cop_x} vs {expected}");
}
