//! The operator flow against a live session (issue 9): `foothold plan` asks the planner,
//! `foothold commit` starts the walk, `foothold stop` ends it at the next double support,
//! and stale or foreign plans are refused with a reason. Judged from CONTROLLER_STATUS
//! and SIM_TRUTH; everything runs as separate processes over LCM.

use anyhow::{ensure, Context, Result};
use foothold_tests::session::{angle_diff, plan_in_mid_feet, yaw, Session, StepSpec};
use std::path::PathBuf;

/// `foothold plan --goal 2,0,0`, saved to a file of this test's own.
fn plan_to_file(s: &Session, tag: &str) -> Result<PathBuf> {
    plan_goal_to_file(s, tag, "2,0,0")
}

/// `foothold plan --goal GOAL`, saved to a file of this test's own.
fn plan_goal_to_file(s: &Session, tag: &str, goal: &str) -> Result<PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("foothold-operator-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let plan_file = dir.join("plan.json");
    let plan_png = dir.join("plan.png");
    let shown = s.operator(&[
        "plan",
        "--goal",
        goal,
        "--save",
        plan_file.to_str().context("temp path is UTF-8")?,
        "--png",
        plan_png.to_str().context("temp path is UTF-8")?,
    ])?;
    ensure!(plan_png.exists(), "plan picture not written");
    ensure!(shown.contains("ok"), "plan not ok:\n{shown}");
    eprintln!("{shown}");
    Ok(plan_file)
}

/// Run until the controller has accepted `n` plans, at most 20 s of sim time. The
/// operator tool ran while the session read nothing, so the session's time is behind
/// the sim's by however long the tool took (seconds of sim time on a loaded machine);
/// a window counted from it could close before the walk began.
fn run_until_accepted(s: &mut Session, n: i64) -> Result<()> {
    let t0 = s.time();
    while s.status.as_ref().map_or(0, |st| st.plans_accepted) < n {
        ensure!(
            s.time() < t0 + 20.0,
            "no plan accepted in 20 s of sim time after the commit"
        );
        let t = s.time();
        s.run_until(t + 0.01, |_| Ok(()))?;
    }
    Ok(())
}

/// Count swing starts while running to `until`.
fn run_counting_swings(s: &mut Session, until: f64, last_state: &mut String) -> Result<u32> {
    Ok(run_timing_swings(s, until, last_state)?.len() as u32)
}

/// Run to `until`; the controller times [s] at which swings started, from every status
/// (not only the latest one of each read).
fn run_timing_swings(s: &mut Session, until: f64, last_state: &mut String) -> Result<Vec<f64>> {
    s.keep_statuses = true;
    s.run_until(until, |_| Ok(()))?;
    let mut starts = vec![];
    for st in s.statuses.drain(..) {
        if st.state_name == "swing" && *last_state != "swing" {
            starts.push(st.utime as f64 * 1e-6);
        }
        *last_state = st.state_name.clone();
    }
    Ok(starts)
}

#[test]
fn plan_commit_walk_and_refusals() -> Result<()> {
    let mut s = Session::start_with("flat", 40.0, &[], true)?;
    s.wait_standing(1.0)?;
    let plan_file = plan_to_file(&s, "walk")?;
    let plan_arg = plan_file.to_str().context("temp path is UTF-8")?;
    s.operator(&["commit", plan_arg])?;
    run_until_accepted(&mut s, 1)?;
    let mut last_state = String::new();
    let t = s.time();
    let swings = run_counting_swings(&mut s, t + 12.0, &mut last_state)?;
    let st = s.status.clone().context("no status")?;
    ensure!(
        st.plans_accepted == 1,
        "plan not accepted: {}",
        st.last_plan_rejection
    );
    ensure!(swings >= 2, "walking did not start ({swings} swings)");
    ensure!(
        st.state_name == "standing" && !s.fell,
        "did not end standing: {} (fell {})",
        st.state_name,
        s.fell
    );
    let mid = (s.true_feet()?[0].translation.vector + s.true_feet()?[1].translation.vector) / 2.0;
    ensure!(
        (mid.x - 2.0).abs() < 0.1 && mid.y.abs() < 0.1,
        "ended at ({:.3}, {:.3}), not at the goal",
        mid.x,
        mid.y
    );

    // Stale: the same plan again, once it is older than the controller allows.
    let made: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan_file)?)?;
    let made = made["plan"]["utime"].as_i64().context("plan utime")? as f64 * 1e-6;
    let max_age = controller::walking::plan_check::PlanCheckSettings::default().max_age;
    s.run_until(made + max_age + 0.5, |_| Ok(()))?;
    s.operator(&["commit", plan_arg])?;
    let t = s.time();
    s.run_until(t + 0.5, |_| Ok(()))?;
    let st = s.status.clone().context("no status")?;
    ensure!(
        st.plans_rejected == 1,
        "a stale plan was not refused (accepted {}, rejected {})",
        st.plans_accepted,
        st.plans_rejected
    );
    ensure!(
        st.last_plan_rejection.contains("old"),
        "stale refusal reason: {}",
        st.last_plan_rejection
    );

    // Foreign: a plan that starts from feet a metre away.
    let step = StepSpec {
        side: 0,
        x: 0.3,
        y: 0.12,
        yaw: 0.0,
    };
    let mut foreign = plan_in_mid_feet(&st, &[step], 0.6, 0.25);
    for f in foreign.start_feet.iter_mut() {
        f.translation.x += 1.0;
    }
    s.publish_plan(&foreign)?;
    let t = s.time();
    s.run_until(t + 0.5, |_| Ok(()))?;
    let st = s.status.clone().context("no status")?;
    ensure!(st.plans_rejected == 2, "a foreign plan was not refused");
    ensure!(
        st.last_plan_rejection.contains("from where it is"),
        "foreign refusal reason: {}",
        st.last_plan_rejection
    );
    ensure!(
        st.state_name == "standing" && !s.fell,
        "refusals disturbed the robot"
    );
    Ok(())
}

/// STOP_WALKING from the operator tool mid-plan: the walk ends at the next touchdown
/// with one square-up step (two when the stop comes in a weight shift, whose step is
/// taken first), and the robot stands, feet side by side (judged from SIM_TRUTH),
/// without falling.
#[test]
fn stop_ends_walking_at_double_support() -> Result<()> {
    let mut s = Session::start_with("flat", 40.0, &[], true)?;
    s.wait_standing(1.0)?;
    let plan_file = plan_to_file(&s, "stop")?;
    s.operator(&["commit", plan_file.to_str().context("temp path is UTF-8")?])?;
    run_until_accepted(&mut s, 1)?;
    let mut last_state = String::new();
    let t = s.time();
    // 3 s from the acceptance: two or three swings, well before the plan's last steps
    let swings = run_counting_swings(&mut s, t + 3.0, &mut last_state)?;
    let planned = s.status.as_ref().map_or(0, |st| st.num_steps);
    ensure!(swings >= 2, "walking did not start ({swings} swings)");
    let sent = s.operator(&["stop"])?;
    // The sim time the tool stamped on STOP_WALKING; the session read nothing while the
    // tool ran, so the statuses since then are judged against that time.
    let stop_time: f64 = sent
        .split("at sim time ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .with_context(|| format!("no stop time in {sent:?}"))?;
    eprintln!("stop sent at sim time {stop_time:.3} s, after {swings} swings");
    let t = s.time();
    let starts = run_timing_swings(&mut s, t + 5.0, &mut last_state)?;
    // A swing may begin while the message is on its way (a few ticks); after it, only
    // the steps that honour the stop, each a swing and a weight shift long.
    let after: Vec<&f64> = starts.iter().filter(|t| **t > stop_time + 0.02).collect();
    let st = s.status.clone().context("no status")?;
    ensure!(!s.fell, "the robot fell");
    ensure!(
        st.state_name == "standing",
        "not standing after stop: {}",
        st.state_name
    );
    ensure!(
        after.len() <= 2 && after.iter().all(|t| **t < stop_time + 2.0),
        "swings started at {after:?} s after the stop at {stop_time:.3} s"
    );
    ensure!(
        swings as i32 + (after.len() as i32) < planned,
        "the stop came too late to test ({swings} + {} of {planned} steps)",
        after.len()
    );
    ensure_side_by_side(&s)
}

/// The true feet side by side: the left foot beside the right, in the right foot's frame,
/// at the square-up width of 0.25 m.
fn ensure_side_by_side(s: &Session) -> Result<()> {
    let [left, right] = s.true_feet()?;
    let beside = right.inverse() * left;
    let (x, y) = (beside.translation.x, beside.translation.y);
    let turned = angle_diff(yaw(&left), yaw(&right));
    eprintln!(
        "stopped with the left foot at ({x:.3}, {y:.3}) m from the right, {:.1} deg",
        turned.to_degrees()
    );
    ensure!(
        x.abs() < 0.05 && (y - 0.25).abs() < 0.05 && turned < 5f64.to_radians(),
        "feet not side by side at the end: left at ({x:.3}, {y:.3}) m, {:.1} deg from the right",
        turned.to_degrees()
    );
    Ok(())
}

/// Stops in every part of the stride: early and late in a weight shift, and in a swing,
/// each in a session of its own walking the same plan. Each must end standing, feet side
/// by side, with at most two more swings.
#[test]
fn stops_anywhere_in_the_stride_end_standing_square() -> Result<()> {
    // Seconds after the plan's acceptance, when the walk starts: the weight shift onto
    // the left foot's first step ends at about 1.0 s and the next swing lands at 1.7 s.
    // (Counted from the commit tool's return they were 1.1 s later, on an idle machine:
    // the session's time is behind the sim's by however long the tool took, and in a
    // loaded full suite a stop meant for the first weight shift came after a swing.)
    for after_acceptance in [0.9, 1.05, 1.4, 1.95] {
        let mut s = Session::start_with("flat", 40.0, &[], true)?;
        s.wait_standing(1.0)?;
        let plan = plan_to_file(&s, &format!("anywhere{after_acceptance}"))?;
        s.operator(&["commit", plan.to_str().context("temp path is UTF-8")?])?;
        run_until_accepted(&mut s, 1)?;
        let mut last_state = String::new();
        let t = s.time();
        let swings = run_counting_swings(&mut s, t + after_acceptance, &mut last_state)?;
        let phase = last_state.clone();
        s.stop_walking()?;
        let stop_time = s.time();
        let starts = run_timing_swings(&mut s, stop_time + 5.0, &mut last_state)?;
        let after = starts.iter().filter(|t| **t > stop_time + 0.02).count();
        eprintln!(
            "stop {after_acceptance} s after the plan was accepted, in {phase}, after {swings} swings; \
             {after} more"
        );
        let st = s.status.clone().context("no status")?;
        ensure!(!s.fell, "stop at {after_acceptance} s: the robot fell");
        ensure!(
            st.state_name == "standing" && after <= 2,
            "stop at {after_acceptance} s: {} with {after} swings after the stop",
            st.state_name
        );
        ensure_side_by_side(&s)?;
    }
    Ok(())
}
