//! Leg odometry on a partial foothold: the foot rolls about its toe edge (as in
//! foothold exploration). The point under the CoP, on the line of rotation,
//! stays still, so odometry through it gives the true pelvis velocity; odometry
//! through the sole origin would not.

mod support;

use estimator::leg_odometry::{FootInput, LegOdometry};
use nalgebra::{Isometry3, UnitQuaternion, Vector3, Vector6};
use support::*;

#[test]
fn odometry_through_the_cop_is_right_on_a_rolling_foot() {
    let q = standing_q();
    let side = 0;
    let sole = LegChain::sole(side, &q);
    // Pelvis pose and twist in world (arbitrary).
    let pelvis = Isometry3::from_parts(
        Vector3::new(0.3, -0.1, 0.85).into(),
        UnitQuaternion::from_euler_angles(0.05, -0.08, 0.4),
    );
    let r = pelvis.rotation.to_rotation_matrix().into_inner();
    let v_pelvis = Vector3::new(0.12, -0.05, 0.03);
    let w_pelvis = Vector3::new(0.2, -0.1, 0.3);
    // The foot rolls at 1.5 rad/s about its toe edge x = 0.1725 (sole frame), along sole y.
    let world_sole = pelvis * sole.pelvis_t_sole;
    let edge_point_sole = Vector3::new(0.1725, 0.01, 0.0);
    let c = world_sole * nalgebra::Point3::from(edge_point_sole);
    let w_foot = world_sole.rotation * Vector3::new(0.0, 1.5, 0.0);
    let p_sole = world_sole.translation.vector;
    let v_sole = w_foot.cross(&(p_sole - c.coords));
    // Relative twist of the sole in pelvis axes, then the joint rates that make it.
    let p_pelvis = pelvis.translation.vector;
    let v_rel = r.transpose() * (v_sole - v_pelvis - w_pelvis.cross(&(p_sole - p_pelvis)));
    let w_rel = r.transpose() * (w_foot - w_pelvis);
    let mut twist = Vector6::zeros();
    twist.fixed_rows_mut::<3>(0).copy_from(&v_rel);
    twist.fixed_rows_mut::<3>(3).copy_from(&w_rel);
    let qd = leg_rates_for(&sole, &twist);
    let qd_leg: [f64; 6] = qd.as_slice().try_into().unwrap();

    let mut odo = LegOdometry::new(0.3);
    let at_cop = odo.measure(
        side,
        &FootInput {
            sole: &sole,
            qd_leg: &qd_leg,
            cop_sole: [edge_point_sole.x, edge_point_sole.y],
        },
        &r,
        &w_pelvis,
        &p_pelvis,
    );
    assert!(
        (at_cop.pelvis_velocity_world - v_pelvis).norm() < 1e-12,
        "through the CoP: {}",
        at_cop.pelvis_velocity_world
    );
    assert!((at_cop.foot_angular_velocity_world - w_foot).norm() < 1e-12);
    // A rolling foot is no position anchor.
    assert!(at_cop.pelvis_position_world.is_none());
    assert!(odo.anchor_world[side].is_none());

    let at_origin = odo.measure(
        side,
        &FootInput {
            sole: &sole,
            qd_leg: &qd_leg,
            cop_sole: [0.0, 0.0],
        },
        &r,
        &w_pelvis,
        &p_pelvis,
    );
    let err = (at_origin.pelvis_velocity_world - v_pelvis).norm();
    assert!(
        err > 0.2,
        "the sole origin moves ({err} m/s): the CoP choice matters"
    );
}

#[test]
fn a_flat_foot_anchors_and_then_measures_position() {
    let q = standing_q();
    let sole = LegChain::sole(1, &q);
    let r = nalgebra::Matrix3::identity();
    let mut odo = LegOdometry::new(0.3);
    let p = Vector3::new(1.0, 2.0, 0.9);
    let still = [0.0; 6];
    let input = FootInput {
        sole: &sole,
        qd_leg: &still,
        cop_sole: [0.02, 0.0],
    };
    let first = odo.measure(1, &input, &r, &Vector3::zeros(), &p);
    assert!(
        first.pelvis_position_world.is_none(),
        "the first contact tick lays the anchor"
    );
    let second = odo.measure(
        1,
        &input,
        &r,
        &Vector3::zeros(),
        &Vector3::new(5.0, 5.0, 5.0),
    );
    assert!(
        (second.pelvis_position_world.unwrap() - p).norm() < 1e-12,
        "measured against the anchor"
    );
    assert!(second.pelvis_velocity_world.norm() < 1e-12);
}

#[test]
fn a_new_anchor_is_the_mean_of_its_first_ticks() {
    let q = standing_q();
    let sole = LegChain::sole(0, &q);
    let r = nalgebra::Matrix3::identity();
    let mut odo = LegOdometry::new(0.3).with_lay_ticks(4);
    let p = Vector3::new(1.0, 2.0, 0.9);
    let still = [0.0; 6];
    let input = FootInput {
        sole: &sole,
        qd_leg: &still,
        cop_sole: [0.0, 0.0],
    };
    // The position estimate wobbles about p while the anchor is laid.
    let wobble = Vector3::new(0.002, -0.001, 0.0005);
    for k in [1.0, -1.0, 2.0, -2.0] {
        let m = odo.measure(0, &input, &r, &Vector3::zeros(), &(p + wobble * k));
        assert!(m.pelvis_position_world.is_none(), "laying, tick {k}");
    }
    let held = odo.measure(0, &input, &r, &Vector3::zeros(), &Vector3::zeros());
    let err = (held.pelvis_position_world.unwrap() - p).norm();
    assert!(err < 1e-12, "the anchor is {err} m off the mean");

    // A release starts the mean afresh: a tick laid before it does not count.
    odo.release(0);
    let far = Vector3::new(9.0, 9.0, 9.0);
    let _ = odo.measure(0, &input, &r, &Vector3::zeros(), &far);
    odo.release(0);
    for _ in 0..4 {
        let _ = odo.measure(0, &input, &r, &Vector3::zeros(), &p);
    }
    let again = odo.measure(0, &input, &r, &Vector3::zeros(), &Vector3::zeros());
    assert!((again.pelvis_position_world.unwrap() - p).norm() < 1e-12);
}
