//! The planner process: answers FOOTSTEP_PLAN_REQUEST with
//! FOOTSTEP_PLAN_RESPONSE, planning on the latest TERRAIN_MAP or on the
//! request's inline terrain. Channels are declared in `planner::io`.

use std::sync::mpsc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::Context;
use clap::Parser;
use planner::io::{self, PlannerNode};

/// Footstep planner with foothold expectations (FOOTSTEP_PLAN_REQUEST in,
/// FOOTSTEP_PLAN_RESPONSE out, TERRAIN_MAP in, PROCESS_STATUS out).
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// LCM URL, e.g. udpm://239.255.76.67:7667?ttl=0
    #[arg(long, env = "LCM_DEFAULT_URL")]
    lcm_url: Option<String>,
    /// Stop after this many seconds (tests); run until killed when absent.
    #[arg(long)]
    exit_after: Option<f64>,
    /// Swing time of every step [s], on any stance (the default swings faster off a
    /// poor stance). A request that sets its own still wins.
    #[arg(long)]
    swing_time: Option<f64>,
    /// Swing time off a line or point stance [s] (default 0.4, towards the nominal 0.6
    /// as the stance gets better): the swing-time ablation of the paper's claim.
    #[arg(long)]
    poor_stance_swing_time: Option<f64>,
    /// Cost of a line foothold shorter than a full line (0.2 m), per unit of the
    /// shortfall (default 0, off); 1 costs a 10 cm line half a step. It slows the search.
    #[arg(long)]
    short_line_cost: Option<f64>,
    /// Search budget per request, in node expansions (default 80000): the same plan
    /// whatever the machine's load. A 30 s wall-clock backstop still applies.
    #[arg(long)]
    max_expansions: Option<usize>,
}

enum Inbound {
    Request(Vec<u8>),
    Map(Vec<u8>),
}

fn wall_us() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as i64)
}

/// Publishes an answer and logs it.
fn send_plan(lcm: &lcm::Lcm, plan: &lcmtypes::foothold::footstep_plan_t) {
    eprintln!(
        "planner: request {} -> status {} ({} steps, {:.1} ms) {}",
        plan.request_id,
        plan.status,
        plan.num_steps,
        plan.planning_time * 1e3,
        plan.reason
    );
    if let Err(e) = lcm.publish(io::FOOTSTEP_PLAN_RESPONSE, plan) {
        eprintln!("planner: cannot publish the plan: {e}");
    }
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let mut defaults = planner::PlannerParameters::default();
    if let Some(t) = args.swing_time {
        defaults.swing_time = t;
        defaults.fast_swing_time = t;
    }
    if let Some(t) = args.poor_stance_swing_time {
        defaults.fast_swing_time = t;
    }
    if let Some(c) = args.short_line_cost {
        defaults.cost_short_line = c;
    }
    if let Some(n) = args.max_expansions {
        defaults.max_expansions = n;
    }
    defaults.validate().context(
        "the planner's --swing-time, --poor-stance-swing-time, --short-line-cost or --max-expansions",
    )?;
    let mut lcm = lcm::Lcm::new(args.lcm_url.as_deref()).context("opening LCM")?;
    let (tx, rx) = mpsc::channel::<Inbound>();
    let tx_map = tx.clone();
    let _requests = lcm
        .subscribe_raw(io::FOOTSTEP_PLAN_REQUEST, move |_, bytes| {
            let _ = tx.send(Inbound::Request(bytes.to_vec()));
        })
        .context("subscribing to FOOTSTEP_PLAN_REQUEST")?;
    let _maps = lcm
        .subscribe_raw(io::TERRAIN_MAP, move |_, bytes| {
            let _ = tx_map.send(Inbound::Map(bytes.to_vec()));
        })
        .context("subscribing to TERRAIN_MAP")?;
    eprintln!("planner: listening on {}", lcm.url());

    let mut node = PlannerNode::with_defaults(defaults);
    let started = Instant::now();
    let mut last_status = Instant::now() - Duration::from_secs(10);
    let mut ticks: i64 = 0;
    let mut ticks_at_status: i64 = 0;
    loop {
        if let Err(e) = lcm.handle_timeout(Duration::from_millis(50)) {
            eprintln!("planner: LCM receive failed: {e}");
            std::thread::sleep(Duration::from_millis(50));
        }
        ticks += 1;
        while let Ok(msg) = rx.try_recv() {
            match msg {
                Inbound::Map(bytes) => {
                    if let Err(e) = node.on_terrain_map(&bytes) {
                        eprintln!("planner: {e}");
                    }
                }
                Inbound::Request(bytes) => {
                    let now = started.elapsed().as_secs_f64();
                    if let Some(plan) = node.take_request(&bytes, wall_us(), now) {
                        send_plan(&lcm, &plan);
                    }
                }
            }
        }
        for plan in node.due_answers(started.elapsed().as_secs_f64()) {
            send_plan(&lcm, &plan);
        }
        let since = last_status.elapsed().as_secs_f64();
        if since >= io::STATUS_PERIOD {
            let rate = (ticks - ticks_at_status) as f64 / since.min(10.0);
            let status = node.status(wall_us(), wall_us(), rate, ticks);
            if let Err(e) = lcm.publish(io::PROCESS_STATUS, &status) {
                eprintln!("planner: cannot publish PROCESS_STATUS: {e}");
            }
            last_status = Instant::now();
            ticks_at_status = ticks;
        }
        if args
            .exit_after
            .is_some_and(|t| started.elapsed().as_secs_f64() > t)
        {
            eprintln!(
                "planner: exit after {:.1} s",
                started.elapsed().as_secs_f64()
            );
            return Ok(());
        }
    }
}
