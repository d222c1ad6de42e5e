//! Controller I in closed loop (issue 6): sim, estimator and controller as separate
//! processes over LCM multicast in lockstep, with the sim's default sensor noise, judged
//! from SIM_TRUTH. Each run must end without a fall and with the final stance within
//! 5 cm and 5° of the plan's.

use anyhow::{ensure, Result};
use foothold_tests::session::{
    final_stance, forward_steps, plan_in_mid_feet, stance_error, Session, StepSpec,
};

const POS_TOL: f64 = 0.05;
const YAW_TOL_DEG: f64 = 5.0;
const HALF_WIDTH: f64 = 0.12;

fn check_final(session: &Session, want: &[nalgebra::Isometry3<f64>; 2], what: &str) -> Result<()> {
    ensure!(
        !session.fell,
        "{what}: the robot fell (min pelvis height {:.3} m)",
        session.min_pelvis_z
    );
    ensure!(
        session.min_pelvis_z > 0.7,
        "{what}: pelvis dropped to {:.3} m",
        session.min_pelvis_z
    );
    let (pos, yaw) = stance_error(&session.true_feet()?, want);
    eprintln!(
        "{what}: final stance error {:.1} mm, {:.2} deg; min pelvis z {:.3} m",
        pos * 1e3,
        yaw.to_degrees(),
        session.min_pelvis_z
    );
    ensure!(
        pos < POS_TOL,
        "{what}: final stance {:.1} mm from the plan",
        pos * 1e3
    );
    ensure!(
        yaw.to_degrees() < YAW_TOL_DEG,
        "{what}: final stance {:.2} deg from the plan",
        yaw.to_degrees()
    );
    let s = session.status.as_ref().expect("status seen");
    ensure!(
        s.state_name == "standing",
        "{what}: controller ended `{}`",
        s.state_name
    );
    ensure!(
        s.qp_failures == 0 && s.safe_mode_entries == 0,
        "{what}: {} QP failures, {} safe-mode entries",
        s.qp_failures,
        s.safe_mode_entries
    );
    Ok(())
}

/// Walk `steps` (mid-feet frame) and stand; then check the stance against the plan.
fn walk(
    what: &str,
    steps: &[StepSpec],
    swing: f64,
    transfer: f64,
    settle_after: f64,
) -> Result<()> {
    let duration: f64 = 1.0 + steps.len() as f64 * (swing + transfer) + settle_after;
    let mut s = Session::start("flat", duration + 1.0, &[])?;
    let status = s.wait_standing(1.0)?;
    let plan = plan_in_mid_feet(&status, steps, swing, transfer);
    let want = final_stance(&plan);
    s.publish_plan(&plan)?;
    s.run_until(duration, |_| Ok(()))?;
    let st = s.status.as_ref().expect("status");
    ensure!(
        st.plans_accepted == 1,
        "{what}: plan not accepted: {}",
        st.last_plan_rejection
    );
    check_final(&s, &want, what)
}

#[test]
fn stands_for_20_seconds() -> Result<()> {
    let mut s = Session::start("flat", 21.5, &[])?;
    let start = s.wait_standing(1.0)?;
    let want = final_stance(&plan_in_mid_feet(&start, &[], 0.6, 0.25));
    let pelvis0 = s.truth.as_ref().unwrap().pelvis_pose.translation.clone();
    s.run_until(21.0, |_| Ok(()))?;
    let p = &s.truth.as_ref().unwrap().pelvis_pose.translation;
    let drift = ((p.x - pelvis0.x).powi(2) + (p.y - pelvis0.y).powi(2)).sqrt();
    eprintln!("stand: pelvis drift {:.1} mm over 20 s", drift * 1e3);
    ensure!(
        drift < 0.02,
        "pelvis drifted {:.1} mm while standing",
        drift * 1e3
    );
    check_final(&s, &want, "stand 20 s")
}

#[test]
fn walks_ten_steps_forward() -> Result<()> {
    // 0.3 m steps: each step lands 0.3 m ahead of the previous one.
    let steps = forward_steps(10, 0.3, HALF_WIDTH);
    walk("10 steps forward", &steps, 0.6, 0.25, 2.0)
}

#[test]
fn turns_90_degrees_in_place() -> Result<()> {
    let yaws = [22.5f64, 45.0, 67.5, 90.0, 90.0];
    let steps: Vec<StepSpec> = yaws
        .iter()
        .enumerate()
        .map(|(i, &deg)| {
            let side = (i % 2) as i8;
            let a = deg.to_radians();
            let off = if side == 0 { HALF_WIDTH } else { -HALF_WIDTH };
            StepSpec {
                side,
                x: -off * a.sin(),
                y: off * a.cos(),
                yaw: a,
            }
        })
        .collect();
    walk("turn 90 deg", &steps, 0.6, 0.25, 2.0)
}

/// Ten lateral steps, 1 m to the left. They load the ankle roll (45 N m in this model), so
/// the contact points and the CMP are kept where the ankles can hold them.
#[test]
fn walks_one_metre_sideways() -> Result<()> {
    let steps: Vec<StepSpec> = (0..10)
        .map(|i| {
            let side = (i % 2) as i8;
            let shift = 0.2 * (i / 2 + 1) as f64;
            StepSpec {
                side,
                x: 0.0,
                y: shift + if side == 0 { HALF_WIDTH } else { -HALF_WIDTH },
                yaw: 0.0,
            }
        })
        .collect();
    walk("1 m sideways", &steps, 0.6, 0.25, 3.5)
}

#[test]
fn recovers_from_a_lateral_push_while_standing() -> Result<()> {
    let mut s = Session::start("flat", 7.0, &[])?;
    let start = s.wait_standing(1.5)?;
    let want = final_stance(&plan_in_mid_feet(&start, &[], 0.6, 0.25));
    s.push([0.0, 200.0, 0.0], 0.1)?;
    let mut max_dy: f64 = 0.0;
    let y0 = s.truth.as_ref().unwrap().pelvis_pose.translation.y;
    s.run_until(6.5, |s| {
        if let Some(t) = &s.truth {
            max_dy = max_dy.max((t.pelvis_pose.translation.y - y0).abs());
        }
        Ok(())
    })?;
    eprintln!("push: pelvis moved up to {:.1} mm sideways", max_dy * 1e3);
    ensure!(
        max_dy > 0.005,
        "the push did not move the robot ({:.1} mm): was it applied?",
        max_dy * 1e3
    );
    check_final(&s, &want, "200 N lateral push")
}
