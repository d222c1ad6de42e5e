//! A trivial LCM controller for the sim: holds the scenario's start posture
//! with joint PD, answering every ATLAS_STATE with an ATLAS_COMMAND.
//! Exits after `--idle` seconds without a state.

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Parser;
use lcm::{Delivery, Lcm};
use lcmtypes::foothold::atlas_state_t;
use sim::io::{ATLAS_COMMAND, ATLAS_STATE};
use sim::pd_hold::{start_posture, PdGains, PdHold};

#[derive(Parser, Debug)]
#[command(
    name = "sim-pd-hold",
    about = "joint PD hold of the start posture over LCM (test and benchmark helper)"
)]
struct Args {
    #[arg(long, env = "LCM_DEFAULT_URL")]
    lcm_url: Option<String>,
    /// Scenario whose start posture to hold.
    #[arg(long, default_value = "flat")]
    scenario: String,
    /// Exit after this many seconds without ATLAS_STATE.
    #[arg(long, default_value_t = 2.0)]
    idle: f64,
    /// Busy-poll this many µs after each answer before blocking (the next state comes
    /// within one sim tick in lockstep; costs a core while waiting).
    #[arg(long, default_value_t = 0)]
    spin_us: u64,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let scenario =
        scenario::load(&args.scenario).with_context(|| format!("scenario {:?}", args.scenario))?;
    let mut pd = PdHold::new(&PdGains::default(), &start_posture(&scenario));
    let mut lcm = Lcm::new(args.lcm_url.as_deref())?;
    let (_sub, states) =
        lcm.subscribe_channel::<atlas_state_t>(ATLAS_STATE, Delivery::KeepLatest)?;
    let idle = Duration::from_secs_f64(args.idle);
    let mut last = Instant::now();
    let mut answered = 0u64;
    let spin = Duration::from_micros(args.spin_us);
    while last.elapsed() < idle {
        let wait = if last.elapsed() < spin {
            Duration::ZERO
        } else {
            Duration::from_millis(50)
        };
        lcm.handle_timeout(wait)?;
        while let Ok(r) = states.try_recv() {
            lcm.publish(ATLAS_COMMAND, pd.answer(&r.msg))?;
            answered += 1;
            last = Instant::now();
        }
    }
    eprintln!("sim-pd-hold: answered {answered} states");
    Ok(())
}
