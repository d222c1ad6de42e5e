//! A swing foot that brushes the ground carries a little load (enough for the
//! contact trigger) while it slides fast. Odometry through it would say the
//! pelvis moves at minus the sliding speed; the estimate must not follow it.

mod support;

use estimator::{Estimator, EstimatorSettings};
use nalgebra::{Vector3, Vector6};
use support::*;

/// Scuffs of 60 ms, every 0.5 s: the right foot at 90 N, sliding at 1.5 m/s.
fn scuffing(t: f64) -> bool {
    (t % 0.5) > 0.3 && (t % 0.5) < 0.36
}

/// Worst pelvis velocity error during the scuffs [m/s].
fn worst_error_while_scuffing(settings: EstimatorSettings) -> f64 {
    let mut robot = SwayRobot::new();
    let mut est = Estimator::new(settings, LegChain, joint_names()).unwrap();
    let mut rng = Noise::new(5);
    let noise = SensorNoise::typical();
    let slide_world = Vector3::new(1.5, 0.3, 0.0);
    let mut worst = 0.0f64;
    for k in 0..3000i64 {
        let utime = k * 1000;
        let t = utime as f64 * 1e-6;
        let truth = robot.truth(utime);
        let scuff = t > 0.5 && scuffing(t);
        let load = if scuff {
            [1700.0, 90.0]
        } else {
            [900.0, 890.0]
        };
        let mut msg = sense(&truth, robot.accel_world(t), &noise, &mut rng, load);
        if scuff {
            // The joint rates that slide the right sole through the world at `slide_world`.
            let sole = LegChain::sole(1, &truth.q);
            let mut twist = Vector6::zeros();
            let v_rel = truth.world_r_pelvis.inverse() * slide_world;
            twist.fixed_rows_mut::<3>(0).copy_from(&v_rel);
            let extra = leg_rates_for(&sole, &twist);
            for j in 0..6 {
                msg.qd[24 + j] += extra[j];
            }
        }
        let (out, _) = est.step(&msg.view());
        if scuff {
            worst = worst.max((out.pelvis_linear_velocity_world - truth.v_world).norm());
        }
    }
    worst
}

#[test]
fn a_scuffing_foot_does_not_drag_the_velocity_estimate() {
    let defaults = worst_error_while_scuffing(EstimatorSettings::default());
    // The same run with the slip check off shows what it protects against.
    let unchecked = worst_error_while_scuffing(EstimatorSettings {
        odometry_slip_m_s: 1e9,
        ..EstimatorSettings::default()
    });
    eprintln!("worst velocity error while scuffing: {defaults:.3} m/s (slip check off: {unchecked:.3} m/s)");
    assert!(defaults < 0.05, "with the slip check: {defaults} m/s");
    assert!(
        unchecked > 2.0 * defaults,
        "without the check the scuff should show: {unchecked} m/s"
    );
}
