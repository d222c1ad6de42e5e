//! The controller's safety, through its step function (issue 6): a failed or non-finite
//! solve is never sent; the last good command is held for `hold_ticks`, then the joints
//! are only damped; every event is counted; good input again re-initialises it standing.
//! The stale-input path of the process (no EST_ROBOT_STATE) ends in the same safe mode.

use controller::core::{ControllerCore, ControllerSettings, JointCommand, Mode};
use controller::robot_state::{FootForce, RobotState};
use model::atlas::{JOINT_NAMES, NUM_JOINTS};
use nalgebra::Vector2;

/// Atlas upright, knees bent, both feet loaded: a state the QP solves.
fn standing(time: f64) -> RobotState {
    let mut s = RobotState::new();
    s.time = time;
    s.utime = (time * 1e6).round() as i64;
    s.q[2] = 0.93;
    s.q[6] = 1.0;
    for (j, name) in JOINT_NAMES.iter().enumerate() {
        s.q[7 + j] = match &name[2..] {
            "leg_hpy" => -0.2,
            "leg_kny" => 0.4,
            "leg_aky" => -0.2,
            _ => 0.0,
        };
    }
    s.feet = [FootForce {
        fz: 780.0,
        cop_sole: Some(Vector2::zeros()),
    }; 2];
    s
}

fn effort_limits() -> [f64; NUM_JOINTS] {
    let m = model::atlas::model().expect("the embedded model loads");
    let limits = model::atlas::joint_limits(&m);
    std::array::from_fn(|j| limits[j].effort)
}

fn assert_sendable(cmd: &JointCommand, limits: &[f64; NUM_JOINTS], what: &str) {
    assert!(cmd.is_finite(), "{what}: non-finite command");
    for j in 0..NUM_JOINTS {
        assert!(
            cmd.effort[j].abs() <= limits[j] + 1e-9,
            "{what}: {} effort {} beyond its limit {}",
            JOINT_NAMES[j],
            cmd.effort[j],
            limits[j]
        );
    }
}

#[test]
fn failed_solves_hold_then_damp_and_good_input_recovers() {
    let settings = ControllerSettings::default();
    let hold_ticks = settings.safety.hold_ticks as usize;
    let mut core = ControllerCore::new(settings).expect("the controller builds");
    let limits = effort_limits();
    let dt = 1e-3;
    let mut t = 0.0;
    let mut last_good = None;
    for _ in 0..50 {
        t += dt;
        let cmd = core.step(&standing(t));
        assert_eq!(core.mode(), Mode::Active, "{}", core.last_error);
        assert!(cmd.feed_forward);
        assert_sendable(&cmd, &limits, "standing");
        last_good = Some(cmd);
    }
    let last_good = last_good.expect("ticked");

    // A joint reading turns NaN: every solve fails from here.
    let failures = hold_ticks + 10;
    for k in 0..failures {
        t += dt;
        let mut bad = standing(t);
        bad.q[7 + 5] = f64::NAN;
        let cmd = core.step(&bad);
        assert_sendable(&cmd, &limits, "after a failure");
        if k < hold_ticks {
            assert_eq!(core.mode(), Mode::Hold, "tick {k} of the failures");
            assert_eq!(
                cmd.effort, last_good.effort,
                "the last good command is held"
            );
        } else {
            assert_eq!(core.mode(), Mode::SafeDamping, "tick {k} of the failures");
            assert!(!cmd.feed_forward && cmd.effort.iter().all(|e| *e == 0.0));
            assert!(
                cmd.k_qd_p.iter().any(|k| *k > 0.0),
                "damping, not a limp robot"
            );
        }
    }
    let c = core.counters;
    assert_eq!(
        c.qp_failures + c.nonfinite_rejected,
        failures as i64,
        "every failure is counted"
    );
    assert_eq!(c.safe_mode_entries, 1);
    assert!(!core.last_error.is_empty());

    // Good input again: it stands where it is.
    t += dt;
    let cmd = core.step(&standing(t));
    assert_eq!(core.mode(), Mode::Active, "{}", core.last_error);
    assert_sendable(&cmd, &limits, "recovered");
    assert!(core.walking().is_some_and(|w| w.is_standing()));

    // Inputs that stop (the process's stale-state check) go to safe damping, counted.
    core.enter_safe_mode("EST_ROBOT_STATE went stale", true);
    assert_eq!(core.mode(), Mode::SafeDamping);
    assert_eq!(core.counters.stale_state_events, 1);
    assert_eq!(core.counters.safe_mode_entries, 2);
    assert_sendable(&core.damping_command(), &limits, "damping");
    // A failure right after it damps: the torques from before the stop are not held.
    t += dt;
    let mut bad = standing(t);
    bad.q[7 + 5] = f64::NAN;
    let cmd = core.step(&bad);
    assert!(
        !cmd.feed_forward,
        "an old command was held after the inputs stopped"
    );
    assert_eq!(core.mode(), Mode::SafeDamping);
    assert_eq!(core.counters.safe_mode_entries, 2, "still the same entry");
}

/// A command that is not finite is never returned, even on the first tick, when there is
/// no good command to hold.
#[test]
fn a_bad_first_tick_damps_at_once() {
    let mut core = ControllerCore::new(ControllerSettings::default()).expect("builds");
    let mut bad = standing(0.001);
    bad.v[6] = f64::INFINITY;
    let cmd = core.step(&bad);
    assert!(cmd.is_finite() && !cmd.feed_forward);
    assert_eq!(core.mode(), Mode::SafeDamping);
    assert_eq!(core.counters.safe_mode_entries, 1);
}
