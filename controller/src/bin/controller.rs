//! The controller process: EST_ROBOT_STATE in, ATLAS_COMMAND out (see `controller::io`).

use anyhow::{Context, Result};
use clap::Parser;
use controller::core::{ControllerCore, ControllerSettings};
use controller::io::{run, IoSettings};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// foothold's whole-body controller: the momentum-based QP with ICP/CMP balance, the
/// walking state machine, foothold exploration and lunging (Wiedebach et al. 2016).
///
/// It subscribes to EST_ROBOT_STATE, COMMITTED_FOOTSTEP_PLAN and STOP_WALKING, and
/// answers every state with one ATLAS_COMMAND of the same utime. It publishes
/// CONTROLLER_STATUS and a 1 Hz PROCESS_STATUS. When its state input goes stale it
/// drops to safe joint damping and says so in its status.
#[derive(Parser, Debug)]
#[command(version, about, long_about)]
struct Args {
    /// LCM URL (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0).
    #[arg(long, env = "LCM_DEFAULT_URL")]
    lcm_url: Option<String>,
    /// TOML file overriding controller settings (weights, gains, timing).
    #[arg(long, env = "FOOTHOLD_CONTROLLER_CONFIG")]
    config: Option<PathBuf>,
    /// Real-time mode: EST_ROBOT_STATE older than --stale-ms means safe damping.
    #[arg(long)]
    realtime: bool,
    #[arg(long, default_value_t = 20)]
    stale_ms: u64,
    /// Publish CONTROLLER_STATUS every N ticks.
    #[arg(long, default_value_t = 1)]
    status_every: u32,
    /// Exit once sim time reaches this many seconds.
    #[arg(long)]
    max_time: Option<f64>,
    /// Print the effective settings as TOML and exit.
    #[arg(long)]
    print_config: bool,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let settings: ControllerSettings = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            let settings: ControllerSettings =
                toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
            settings
                .check()
                .map_err(|why| anyhow::anyhow!("{}: {why}", path.display()))?;
            settings
        }
        None => ControllerSettings::default(),
    };
    if args.print_config {
        println!("{}", toml::to_string_pretty(&settings)?);
        return Ok(());
    }
    let mut core = ControllerCore::new(settings).context("setting up the controller")?;
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [libc_sigterm(), libc_sigint()] {
        signal_hook_flag(sig, stop.clone())?;
    }
    let io = IoSettings {
        url: args.lcm_url,
        realtime: args.realtime,
        stale_after: Duration::from_millis(args.stale_ms),
        status_every: args.status_every,
        max_time: args.max_time,
        ..IoSettings::default()
    };
    run(&mut core, io, &stop)?;
    if stop.load(Ordering::Relaxed) {
        eprintln!(
            "controller: stopped by signal after {} ticks",
            core.counters.ticks
        );
    }
    Ok(())
}

fn libc_sigterm() -> i32 {
    signal_hook::consts::SIGTERM
}

fn libc_sigint() -> i32 {
    signal_hook::consts::SIGINT
}

fn signal_hook_flag(sig: i32, flag: Arc<AtomicBool>) -> Result<()> {
    signal_hook::flag::register(sig, flag).context("installing a signal handler")?;
    Ok(())
}
