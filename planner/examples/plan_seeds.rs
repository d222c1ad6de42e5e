//! Plans every seed of a random scenario family from its start feet, in-process, and
//! prints each search's status, planning time and expansions: how `max_expansions`
//! was chosen, and where to look first when a seed does not plan.
//!
//! `cargo run --release -p planner --example plan_seeds -- random-lines 1 50`

use anyhow::Context;
use clap::Parser;
use planner::{plan, request_for_scenario, PlanStatus, PlannerParameters};

/// Plan seeds FIRST..=LAST of a family and print status, time and expansions.
#[derive(Parser, Debug)]
#[command(about)]
struct Args {
    /// Scenario family with a seed, e.g. random-lines (run as random-lines:N).
    family: String,
    first: u64,
    last: u64,
    /// Expansion budget (default: the planner's).
    #[arg(long)]
    max_expansions: Option<usize>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let mut params = PlannerParameters {
        time_budget: 60.0,
        ..Default::default()
    };
    if let Some(n) = args.max_expansions {
        params.max_expansions = n;
    }
    params.validate().context("--max-expansions")?;
    let (mut planned, mut times) = (0, Vec::new());
    for seed in args.first..=args.last {
        let name = format!("{}:{seed}", args.family);
        let s = scenario::embedded::load(&name).with_context(|| format!("scenario {name}"))?;
        let req = request_for_scenario(&s, 1).with_context(|| format!("{name} has no goal"))?;
        let out = plan(&req, &s.geometry(), &params);
        let ok = out.status == PlanStatus::Ok;
        planned += ok as usize;
        times.push(out.planning_time);
        println!(
            "{name}: {:?} in {:.2} s, {} steps, {} expansions{}",
            out.status,
            out.planning_time,
            out.steps.len(),
            out.expansions,
            if ok {
                String::new()
            } else {
                format!(" ({})", out.reason)
            }
        );
    }
    times.sort_by(f64::total_cmp);
    let median = times.get(times.len() / 2).copied().unwrap_or(f64::NAN);
    println!(
        "{planned} of {} planned; median planning time {median:.2} s",
        times.len()
    );
    Ok(())
}
