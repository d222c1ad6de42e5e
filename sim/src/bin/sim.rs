//! The `sim` process: Atlas in Bullet on a scenario's terrain, over LCM.
//! Channels and the lockstep / real-time rules: see `sim::io`.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Parser;
use sim::io::{IoSettings, Mode};
use sim::step::{Sim, SimSettings};

#[derive(Parser, Debug)]
#[command(
    name = "sim",
    about = "foothold simulator: Atlas in Bullet (Featherstone, double precision) over LCM"
)]
struct Args {
    /// LCM URL (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0).
    #[arg(long, env = "LCM_DEFAULT_URL")]
    lcm_url: Option<String>,
    /// Embedded scenario name or a TOML file.
    #[arg(long, default_value = "flat")]
    scenario: String,
    /// List the embedded scenarios and exit.
    #[arg(long)]
    list: bool,
    /// Lockstep: each tick waits for the command answering its state (default).
    #[arg(long, conflicts_with = "realtime")]
    lockstep: bool,
    /// Real time: paced by the wall clock; late commands are held, then damped.
    #[arg(long)]
    realtime: bool,
    /// Atlas URDF (default: the project's models/atlas/atlas.urdf).
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// Stop after this much sim time [s] (default: the scenario's time limit).
    #[arg(long)]
    max_time: Option<f64>,
    /// Give up if the first command does not come within this many seconds (default: wait).
    #[arg(long)]
    startup_timeout: Option<f64>,
    /// Lockstep: give up when a tick waits longer than this for its command [s].
    #[arg(long, default_value_t = 5.0)]
    command_timeout: f64,
    /// Real time: ticks a missing command is held before safe damping.
    #[arg(long, default_value_t = 20)]
    hold_ticks: u32,
    /// Publish SIM_TRUTH every N ticks.
    #[arg(long, default_value_t = 1)]
    truth_every: u32,
    /// Busy-poll this many µs for each command before blocking (lower
    /// latency in lockstep; costs a core while waiting).
    #[arg(long, default_value_t = 0)]
    spin_us: u64,
    /// Switch sensor noise, bias and delay off.
    #[arg(long)]
    no_noise: bool,
}

fn main() -> Result<()> {
    let args = Args::parse();
    if args.list {
        for (name, description) in scenario::embedded::EMBEDDED {
            println!("{name:16} {description}");
        }
        return Ok(());
    }
    let mut scenario = scenario::load(&args.scenario)
        .with_context(|| format!("loading scenario {:?}", args.scenario))?;
    if args.no_noise {
        scenario.sensors.enabled = false;
    }
    let mut settings = SimSettings::default();
    if let Some(urdf) = args.urdf {
        settings.urdf = urdf;
    }
    let urdf = settings.urdf.display().to_string();
    let mut sim =
        Sim::new(scenario, settings).with_context(|| format!("building the sim from {urdf}"))?;
    let io = IoSettings {
        url: args.lcm_url,
        mode: if args.realtime {
            Mode::RealTime
        } else {
            Mode::Lockstep
        },
        max_time: args.max_time,
        startup_timeout: args.startup_timeout.map(Duration::from_secs_f64),
        command_timeout: Duration::from_secs_f64(args.command_timeout),
        hold_ticks: args.hold_ticks,
        truth_every: args.truth_every,
        spin: Duration::from_micros(args.spin_us),
    };
    let stats = sim::io::run(&mut sim, io)?;
    eprintln!(
        "sim: {} ticks, {:.3} s sim in {:.3} s wall (real-time factor {:.2}), cpu {:.0} us/tick, misses {}, invalid {}, stale {}",
        stats.ticks,
        stats.sim_seconds,
        stats.wall_seconds,
        stats.real_time_factor(),
        stats.cpu_seconds * 1e6 / stats.ticks.max(1) as f64,
        stats.misses,
        stats.invalid_commands,
        stats.stale_commands
    );
    Ok(())
}
