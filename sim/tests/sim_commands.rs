//! SIM_COMMAND handling in the sim core: a push moves the robot the way
//! the impulse says, reset gives back exactly the start, pause freezes.

use lcmtypes::foothold::sim_command_t;
use sim::pd_hold::{start_posture, PdGains, PdHold};
use sim::step::{Actuation, Sim, SimSettings};

fn sim_on_flat() -> (Sim, PdHold) {
    let scenario = scenario::load("flat").unwrap();
    let pd = PdHold::new(&PdGains::default(), &start_posture(&scenario));
    (Sim::new(scenario, SimSettings::default()).unwrap(), pd)
}

fn run(sim: &mut Sim, pd: &mut PdHold, ticks: usize) {
    for _ in 0..ticks {
        let cmd = pd.answer(&sim.state).clone();
        sim.step(Actuation::Command(&cmd)).unwrap();
    }
}

#[test]
fn push_changes_momentum_by_its_impulse() {
    let (mut sim, mut pd) = sim_on_flat();
    run(&mut sim, &mut pd, 500);
    let v0 = sim.truth.com_velocity;
    // 100 N along y for 50 ms on the pelvis: Δp = 5 N s, Δv_com = 5 / 182.4.
    let push = sim_command_t {
        command: sim_command_t::PUSH,
        body: "pelvis".into(),
        force: [0.0, 100.0, 0.0],
        point: [0.0, 0.0, 0.0],
        duration: 0.05,
        ..Default::default()
    };
    sim.handle_sim_command(&push).unwrap();
    run(&mut sim, &mut pd, 50);
    let dv = sim.truth.com_velocity[1] - v0[1];
    let expected = 5.0 / sim.model().total_mass();
    eprintln!("push: CoM dv_y {dv:.4} m/s, impulse/mass {expected:.4} m/s");
    // Friction on the feet resists part of it; the push must show clearly.
    assert!(dv > 0.3 * expected && dv < 1.05 * expected, "dv {dv}");
    let bad = sim_command_t {
        body: "no_such_link".into(),
        ..push
    };
    assert!(sim.handle_sim_command(&bad).is_err());
}

/// PUSH_AT starts at its sim time (utime), not on arrival; one whose time has passed
/// starts at once.
#[test]
fn a_push_at_a_sim_time_waits_for_it() {
    let (mut sim, mut pd) = sim_on_flat();
    run(&mut sim, &mut pd, 500);
    let v0 = sim.truth.com_velocity[1];
    let start = sim.time() + 0.1;
    let push = sim_command_t {
        utime: (start * 1e6).round() as i64,
        command: sim_command_t::PUSH_AT,
        body: "pelvis".into(),
        force: [0.0, 100.0, 0.0],
        duration: 0.05,
        ..Default::default()
    };
    sim.handle_sim_command(&push).unwrap();
    run(&mut sim, &mut pd, 90);
    let before = sim.truth.com_velocity[1] - v0;
    run(&mut sim, &mut pd, 70);
    let after = sim.truth.com_velocity[1] - v0;
    let expected = 5.0 / sim.model().total_mass();
    eprintln!("push at {start:.3} s: dv_y {before:.4} before it, {after:.4} after");
    assert!(
        before.abs() < 0.1 * expected,
        "moved before its time: {before}"
    );
    assert!(after > 0.3 * expected, "no push after its time: {after}");
    // already past: at once
    let late = sim_command_t {
        utime: 0,
        force: [0.0, -100.0, 0.0],
        ..push
    };
    let v1 = sim.truth.com_velocity[1];
    sim.handle_sim_command(&late).unwrap();
    run(&mut sim, &mut pd, 50);
    assert!(sim.truth.com_velocity[1] - v1 < -0.3 * expected);
}

/// PUSH_AFTER_LIFT_OFF waits for the foot's last true contact point to go, then starts
/// `delay` later and lasts `duration`, as SIM_TRUTH's push_force shows. The robot is
/// lifted off the ground by an upward push on the pelvis.
#[test]
fn a_push_after_lift_off_starts_its_delay_after_the_foot_leaves() {
    let (mut sim, mut pd) = sim_on_flat();
    run(&mut sim, &mut pd, 500);
    let lateral = sim_command_t {
        command: sim_command_t::PUSH_AFTER_LIFT_OFF,
        body: "pelvis".into(),
        force: [0.0, 100.0, 0.0],
        duration: 0.05,
        foot: sim_command_t::LEFT,
        delay: 0.03,
        ..Default::default()
    };
    sim.handle_sim_command(&lateral).unwrap();
    // A delay past any run's end is accepted and never starts (no overflow).
    let far = sim_command_t {
        force: [1.0, 0.0, 0.0],
        foot: sim_command_t::RIGHT,
        delay: 1e300,
        ..lateral.clone()
    };
    sim.handle_sim_command(&far).unwrap();
    run(&mut sim, &mut pd, 200);
    assert_eq!(sim.truth.push_force, [0.0; 3], "started with the foot down");
    let weight = sim.model().total_mass() * 9.81;
    let lift = sim_command_t {
        command: sim_command_t::PUSH,
        body: "pelvis".into(),
        force: [0.0, 0.0, 1.5 * weight],
        duration: 0.3,
        ..Default::default()
    };
    sim.handle_sim_command(&lift).unwrap();
    let (mut lift_off, mut start, mut end) = (None, None, None);
    for _ in 0..400 {
        run(&mut sim, &mut pd, 1);
        let tick = sim.tick();
        if lift_off.is_none() && sim.truth.feet[0].num_vertices == 0 {
            lift_off = Some(tick);
        }
        assert_eq!(sim.truth.push_force[0], 0.0, "the far push started");
        let pushing = sim.truth.push_force[1] != 0.0;
        if pushing && start.is_none() {
            start = Some(tick);
        }
        if !pushing && start.is_some() && end.is_none() {
            end = Some(tick);
        }
    }
    let lift_off = lift_off.expect("the left foot never left the ground");
    let start = start.expect("no lateral push after the lift-off");
    let end = end.expect("the lateral push never ended");
    eprintln!("lift-off at tick {lift_off}, push from {start} to {end}");
    // The truth of tick k shows the step from k - 1 to k.
    assert_eq!(start - 1 - lift_off, 30, "delay");
    assert_eq!(end - start, 50, "duration");
    let bad = sim_command_t {
        foot: 2,
        ..lateral.clone()
    };
    assert!(sim.handle_sim_command(&bad).is_err());
    let never = sim_command_t {
        delay: f64::NAN,
        ..lateral.clone()
    };
    assert!(sim.handle_sim_command(&never).is_err());
}

#[test]
fn reset_returns_the_start_exactly_and_pause_freezes() {
    let (mut sim, mut pd) = sim_on_flat();
    let start = sim.truth.clone();
    run(&mut sim, &mut pd, 300);
    let reset = sim_command_t {
        command: sim_command_t::RESET,
        ..Default::default()
    };
    sim.handle_sim_command(&reset).unwrap();
    assert_eq!(sim.tick(), 0);
    assert_eq!(sim.truth, start, "reset must give the start state");
    // Same run after reset as before it.
    run(&mut sim, &mut pd, 300);
    let after = sim.truth.clone();
    let (mut again, mut pd2) = sim_on_flat();
    run(&mut again, &mut pd2, 300);
    assert_eq!(after, again.truth);

    let pause = sim_command_t {
        command: sim_command_t::PAUSE,
        ..Default::default()
    };
    sim.handle_sim_command(&pause).unwrap();
    let frozen = sim.truth.clone();
    run(&mut sim, &mut pd, 10);
    assert_eq!(sim.truth, frozen);
    assert!(sim.truth.paused);
    let resume = sim_command_t {
        command: sim_command_t::RESUME,
        ..Default::default()
    };
    sim.handle_sim_command(&resume).unwrap();
    run(&mut sim, &mut pd, 1);
    assert_eq!(sim.tick(), 301);
}

#[test]
fn a_bad_command_is_not_applied() {
    let (mut sim, mut pd) = sim_on_flat();
    let mut cmd = pd.answer(&sim.state).clone();
    cmd.k_q_p[3] = f64::NAN;
    assert!(sim.step(Actuation::Command(&cmd)).is_err());
    assert!(sim.truth.joint_torque.iter().all(|t| t.is_finite()));
}

/// Every embedded scenario builds, places the robot on its terrain without
/// penetration, and steps with finite state.
#[test]
fn every_embedded_scenario_runs() {
    for name in scenario::names() {
        let scenario = scenario::load(name).unwrap();
        let mut pd = PdHold::new(&PdGains::default(), &start_posture(&scenario));
        let mut sim =
            Sim::new(scenario, SimSettings::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        run(&mut sim, &mut pd, 200);
        let t = &sim.truth;
        let p = &t.pelvis_pose.translation;
        assert!(
            p.x.is_finite() && p.y.is_finite() && p.z.is_finite(),
            "{name}"
        );
        assert!(t.joint_position.iter().all(|q| q.is_finite()), "{name}");
        let load: f64 = t.feet.iter().map(|f| f.normal_force).sum();
        eprintln!(
            "{name}: pelvis z {:.3}, feet {} + {} vertices, {load:.0} N, fallen {}",
            p.z, t.feet[0].num_vertices, t.feet[1].num_vertices, t.fallen
        );
        assert!(
            load > 0.5 * 182.0 * 9.81,
            "{name}: the feet carry only {load} N"
        );
    }
}
