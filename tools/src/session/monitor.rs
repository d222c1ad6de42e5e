//! The run monitor's state: the process table joined with each process's
//! PROCESS_STATUS heartbeat, the recent events, and walking progress. A plain
//! struct that tests drive; `ui` draws it.

use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};

use super::supervisor::{ProcState, ProcessRow, SessionEvent};

/// A heartbeat is stale after this long without a new one (they come at 1 Hz).
pub const HEARTBEAT_STALE: Duration = Duration::from_millis(3000);

/// The fields of one PROCESS_STATUS that the table shows.
#[derive(Clone, Debug, PartialEq)]
pub struct Heartbeat {
    pub name: String,
    pub pid: i32,
    /// foothold.process_status_t HEALTH_OK / WARN / ERROR.
    pub health: i8,
    pub message: String,
    pub rate_hz: f64,
    pub ticks: i64,
    pub decode_errors: i64,
}

/// Health as the table shows it.
#[derive(Clone, Debug, PartialEq)]
pub enum Health {
    /// Not running, so no health to speak of.
    Down,
    /// Running, but no PROCESS_STATUS seen from it yet.
    NoStatus,
    /// Its last PROCESS_STATUS is older than [`HEARTBEAT_STALE`].
    Stale {
        age: Duration,
    },
    Ok,
    Warn(String),
    Error(String),
}

impl Health {
    pub fn label(&self) -> String {
        match self {
            Health::Down => "-".into(),
            Health::NoStatus => "no status".into(),
            Health::Stale { age } => format!("stale {:.0}s", age.as_secs_f64()),
            Health::Ok => "ok".into(),
            Health::Warn(m) if m.is_empty() => "warn".into(),
            Health::Warn(m) => format!("warn: {m}"),
            Health::Error(m) if m.is_empty() => "error".into(),
            Health::Error(m) => format!("error: {m}"),
        }
    }

    pub fn is_good(&self) -> bool {
        matches!(self, Health::Ok)
    }
}

/// One row as displayed: the session's row plus what the process says.
#[derive(Clone, Debug)]
pub struct MonitorRow {
    pub row: ProcessRow,
    pub health: Health,
    pub rate_hz: Option<f64>,
    pub uptime: Option<Duration>,
}

/// Everything the monitor shows.
#[derive(Debug)]
pub struct RunMonitor {
    pub title: String,
    pub started: Instant,
    rows: Vec<ProcessRow>,
    heartbeats: BTreeMap<String, (Heartbeat, Instant)>,
    /// Newest last, with the time since start.
    pub events: VecDeque<(Duration, String)>,
    pub max_events: usize,
    /// Free-form progress lines (walking: step k of n, state, falls).
    pub progress: Vec<String>,
    pub quit_requested: bool,
}

impl RunMonitor {
    pub fn new(title: impl Into<String>, started: Instant) -> Self {
        RunMonitor {
            title: title.into(),
            started,
            rows: Vec::new(),
            heartbeats: BTreeMap::new(),
            events: VecDeque::new(),
            max_events: 200,
            progress: Vec::new(),
            quit_requested: false,
        }
    }

    pub fn set_rows(&mut self, rows: &[ProcessRow]) {
        self.rows.clear();
        self.rows.extend_from_slice(rows);
    }

    pub fn heartbeat(&mut self, hb: Heartbeat, now: Instant) {
        self.heartbeats.insert(hb.name.clone(), (hb, now));
    }

    pub fn event(&mut self, now: Instant, text: impl Into<String>) {
        self.events
            .push_back((now.saturating_duration_since(self.started), text.into()));
        while self.events.len() > self.max_events {
            self.events.pop_front();
        }
    }

    pub fn session_events(&mut self, now: Instant, events: &[SessionEvent]) {
        for e in events {
            self.event(now, e.to_string());
        }
    }

    /// The table joined with heartbeats, as of `now`. A heartbeat only
    /// counts if it came after the current incarnation started, so a restarted
    /// process shows "no status" until it reports again.
    pub fn table(&self, now: Instant) -> Vec<MonitorRow> {
        self.rows
            .iter()
            .map(|row| {
                let (health, rate_hz, uptime) = match row.state {
                    ProcState::Running { since, .. } => {
                        let uptime = now.saturating_duration_since(since);
                        match self.heartbeats.get(&row.name) {
                            Some((hb, at)) if *at >= since => {
                                let age = now.saturating_duration_since(*at);
                                let h = if age > HEARTBEAT_STALE {
                                    Health::Stale { age }
                                } else {
                                    match hb.health {
                                        0 => Health::Ok,
                                        1 => Health::Warn(hb.message.clone()),
                                        _ => Health::Error(hb.message.clone()),
                                    }
                                };
                                (h, Some(hb.rate_hz), Some(uptime))
                            }
                            _ => (Health::NoStatus, None, Some(uptime)),
                        }
                    }
                    _ => (Health::Down, None, None),
                };
                MonitorRow {
                    row: row.clone(),
                    health,
                    rate_hz,
                    uptime,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn row(name: &str, state: ProcState) -> ProcessRow {
        ProcessRow {
            name: name.into(),
            command: name.into(),
            restart_policy: "never".into(),
            state,
            restarts: 0,
            last_exit: None,
            log_path: PathBuf::from(format!("{name}.log")),
        }
    }

    fn hb(name: &str, health: i8) -> Heartbeat {
        Heartbeat {
            name: name.into(),
            pid: 1,
            health,
            message: "late".into(),
            rate_hz: 1000.0,
            ticks: 5,
            decode_errors: 0,
        }
    }

    #[test]
    fn health_follows_heartbeats_and_goes_stale() {
        let t0 = Instant::now();
        let mut m = RunMonitor::new("t", t0);
        m.set_rows(&[
            row("sim", ProcState::Running { pid: 10, since: t0 }),
            row("est", ProcState::Running { pid: 11, since: t0 }),
            row("gone", ProcState::Stopped),
        ]);
        m.heartbeat(hb("sim", 0), t0 + Duration::from_secs(1));
        m.heartbeat(hb("est", 1), t0 + Duration::from_secs(1));
        let t = m.table(t0 + Duration::from_secs(2));
        assert_eq!(t[0].health, Health::Ok);
        assert_eq!(t[0].rate_hz, Some(1000.0));
        assert_eq!(t[1].health, Health::Warn("late".into()));
        assert_eq!(t[2].health, Health::Down);
        let t = m.table(t0 + Duration::from_secs(5));
        assert!(matches!(t[0].health, Health::Stale { .. }));
    }

    #[test]
    fn heartbeat_from_before_a_restart_does_not_count() {
        let t0 = Instant::now();
        let mut m = RunMonitor::new("t", t0);
        m.heartbeat(hb("sim", 0), t0);
        m.set_rows(&[row(
            "sim",
            ProcState::Running {
                pid: 12,
                since: t0 + Duration::from_secs(1),
            },
        )]);
        let t = m.table(t0 + Duration::from_secs(2));
        assert_eq!(t[0].health, Health::NoStatus);
    }
}
