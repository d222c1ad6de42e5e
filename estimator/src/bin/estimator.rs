//! The estimator process: ATLAS_STATE in; EST_ROBOT_STATE and ESTIMATOR_STATUS
//! out once per message (same utime), PROCESS_STATUS at 1 Hz. Channels are
//! declared in `estimator::io`.

use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result};
use clap::Parser;
use estimator::io::{self, Heartbeat};
use estimator::{Estimator, EstimatorSettings, ModelKinematics};
use lcm::{Delivery, Lcm};
use lcmtypes::foothold::atlas_state_t;

/// Atlas state estimator: IMU orientation, leg odometry fused with the IMU in
/// a Kalman filter, filtered joint velocities, foot contacts and CoPs.
#[derive(Parser, Debug)]
#[command(name = "estimator", version)]
struct Args {
    /// LCM URL (default udpm://239.255.76.67:7667?ttl=0).
    #[arg(long, env = "LCM_DEFAULT_URL")]
    lcm_url: Option<String>,
    /// TOML file overriding any of the estimator settings.
    #[arg(long)]
    settings: Option<PathBuf>,
    /// Print the effective settings as TOML and exit.
    #[arg(long)]
    print_settings: bool,
    /// Stop after this many seconds of wall time (for bounded runs).
    #[arg(long)]
    run_for_s: Option<f64>,
}

fn wall_us() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_micros() as i64)
        .unwrap_or(0)
}

fn main() -> Result<()> {
    let args = Args::parse();
    let settings = match &args.settings {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("reading settings {}", p.display()))?;
            EstimatorSettings::from_toml(&text).with_context(|| format!("in {}", p.display()))?
        }
        None => EstimatorSettings::default(),
    };
    if args.print_settings {
        print!("{}", toml::to_string(&settings)?);
        return Ok(());
    }
    let kinematics = ModelKinematics::atlas().context("loading the Atlas model")?;
    let names = model::atlas::JOINT_NAMES.map(String::from);
    let mut est = Estimator::new(settings, kinematics, names.clone())?;

    let mut lcm = Lcm::new(args.lcm_url.as_deref()).context("opening LCM")?;
    let (sub, rx) = lcm
        .subscribe_channel::<atlas_state_t>(io::ATLAS_STATE, Delivery::Queue(4096))
        .context("subscribing to ATLAS_STATE")?;
    let mut robot_state = io::robot_state_template(&names);

    let start = Instant::now();
    let mut last_beat = Instant::now();
    let mut beat = Heartbeat::default();
    let mut ticks_at_beat = 0i64;
    let mut faults_seen = 0i32;
    let mut last_input: Option<Instant> = None;
    let publish_beat = |lcm: &Lcm, beat: &Heartbeat| {
        if let Err(e) = lcm.publish(io::PROCESS_STATUS, &io::process_status(beat)) {
            eprintln!("estimator: publishing PROCESS_STATUS: {e}");
        }
    };
    publish_beat(&lcm, &beat);
    loop {
        if let Some(limit) = args.run_for_s {
            if start.elapsed().as_secs_f64() >= limit {
                break;
            }
        }
        lcm.handle_timeout(Duration::from_millis(20))
            .context("LCM handle")?;
        while let Ok(received) = rx.try_recv() {
            let t0 = Instant::now();
            last_input = Some(t0);
            let (state, status) = est.step(&io::sensors_from_atlas_state(&received.msg));
            io::fill_robot_state(state, &mut robot_state);
            let mut status_msg = io::estimator_status(status);
            status_msg.process_us = t0.elapsed().as_secs_f64() * 1e6;
            faults_seen |= status.faults;
            beat.utime = status.utime;
            beat.valid = state.valid;
            beat.ticks += 1;
            // The state first: the controller is waiting for it in lockstep.
            if let Err(e) = lcm.publish(io::EST_ROBOT_STATE, &robot_state) {
                eprintln!("estimator: publishing EST_ROBOT_STATE: {e}");
            }
            if let Err(e) = lcm.publish(io::ESTIMATOR_STATUS, &status_msg) {
                eprintln!("estimator: publishing ESTIMATOR_STATUS: {e}");
            }
        }
        let since = last_beat.elapsed();
        if since >= Duration::from_secs(1) {
            beat.wall_time_us = wall_us();
            beat.rate_hz = (beat.ticks - ticks_at_beat) as f64 / since.as_secs_f64();
            beat.decode_errors = sub.stats().decode_errors() as i64;
            beat.faults_seen = faults_seen;
            beat.input_age_s = last_input.map(|t| t.elapsed().as_secs_f64());
            publish_beat(&lcm, &beat);
            ticks_at_beat = beat.ticks;
            faults_seen = 0;
            last_beat = Instant::now();
        }
    }
    Ok(())
}
