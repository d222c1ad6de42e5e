//! Plans every seed of a random scenario family from its start feet, in-process, and
//! prints each search's status, planning time and expansions: how `max_expansions`
//! was chosen, and where to look first when a seed does not plan.
//!
//! `cargo run --release -p planner --example plan_seeds -- random-lines 1 50`, or
//! `... -- lines --steps` for one embedded scenario and its steps.

use anyhow::Context;
use clap::Parser;
use planner::{plan, request_for_scenario, PlanStatus, PlannerParameters};

/// Plan seeds FIRST..=LAST of a family (or, without them, the scenario itself) and print
/// status, time and expansions.
#[derive(Parser, Debug)]
#[command(about)]
struct Args {
    /// Scenario family with a seed, e.g. random-lines (run as random-lines:N), or any
    /// embedded scenario when no seeds are given.
    family: String,
    first: Option<u64>,
    last: Option<u64>,
    /// Expansion budget (default: the planner's).
    #[arg(long)]
    max_expansions: Option<usize>,
    /// Obstacle clearance around the sole [m] (default: the planner's).
    #[arg(long)]
    obstacle_clearance: Option<f64>,
    /// Print every step: side, sole position and expected foothold kind.
    #[arg(long)]
    steps: bool,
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
    if let Some(c) = args.obstacle_clearance {
        params.obstacle_clearance = c;
    }
    params
        .validate()
        .context("--max-expansions or --obstacle-clearance")?;
    let (mut planned, mut times) = (0, Vec::new());
    let names: Vec<String> = match (args.first, args.last) {
        (Some(first), Some(last)) => (first..=last)
            .map(|seed| format!("{}:{seed}", args.family))
            .collect(),
        (Some(seed), None) => vec![format!("{}:{seed}", args.family)],
        _ => vec![args.family.clone()],
    };
    for name in names {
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
        if args.steps {
            for (i, st) in out.steps.iter().enumerate() {
                println!(
                    "  {i:2} {:?} ({:.3}, {:.3}, {:.3}) yaw {:.2} {:?}",
                    st.side, st.pose.x, st.pose.y, st.pose.z, st.pose.yaw, st.foothold.kind
                );
            }
        }
    }
    times.sort_by(f64::total_cmp);
    let median = times.get(times.len() / 2).copied().unwrap_or(f64::NAN);
    println!(
        "{planned} of {} planned; median planning time {median:.2} s",
        times.len()
    );
    Ok(())
}
