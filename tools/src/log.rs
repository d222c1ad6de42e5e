//! `foothold log record|play|info|export`: LCM logs in the lcm-logger
//! format (through the `lcm` crate), decoded through the runtime type
//! database.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use lcm::eventlog::{Event, LogError, LogReader, LogWriter, Recovery};
use lcm::playback::{play_file, PlaybackSettings};
use serde::Serialize;

use crate::bus::{self, RawTap};
use crate::cli::LogCommand;
use crate::spy::{Snapshot, SpyState};

pub fn run(lcm_url: &str, cmd: LogCommand) -> Result<()> {
    match cmd {
        LogCommand::Record {
            file,
            channels,
            duration,
            heartbeat,
        } => {
            let duration = duration
                .map(Duration::try_from_secs_f64)
                .transpose()
                .context("--duration must be a non-negative number of seconds")?;
            let stop = stop_flag()?;
            let n = record(
                lcm_url,
                &file,
                &channels,
                duration,
                heartbeat.as_deref(),
                &stop,
            )?;
            eprintln!("recorded {n} events to {}", file.display());
            Ok(())
        }
        LogCommand::Play {
            file,
            speed,
            channels,
        } => {
            let stop = stop_flag()?;
            let settings = PlaybackSettings::default()
                .speed(speed)
                .channels(&channels)
                .with_context(|| format!("--channels {channels:?} is not a valid regex"))?;
            let lcm = bus::open(lcm_url)?;
            let stats = play_file(&file, &lcm.publisher(), &settings, Some(&stop))
                .with_context(|| format!("playing {}", file.display()))?;
            eprintln!(
                "published {} events ({} bytes) in {:.2} s{}{}",
                stats.published,
                stats.bytes,
                stats.elapsed.as_secs_f64(),
                if stats.stopped { ", stopped early" } else { "" },
                stats
                    .truncated_at
                    .map(|o| format!(", log truncated at byte {o}"))
                    .unwrap_or_default()
            );
            Ok(())
        }
        LogCommand::Info {
            file,
            lcm_path,
            json,
        } => {
            let info = info(&file, &lcm_path)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&info)?);
            } else {
                print_info(&info);
            }
            Ok(())
        }
        LogCommand::Summary {
            file,
            scenario,
            json,
        } => {
            let goal = match &scenario {
                Some(name) => scenario::load(name)
                    .with_context(|| format!("--scenario {name}"))?
                    .goal
                    .map(|g| [g.x, g.y, g.yaw]),
                None => None,
            };
            let name = scenario.as_deref().unwrap_or("(unnamed)");
            let summary = crate::summary::summarize_log(&file, name, goal)
                .with_context(|| format!("summarising {}", file.display()))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                print!("{}", crate::summary::text(&summary));
            }
            Ok(())
        }
        LogCommand::Export {
            file,
            output,
            channels,
            lcm_path,
        } => {
            let n = match &output {
                Some(p) => {
                    let f = std::fs::File::create(p)
                        .with_context(|| format!("creating {}", p.display()))?;
                    export(&file, &channels, &lcm_path, BufWriter::new(f))?
                }
                None => export(&file, &channels, &lcm_path, std::io::stdout().lock())?,
            };
            if let Some(p) = output {
                eprintln!("exported {n} events to {}", p.display());
            }
            Ok(())
        }
    }
}

/// SIGINT / SIGTERM set the returned flag.
pub fn stop_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .context("installing signal handlers")?;
    }
    Ok(stop)
}

/// Record channels matching `pattern` until `duration` passes or `stop` is set.
/// Returns the number of events written.
pub fn record(
    lcm_url: &str,
    file: &Path,
    pattern: &str,
    duration: Option<Duration>,
    heartbeat: Option<&str>,
    stop: &AtomicBool,
) -> Result<i64> {
    let mut tap = RawTap::new(bus::open(lcm_url)?, pattern)?;
    let mut w = LogWriter::create(file).with_context(|| format!("creating {}", file.display()))?;
    let t0 = Instant::now();
    let mut failed: Option<LogError> = None;
    // A 1 Hz heartbeat, so a session's table shows the logger's health and rate.
    let mut beat = (t0, 0i64);
    let mut status = lcmtypes::foothold::process_status_t {
        name: heartbeat.unwrap_or_default().into(),
        pid: std::process::id() as i32,
        ..Default::default()
    };
    while !stop.load(Ordering::Relaxed) && duration.is_none_or(|d| t0.elapsed() < d) {
        if heartbeat.is_some() && beat.0.elapsed() >= Duration::from_secs(1) {
            let n = w.events_written();
            status.rate_hz = (n - beat.1) as f64 / beat.0.elapsed().as_secs_f64();
            status.ticks = n;
            status.wall_time = crate::util::wall_us();
            status.utime = status.wall_time;
            let _ = tap.lcm.publish(crate::stand_in::PROCESS_STATUS, &status);
            beat = (Instant::now(), n);
        }
        tap.pump(Duration::from_millis(100), |m| {
            if failed.is_none() {
                if let Err(e) = w.write_event(m.recv_utime, &m.channel, &m.data) {
                    failed = Some(e);
                }
            }
        })?;
        if let Some(e) = failed.take() {
            return Err(e).with_context(|| format!("writing {}", file.display()));
        }
        w.flush()
            .with_context(|| format!("writing {}", file.display()))?;
    }
    let n = w.events_written();
    w.finish()
        .with_context(|| format!("closing {}", file.display()))?;
    Ok(n)
}

/// What `log info` reports.
#[derive(Debug, Serialize)]
pub struct LogInfo {
    pub file: PathBuf,
    pub events: u64,
    pub bytes: u64,
    pub first_utime: Option<i64>,
    pub last_utime: Option<i64>,
    pub duration_s: f64,
    /// Corrupt stretches skipped while reading.
    pub resyncs: u64,
    /// Byte offset of an incomplete last event (logger killed mid-write).
    pub truncated_at: Option<u64>,
    /// Per channel, as the spy would have seen it live.
    pub channels: Snapshot,
}

/// Read every event of `file` into the spy's statistics.
pub fn info(file: &Path, lcm_path: &[PathBuf]) -> Result<LogInfo> {
    let db = crate::types::typedb(lcm_path)?;
    let mut spy = SpyState::new(db);
    let mut reader = LogReader::open(file, Recovery::Resync)
        .with_context(|| format!("opening {}", file.display()))?;
    let mut ev = Event::default();
    let (mut events, mut bytes) = (0u64, 0u64);
    let (mut first, mut last) = (None, None);
    let mut truncated_at = None;
    loop {
        match reader.read_into(&mut ev) {
            Ok(true) => {}
            Ok(false) => break,
            Err(LogError::Truncated { offset, .. }) => {
                truncated_at = Some(offset);
                break;
            }
            Err(e) => return Err(e).with_context(|| format!("reading {}", file.display())),
        }
        events += 1;
        bytes += ev.data.len() as u64;
        first.get_or_insert(ev.timestamp_us);
        last = Some(ev.timestamp_us);
        spy.on_message(&ev.channel, ev.timestamp_us, &ev.data);
    }
    let duration_s = match (first, last) {
        (Some(a), Some(b)) => (b - a) as f64 * 1e-6,
        _ => 0.0,
    };
    Ok(LogInfo {
        file: file.to_path_buf(),
        events,
        bytes,
        first_utime: first,
        last_utime: last,
        duration_s,
        resyncs: reader.stats().resyncs,
        truncated_at,
        channels: spy.snapshot(duration_s),
    })
}

fn print_info(i: &LogInfo) {
    println!("{}", i.file.display());
    println!(
        "  {} events, {} bytes, {:.3} s{}{}",
        i.events,
        i.bytes,
        i.duration_s,
        if i.resyncs > 0 {
            format!(", {} corrupt stretches skipped", i.resyncs)
        } else {
            String::new()
        },
        i.truncated_at
            .map(|o| format!(", truncated at byte {o}"))
            .unwrap_or_default()
    );
    println!(
        "  {:<28} {:<36} {:>8} {:>9} {:>6}",
        "channel", "type", "count", "rate Hz", "undec"
    );
    for c in &i.channels.channels {
        println!(
            "  {:<28} {:<36} {:>8} {:>9} {:>6}",
            c.channel,
            c.type_name.as_deref().unwrap_or("?"),
            c.count,
            c.rate_hz
                .map(|r| format!("{r:.1}"))
                .unwrap_or_else(|| "-".into()),
            c.undecodable + c.unknown_type
        );
    }
}

/// One line of a JSON Lines export.
#[derive(Serialize)]
struct ExportLine<'a> {
    event: i64,
    utime: i64,
    channel: &'a str,
    #[serde(rename = "type")]
    type_name: Option<String>,
    data: Option<serde_json::Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
}

/// Write every event on channels matching `pattern` as one JSON object per
/// line: `{event, utime, channel, type, data}`; an event that does not decode
/// has `data: null` and an `error`. Returns the number of lines.
pub fn export<W: Write>(
    file: &Path,
    pattern: &str,
    lcm_path: &[PathBuf],
    mut out: W,
) -> Result<u64> {
    let db = crate::types::typedb(lcm_path)?;
    let re = regex::Regex::new(&format!("^(?:{pattern})$"))
        .with_context(|| format!("--channels {pattern:?} is not a valid regex"))?;
    let mut reader = LogReader::open(file, Recovery::Resync)
        .with_context(|| format!("opening {}", file.display()))?;
    let mut ev = Event::default();
    let mut n = 0;
    loop {
        match reader.read_into(&mut ev) {
            Ok(true) => {}
            Ok(false) => break,
            Err(LogError::Truncated { offset, .. }) => {
                eprintln!("warning: log truncated at byte {offset}; every complete event exported");
                break;
            }
            Err(e) => return Err(e).with_context(|| format!("reading {}", file.display())),
        }
        if !re.is_match(&ev.channel) {
            continue;
        }
        let (type_name, data, error) = match db.decode(&ev.data) {
            Ok((def, v)) => (Some(def.name.full()), Some(v), None),
            Err(e) => (None, None, Some(e.to_string())),
        };
        let line = ExportLine {
            event: ev.event_number,
            utime: ev.timestamp_us,
            channel: &ev.channel,
            type_name,
            data,
            error,
        };
        serde_json::to_writer(&mut out, &line).context("writing JSON")?;
        out.write_all(b"\n").context("writing JSON")?;
        n += 1;
    }
    out.flush().context("writing JSON")?;
    Ok(n)
}
