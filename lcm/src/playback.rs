//! Plays a log back onto LCM at a chosen speed, keeping the logged gaps
//! between events (scaled by 1/speed).

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::eventlog::{Event, LogError, LogReader, Recovery};
use crate::rate_limit::RateLimit;
use crate::transport::Publisher;

/// Settings of one playback; build from `default()` and override.
#[derive(Debug, Clone)]
pub struct PlaybackSettings {
    /// Time scale: 1.0 is real time, 2.0 twice as fast; `<= 0` or infinite
    /// publishes as fast as possible (a burst: receivers with liblcm's
    /// default queue of 30 per subscription will drop the newest).
    pub speed: f64,
    /// Only channels matching this regex (anchored like liblcm's) are sent.
    pub channels: Option<regex::Regex>,
    /// What to do with corrupt events.
    pub recovery: Recovery,
}

impl Default for PlaybackSettings {
    fn default() -> Self {
        Self {
            speed: 1.0,
            channels: None,
            recovery: Recovery::Resync,
        }
    }
}

impl PlaybackSettings {
    pub fn speed(mut self, speed: f64) -> Self {
        self.speed = speed;
        self
    }

    /// Restricts playback to channels matching `pattern` (whole name).
    pub fn channels(mut self, pattern: &str) -> Result<Self, regex::Error> {
        self.channels = Some(regex::Regex::new(&format!("^(?:{pattern})$"))?);
        Ok(self)
    }

    pub fn recovery(mut self, recovery: Recovery) -> Self {
        self.recovery = recovery;
        self
    }
}

/// What a playback did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlaybackStats {
    pub published: u64,
    pub bytes: u64,
    /// Events left out by the channel filter.
    pub filtered: u64,
    /// Events liblcm refused to publish (logged, then skipped).
    pub publish_errors: u64,
    /// Bytes of corrupt log skipped (Resync).
    pub skipped_bytes: u64,
    /// Worst delay of a publish behind its scheduled time.
    pub max_lateness: Duration,
    /// Wall time of the playback.
    pub elapsed: Duration,
    /// Logged time span covered (last - first timestamp).
    pub log_span: Duration,
    /// Byte offset of an incomplete last event, if the log ends mid-event
    /// (a logger killed while writing); every complete event was played.
    pub truncated_at: Option<u64>,
    /// Whether `stop` ended it early.
    pub stopped: bool,
}

/// Plays the log at `path`. See [`play`].
pub fn play_file(
    path: impl AsRef<Path>,
    publisher: &Publisher,
    settings: &PlaybackSettings,
    stop: Option<&AtomicBool>,
) -> Result<PlaybackStats, LogError> {
    let mut reader = LogReader::open(path, settings.recovery)?;
    play(&mut reader, publisher, settings, stop)
}

/// Publishes every event of `reader` at its logged time offset divided by
/// `settings.speed`, until the end or until `stop` becomes true. A
/// truncated tail ends playback normally (see `truncated_at`); an I/O error
/// or, with [`Recovery::Strict`], a corrupt event is an error.
pub fn play<R: std::io::Read + std::io::Seek>(
    reader: &mut LogReader<R>,
    publisher: &Publisher,
    settings: &PlaybackSettings,
    stop: Option<&AtomicBool>,
) -> Result<PlaybackStats, LogError> {
    let paced = settings.speed.is_finite() && settings.speed > 0.0;
    let mut stats = PlaybackStats::default();
    let mut ev = Event::default();
    let mut t0: Option<(i64, Instant)> = None;
    let mut last_ts = 0i64;
    let mut warn = RateLimit::new(Duration::from_secs(1));
    let started = Instant::now();
    let result = loop {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            stats.stopped = true;
            break Ok(());
        }
        match reader.read_into(&mut ev) {
            Ok(true) => {}
            Ok(false) => break Ok(()),
            Err(LogError::Truncated { offset, .. }) => {
                tracing::warn!(
                    offset,
                    "log ends mid-event (truncated tail); playback stops there"
                );
                stats.truncated_at = Some(offset);
                break Ok(());
            }
            Err(e) => break Err(e),
        }
        let (ts0, wall0) = *t0.get_or_insert((ev.timestamp_us, Instant::now()));
        last_ts = ev.timestamp_us;
        if settings
            .channels
            .as_ref()
            .is_some_and(|re| !re.is_match(&ev.channel))
        {
            stats.filtered += 1;
            continue;
        }
        if paced {
            // Timestamps that go backwards are published at once.
            let offset_us = (ev.timestamp_us - ts0).max(0) as f64 / settings.speed;
            let due = wall0 + Duration::from_secs_f64(offset_us * 1e-6);
            if !sleep_until(due, stop) {
                stats.stopped = true;
                break Ok(());
            }
            stats.max_lateness = stats
                .max_lateness
                .max(Instant::now().saturating_duration_since(due));
        }
        match publisher.publish_raw(&ev.channel, &ev.data) {
            Ok(()) => {
                stats.published += 1;
                stats.bytes += ev.data.len() as u64;
            }
            Err(e) => {
                stats.publish_errors += 1;
                if let Some(suppressed) = warn.allow(Instant::now()) {
                    tracing::warn!(
                        event = ev.event_number,
                        suppressed,
                        "playback skips an event: {e}"
                    );
                }
            }
        }
    };
    stats.skipped_bytes = reader.stats().skipped_bytes;
    stats.elapsed = started.elapsed();
    if let Some((ts0, _)) = t0 {
        stats.log_span = Duration::from_micros((last_ts - ts0).max(0) as u64);
    }
    result.map(|()| stats)
}

/// Sleeps until `due`, waking every 50 ms to look at `stop`. False if stopped.
fn sleep_until(due: Instant, stop: Option<&AtomicBool>) -> bool {
    const SLICE: Duration = Duration::from_millis(50);
    loop {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            return false;
        }
        let now = Instant::now();
        if now >= due {
            return true;
        }
        std::thread::sleep((due - now).min(SLICE));
    }
}
