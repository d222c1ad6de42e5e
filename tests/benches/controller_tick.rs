//! Controller tick in closed loop (issue 6): sim, estimator and controller as separate
//! processes over LCM in lockstep, walking ten 0.3 m steps on `flat`. Every
//! CONTROLLER_STATUS carries that tick's time from state in to command out and the QP
//! solve time within it; this reports their medians and p99s, the tick against the
//! 1 ms budget of a 1 kHz loop, and the QP's share of the tick, all from the same run.
//!
//! Run: `cargo bench -p foothold-tests --bench controller_tick` (after building the
//! process binaries: `cargo build --release --workspace --bins`).

use anyhow::{ensure, Context, Result};
use foothold_tests::session::{forward_steps, plan_in_mid_feet, Session};

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() -> Result<()> {
    // `cargo bench` passes --bench; `cargo test --benches` runs it as a smoke test.
    if !std::env::args().any(|a| a == "--bench") {
        eprintln!(
            "controller_tick: run with `cargo bench -p foothold-tests --bench controller_tick`"
        );
        return Ok(());
    }
    let steps = forward_steps(10, 0.3, 0.12);
    let duration = 1.0 + 10.0 * 0.85 + 2.0;
    let mut s = Session::start("flat", duration + 1.0, &[])?;
    let status = s.wait_standing(1.0)?;
    let plan = plan_in_mid_feet(&status, &steps, 0.6, 0.25);
    s.keep_statuses = true;
    s.publish_plan(&plan)?;
    s.run_until(duration, |_| Ok(()))?;
    ensure!(!s.fell, "the robot fell; the timing is not of a walk");
    let walking: Vec<_> = s.statuses.iter().filter(|st| st.qp_status == 0).collect();
    ensure!(walking.len() > 1000, "only {} statuses", walking.len());
    let mut tick: Vec<f64> = walking.iter().map(|st| st.tick_us).collect();
    let mut qp: Vec<f64> = walking.iter().map(|st| st.qp_solve_us).collect();
    tick.sort_by(f64::total_cmp);
    qp.sort_by(f64::total_cmp);
    let (t50, t99) = (percentile(&tick, 0.5), percentile(&tick, 0.99));
    let (q50, q99) = (percentile(&qp, 0.5), percentile(&qp, 0.99));
    let last = s.statuses.last().context("no status")?;
    println!(
        "controller tick, closed loop (10 steps on flat, {} ticks): median {t50:.0} us, p99 {t99:.0} us, \
         max {:.0} us; p99 is {:.2}x the 1 ms budget",
        tick.len(),
        tick.last().copied().unwrap_or(0.0),
        t99 / 1000.0
    );
    println!(
        "  QP solve in the same ticks: median {q50:.0} us, p99 {q99:.0} us \
         ({:.2}x / {:.2}x of the tick); QP failures {}",
        q50 / t50,
        q99 / t99,
        last.qp_failures
    );
    Ok(())
}
