//! The session core: start every process, reap the ones that end, restart
//! them by policy, and stop them all at the end. It knows no LCM and no
//! terminal; the launcher feeds it time and reads its table.

use std::path::{Path, PathBuf};
use std::process::Child;
use std::time::{Duration, Instant};

use super::child::{self, ExitInfo};
use super::spec::{check_names, ProcessSpec, RestartDecision};
use super::SessionError;

/// Where a process stands.
#[derive(Clone, Debug, PartialEq)]
pub enum ProcState {
    Running {
        pid: u32,
        since: Instant,
    },
    /// Ended with a failure; starts again at `at`.
    Backoff {
        at: Instant,
        last: ExitInfo,
    },
    /// Ended and will not be restarted (clean exit, or no restarts left).
    Exited {
        last: ExitInfo,
        gave_up: bool,
    },
    /// Could not be started (missing program, bad permissions).
    SpawnFailed {
        error: String,
        gave_up: bool,
    },
    /// Stopped by the session shutting down.
    Stopped,
}

impl ProcState {
    pub fn label(&self) -> &'static str {
        match self {
            ProcState::Running { .. } => "running",
            ProcState::Backoff { .. } => "restarting",
            ProcState::Exited { gave_up: true, .. } => "failed",
            ProcState::Exited { .. } => "exited",
            ProcState::SpawnFailed { .. } => "spawn-failed",
            ProcState::Stopped => "stopped",
        }
    }
}

/// One line of the process table, as the session sees it.
#[derive(Clone, Debug)]
pub struct ProcessRow {
    pub name: String,
    pub command: String,
    pub restart_policy: String,
    pub state: ProcState,
    pub restarts: u32,
    pub last_exit: Option<ExitInfo>,
    pub log_path: PathBuf,
}

impl ProcessRow {
    pub fn pid(&self) -> Option<u32> {
        match self.state {
            ProcState::Running { pid, .. } => Some(pid),
            _ => None,
        }
    }
}

/// Something that happened, for the event log and for tests.
#[derive(Clone, Debug, PartialEq)]
pub enum SessionEvent {
    Started {
        name: String,
        pid: u32,
        attempt: u32,
    },
    Exited {
        name: String,
        pid: u32,
        exit: ExitInfo,
    },
    RestartScheduled {
        name: String,
        after: Duration,
        attempt: u32,
    },
    GaveUp {
        name: String,
        restarts: u32,
    },
    SpawnFailed {
        name: String,
        error: String,
    },
}

impl std::fmt::Display for SessionEvent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SessionEvent::Started { name, pid, attempt } if *attempt == 0 => {
                write!(f, "{name} started (pid {pid})")
            }
            SessionEvent::Started { name, pid, attempt } => {
                write!(f, "{name} restarted (pid {pid}, restart {attempt})")
            }
            SessionEvent::Exited { name, pid, exit } => {
                write!(f, "{name} (pid {pid}) ended: {exit}")
            }
            SessionEvent::RestartScheduled {
                name,
                after,
                attempt,
            } => write!(
                f,
                "{name}: restart {attempt} in {:.1} s",
                after.as_secs_f64()
            ),
            SessionEvent::GaveUp { name, restarts } => {
                write!(
                    f,
                    "{name}: failed, not restarting (after {restarts} restarts)"
                )
            }
            SessionEvent::SpawnFailed { name, error } => write!(f, "{name}: {error}"),
        }
    }
}

/// What shutdown did.
#[derive(Clone, Debug, Default)]
pub struct ShutdownReport {
    /// Ended after SIGTERM.
    pub terminated: Vec<String>,
    /// Still alive after the timeout and SIGKILLed.
    pub killed: Vec<String>,
}

/// Settings of a session, with defaults.
#[derive(Clone, Debug)]
pub struct SessionSettings {
    pub run_dir: PathBuf,
    pub lcm_url: String,
    /// How long SIGTERM gets before SIGKILL.
    pub kill_timeout: Duration,
}

impl SessionSettings {
    pub fn new(run_dir: impl Into<PathBuf>, lcm_url: impl Into<String>) -> Self {
        SessionSettings {
            run_dir: run_dir.into(),
            lcm_url: lcm_url.into(),
            kill_timeout: Duration::from_secs(3),
        }
    }

    pub fn kill_timeout(mut self, t: Duration) -> Self {
        self.kill_timeout = t;
        self
    }
}

struct Managed {
    spec: ProcessSpec,
    child: Option<Child>,
    /// Process groups of earlier incarnations whose members may still live.
    old_groups: Vec<u32>,
    row: ProcessRow,
}

/// A running set of processes.
pub struct Session {
    settings: SessionSettings,
    procs: Vec<Managed>,
    rows: Vec<ProcessRow>,
    shut_down: bool,
}

impl Session {
    /// Create the run directory and start every process. A process that
    /// cannot be started is reported (and retried by its policy), not fatal:
    /// the others still run.
    pub fn start(
        specs: Vec<ProcessSpec>,
        settings: SessionSettings,
        now: Instant,
    ) -> Result<(Self, Vec<SessionEvent>), SessionError> {
        check_names(&specs)?;
        std::fs::create_dir_all(&settings.run_dir).map_err(|e| SessionError::Io {
            what: format!("creating run directory {}", settings.run_dir.display()),
            source: e,
        })?;
        let procs = specs
            .into_iter()
            .map(|spec| {
                let log_path = settings.run_dir.join(format!("{}.log", spec.name));
                let row = ProcessRow {
                    name: spec.name.clone(),
                    command: spec.command_line(),
                    restart_policy: spec.restart.label(),
                    state: ProcState::Stopped,
                    restarts: 0,
                    last_exit: None,
                    log_path,
                };
                Managed {
                    spec,
                    child: None,
                    old_groups: Vec::new(),
                    row,
                }
            })
            .collect();
        let mut s = Session {
            settings,
            procs,
            rows: Vec::new(),
            shut_down: false,
        };
        let mut events = Vec::new();
        for i in 0..s.procs.len() {
            s.launch(i, now, &mut events);
        }
        s.refresh_rows();
        Ok((s, events))
    }

    pub fn run_dir(&self) -> &Path {
        &self.settings.run_dir
    }

    pub fn lcm_url(&self) -> &str {
        &self.settings.lcm_url
    }

    /// The process table.
    pub fn rows(&self) -> &[ProcessRow] {
        &self.rows
    }

    /// True when no process runs or waits for a restart.
    pub fn all_ended(&self) -> bool {
        self.procs.iter().all(|m| {
            matches!(
                m.row.state,
                ProcState::Exited { .. }
                    | ProcState::Stopped
                    | ProcState::SpawnFailed { gave_up: true, .. }
            )
        })
    }

    /// Reap ended processes and start the ones whose backoff has passed.
    pub fn poll(&mut self, now: Instant) -> Vec<SessionEvent> {
        let mut events = Vec::new();
        if self.shut_down {
            return events;
        }
        for i in 0..self.procs.len() {
            self.reap(i, now, &mut events);
            if let ProcState::Backoff { at, .. } = self.procs[i].row.state {
                if now >= at {
                    self.launch(i, now, &mut events);
                }
            }
        }
        self.refresh_rows();
        events
    }

    fn reap(&mut self, i: usize, now: Instant, events: &mut Vec<SessionEvent>) {
        let m = &mut self.procs[i];
        let Some(child) = m.child.as_mut() else {
            return;
        };
        let status = match child.try_wait() {
            Ok(Some(s)) => s,
            Ok(None) => return,
            Err(e) => {
                // Waiting failed: treat it as ended so the table does not lie.
                events.push(SessionEvent::SpawnFailed {
                    name: m.spec.name.clone(),
                    error: format!("waiting for it failed: {e}"),
                });
                return;
            }
        };
        let pid = child.id();
        m.child = None;
        // Anything it left in its group goes now, before a new incarnation.
        if child::group_alive(pid) {
            child::signal_group(pid, libc::SIGKILL);
            m.old_groups.push(pid);
        }
        let exit = ExitInfo::from_status(status);
        m.row.last_exit = Some(exit);
        events.push(SessionEvent::Exited {
            name: m.spec.name.clone(),
            pid,
            exit,
        });
        Self::apply_policy(m, exit.failed(), Some(exit), now, events);
    }

    fn apply_policy(
        m: &mut Managed,
        failed: bool,
        last: Option<ExitInfo>,
        now: Instant,
        events: &mut Vec<SessionEvent>,
    ) {
        match m.spec.restart.decide(failed, m.row.restarts) {
            RestartDecision::Restart { after, attempt } => {
                m.row.state = ProcState::Backoff {
                    at: now + after,
                    last: last.unwrap_or(ExitInfo::Code(-1)),
                };
                events.push(SessionEvent::RestartScheduled {
                    name: m.spec.name.clone(),
                    after,
                    attempt,
                });
            }
            RestartDecision::GiveUp => {
                events.push(SessionEvent::GaveUp {
                    name: m.spec.name.clone(),
                    restarts: m.row.restarts,
                });
                m.row.state = match (&m.row.state, last) {
                    (_, Some(last)) => ProcState::Exited {
                        last,
                        gave_up: true,
                    },
                    (ProcState::SpawnFailed { error, .. }, None) => ProcState::SpawnFailed {
                        error: error.clone(),
                        gave_up: true,
                    },
                    (_, None) => ProcState::SpawnFailed {
                        error: "could not start".into(),
                        gave_up: true,
                    },
                };
            }
            RestartDecision::Done => {
                if let Some(last) = last {
                    m.row.state = ProcState::Exited {
                        last,
                        gave_up: false,
                    };
                }
            }
        }
    }

    fn launch(&mut self, i: usize, now: Instant, events: &mut Vec<SessionEvent>) {
        let lcm_url = self.settings.lcm_url.clone();
        let m = &mut self.procs[i];
        let attempt = match m.row.state {
            ProcState::Backoff { .. } | ProcState::SpawnFailed { .. } => m.row.restarts + 1,
            _ => 0,
        };
        // Leftovers of earlier incarnations must not share the channels.
        m.old_groups.retain(|&g| {
            child::signal_group(g, libc::SIGKILL);
            child::group_alive(g)
        });
        match child::spawn(&m.spec, &lcm_url, &m.row.log_path) {
            Ok(c) => {
                let pid = c.id();
                m.child = Some(c);
                m.row.restarts = attempt;
                m.row.state = ProcState::Running { pid, since: now };
                events.push(SessionEvent::Started {
                    name: m.spec.name.clone(),
                    pid,
                    attempt,
                });
            }
            Err(e) => {
                m.row.restarts = attempt;
                m.row.state = ProcState::SpawnFailed {
                    error: e.to_string(),
                    gave_up: false,
                };
                events.push(SessionEvent::SpawnFailed {
                    name: m.spec.name.clone(),
                    error: e.to_string(),
                });
                Self::apply_policy(m, true, None, now, events);
            }
        }
    }

    fn refresh_rows(&mut self) {
        self.rows.clear();
        self.rows.extend(self.procs.iter().map(|m| m.row.clone()));
    }

    /// Stop everything: SIGTERM to every process group, wait up to the
    /// kill timeout, SIGKILL what is left, reap. Safe to call twice.
    pub fn shutdown(&mut self) -> ShutdownReport {
        let mut report = ShutdownReport::default();
        if self.shut_down {
            return report;
        }
        self.shut_down = true;
        for m in &mut self.procs {
            if let Some(c) = &m.child {
                child::signal_group(c.id(), libc::SIGTERM);
            }
            for &g in &m.old_groups {
                child::signal_group(g, libc::SIGKILL);
            }
        }
        let deadline = Instant::now() + self.settings.kill_timeout;
        loop {
            let mut waiting = false;
            for m in &mut self.procs {
                if let Some(c) = m.child.as_mut() {
                    match c.try_wait() {
                        Ok(Some(status)) => {
                            let pid = c.id();
                            m.row.last_exit = Some(ExitInfo::from_status(status));
                            m.child = None;
                            report.terminated.push(m.spec.name.clone());
                            // The leader is gone; its group may not be.
                            if child::group_alive(pid) {
                                m.old_groups.push(pid);
                                waiting = true;
                            }
                        }
                        Ok(None) => waiting = true,
                        Err(_) => m.child = None,
                    }
                }
                m.old_groups.retain(|&g| child::group_alive(g));
                if !m.old_groups.is_empty() {
                    waiting = true;
                }
            }
            if !waiting || Instant::now() >= deadline {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        for m in &mut self.procs {
            if let Some(mut c) = m.child.take() {
                child::signal_group(c.id(), libc::SIGKILL);
                let _ = c.kill();
                if let Ok(status) = c.wait() {
                    m.row.last_exit = Some(ExitInfo::from_status(status));
                }
                report.killed.push(m.spec.name.clone());
            }
            for &g in &m.old_groups {
                child::signal_group(g, libc::SIGKILL);
            }
            m.old_groups.clear();
            m.row.state = ProcState::Stopped;
        }
        self.refresh_rows();
        report
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        self.shutdown();
    }
}
