//! The operator flow against a live session (issue 9): `foothold plan` asks the planner,
//! `foothold commit` starts the walk, `foothold stop` ends it at the next double support,
//! and stale or foreign plans are refused with a reason. Judged from CONTROLLER_STATUS
//! and SIM_TRUTH; everything runs as separate processes over LCM.

use anyhow::{ensure, Context, Result};
use foothold_tests::session::{plan_in_mid_feet, Session};

#[test]
fn plan_commit_stop_and_refusals() -> Result<()> {
    let mut s = Session::start_with("flat", 60.0, &[], true)?;
    s.wait_standing(1.0)?;
    let dir = std::env::temp_dir().join(format!("foothold-operator-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let plan_file = dir.join("plan.json");
    let plan_png = dir.join("plan.png");
    let plan_arg = plan_file.to_str().context("temp path is UTF-8")?;
    let shown = s.operator(&[
        "plan",
        "--goal",
        "2,0,0",
        "--save",
        plan_arg,
        "--png",
        plan_png.to_str().unwrap(),
    ])?;
    ensure!(plan_png.exists(), "plan picture not written");
    eprintln!("{shown}");

    s.operator(&["commit", plan_arg])?;
    // Walking starts: the controller accepts the plan and lifts a foot.
    let t_commit = s.time();
    let mut swings_started = 0;
    let mut last_state = String::new();
    s.run_until(t_commit + 4.0, |s| {
        if let Some(st) = &s.status {
            if st.state_name == "swing" && last_state != "swing" {
                swings_started += 1;
            }
            last_state = st.state_name.clone();
        }
        Ok(())
    })?;
    let st = s.status.clone().context("no status")?;
    ensure!(
        st.plans_accepted == 1,
        "plan not accepted: {}",
        st.last_plan_rejection
    );
    ensure!(
        swings_started >= 2,
        "walking did not start ({swings_started} swings)"
    );
    let planned_steps = st.num_steps;

    // Stop: no new swing may start once the current step has landed.
    s.operator(&["stop"])?;
    let in_swing_at_stop = last_state == "swing";
    let mut swings_after_stop = 0;
    let t_stop = s.time();
    s.run_until(t_stop + 4.0, |s| {
        if let Some(st) = &s.status {
            if st.state_name == "swing" && last_state != "swing" {
                swings_after_stop += 1;
            }
            last_state = st.state_name.clone();
        }
        Ok(())
    })?;
    let st = s.status.clone().context("no status")?;
    ensure!(
        st.state_name == "standing",
        "not standing after stop: {}",
        st.state_name
    );
    ensure!(
        swings_after_stop == 0,
        "{swings_after_stop} swings started after the stop (in swing at stop: {in_swing_at_stop})"
    );
    ensure!(
        swings_started < planned_steps,
        "the stop came too late to test ({swings_started} of {planned_steps} steps)"
    );
    ensure!(!s.fell, "the robot fell");

    // Stale: the same plan again, long after it was made.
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
    let mut foreign = plan_in_mid_feet(&st, &[], 0.6, 0.25);
    let step = foothold_tests::session::StepSpec {
        side: 0,
        x: 0.3,
        y: 0.12,
        yaw: 0.0,
    };
    foreign.steps = plan_in_mid_feet(&st, &[step], 0.6, 0.25).steps;
    foreign.num_steps = 1;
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
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
