//! `foothold stand-in NAME`: a process that only reports PROCESS_STATUS at
//! 1 Hz, for launcher tests and dry runs of a session layout.

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use lcmtypes::foothold::process_status_t;

use crate::cli::StandInArgs;
use crate::util::wall_us;

pub const PROCESS_STATUS: &str = "PROCESS_STATUS";

pub fn run(lcm_url: &str, args: StandInArgs) -> Result<()> {
    let lcm = crate::bus::open(lcm_url)?;
    let exit_after = args
        .exit_after
        .map(Duration::try_from_secs_f64)
        .transpose()
        .context("--exit-after must be a non-negative number of seconds")?;
    let t0 = Instant::now();
    let mut status = process_status_t {
        name: args.name.clone(),
        pid: std::process::id() as i32,
        health: args.health,
        message: if args.health == 0 {
            String::new()
        } else {
            "stand-in told to report this".into()
        },
        ..Default::default()
    };
    // A 100 Hz "main loop" so the reported rate means something.
    let period = Duration::from_millis(10);
    let mut ticks = 0i64;
    let mut last_report = (t0, 0i64);
    loop {
        let due = t0 + period * (ticks as u32 + 1);
        if let Some(d) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
        ticks += 1;
        let now = Instant::now();
        if now.duration_since(last_report.0) >= Duration::from_secs(1) || ticks == 1 {
            let dt = now.duration_since(last_report.0).as_secs_f64();
            status.rate_hz = if ticks == 1 {
                0.0
            } else {
                (ticks - last_report.1) as f64 / dt
            };
            status.ticks = ticks;
            status.wall_time = wall_us();
            status.utime = status.wall_time;
            lcm.publish(PROCESS_STATUS, &status)
                .context("publishing PROCESS_STATUS")?;
            last_report = (now, ticks);
        }
        if exit_after.is_some_and(|d| now.duration_since(t0) >= d) {
            std::process::exit(args.exit_code.unwrap_or(0));
        }
    }
}
