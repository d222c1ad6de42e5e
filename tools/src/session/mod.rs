//! The session launcher (`foothold run`), after DRC's procman: a process
//! table with restart policies, one log file per process, a live monitor,
//! and a shutdown that leaves no process behind.

mod child;
mod monitor;
mod spec;
mod supervisor;
pub mod ui;

use std::path::PathBuf;

pub use child::{group_alive, signal_name, ExitInfo};
pub use monitor::{Health, Heartbeat, RunMonitor};
pub use spec::{
    check_names, ProcessEntry, ProcessSpec, ProgramSearch, RestartDecision, RestartPolicy,
    SessionFile,
};
pub use supervisor::{
    ProcState, ProcessRow, Session, SessionEvent, SessionSettings, ShutdownReport,
};

#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    #[error("session file: {0}")]
    SessionFile(String),
    #[error("program {name:?} not found (looked in: {})", searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    ProgramNotFound {
        name: String,
        searched: Vec<PathBuf>,
    },
    #[error("starting {name} ({}): {source}", program.display())]
    Spawn {
        name: String,
        program: PathBuf,
        #[source]
        source: std::io::Error,
    },
}
