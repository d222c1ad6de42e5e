//! Starting and stopping one child so that nothing outlives the session.
//!
//! Each child leads its own process group, so a signal to the group also
//! reaches anything it started (a shell's children, a helper it forked).
//! Each child also asks the kernel for SIGTERM when the launcher dies
//! (`PR_SET_PDEATHSIG`), which covers a launcher killed by SIGKILL. The
//! kernel sends that signal when the *thread* that forked the child exits, so
//! the session must be driven from one long-lived thread (the main thread).

use std::fs::File;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};

use super::spec::ProcessSpec;
use super::SessionError;

/// How a process ended, as a table shows it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExitInfo {
    Code(i32),
    Signal(i32),
}

impl ExitInfo {
    pub fn from_status(s: ExitStatus) -> Self {
        match (s.code(), s.signal()) {
            (Some(c), _) => ExitInfo::Code(c),
            (None, Some(sig)) => ExitInfo::Signal(sig),
            // Neither: cannot happen on Unix after wait; call it a failure.
            (None, None) => ExitInfo::Code(-1),
        }
    }

    pub fn failed(&self) -> bool {
        !matches!(self, ExitInfo::Code(0))
    }
}

impl std::fmt::Display for ExitInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExitInfo::Code(c) => write!(f, "exit {c}"),
            ExitInfo::Signal(s) => write!(f, "signal {s} ({})", signal_name(*s)),
        }
    }
}

pub fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGHUP => "SIGHUP",
        libc::SIGINT => "SIGINT",
        libc::SIGQUIT => "SIGQUIT",
        libc::SIGILL => "SIGILL",
        libc::SIGABRT => "SIGABRT",
        libc::SIGFPE => "SIGFPE",
        libc::SIGKILL => "SIGKILL",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGPIPE => "SIGPIPE",
        libc::SIGTERM => "SIGTERM",
        libc::SIGBUS => "SIGBUS",
        _ => "?",
    }
}

/// Start `spec` with stdout and stderr appended to `log_path`, in its own
/// process group, with the parent-death signal set.
pub fn spawn(spec: &ProcessSpec, lcm_url: &str, log_path: &Path) -> Result<Child, SessionError> {
    let io = |what: String| move |e| SessionError::Io { what, source: e };
    let log = File::options()
        .create(true)
        .append(true)
        .open(log_path)
        .map_err(io(format!("opening log {}", log_path.display())))?;
    let log_err = log
        .try_clone()
        .map_err(io(format!("duplicating log {}", log_path.display())))?;

    let parent = std::process::id() as libc::pid_t;
    let nice = spec.nice;
    let mut cmd = Command::new(&spec.program);
    cmd.args(&spec.args)
        .env("LCM_DEFAULT_URL", lcm_url)
        .envs(spec.env.iter().map(|(k, v)| (k, v)))
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(log_err)
        .process_group(0);
    // SAFETY: the closure runs between fork and exec and calls only
    // async-signal-safe functions (prctl, getppid, setpriority); it allocates nothing.
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(
                libc::PR_SET_PDEATHSIG,
                libc::SIGTERM as libc::c_ulong,
                0,
                0,
                0,
            ) != 0
            {
                return Err(std::io::Error::last_os_error());
            }
            // The launcher may have died between fork and prctl.
            if libc::getppid() != parent {
                return Err(std::io::Error::other("launcher exited during spawn"));
            }
            // Relative to the launcher's own niceness, as nice(1) does.
            if nice != 0 {
                let own = libc::getpriority(libc::PRIO_PROCESS, 0);
                if libc::setpriority(libc::PRIO_PROCESS, 0, own + nice) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
            }
            Ok(())
        });
    }
    cmd.spawn().map_err(|e| SessionError::Spawn {
        name: spec.name.clone(),
        program: spec.program.clone(),
        source: e,
    })
}

/// Send `sig` to the whole process group `pgid`. Returns false when no
/// process of the group is left.
pub fn signal_group(pgid: u32, sig: i32) -> bool {
    if pgid == 0 {
        return false;
    }
    // SAFETY: killpg has no memory-safety preconditions.
    unsafe { libc::killpg(pgid as libc::pid_t, sig) == 0 }
}

/// Whether any process of the group `pgid` still exists (zombies included).
pub fn group_alive(pgid: u32) -> bool {
    signal_group(pgid, 0)
}

#[cfg(test)]
mod nice_tests {
    use super::*;

    /// The kernel reports the niceness the spec asked for on the spawned process.
    #[test]
    fn a_spawned_process_runs_at_its_niceness() {
        let dir = std::env::temp_dir().join(format!("foothold-nice-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for nice in [0, 7] {
            let spec = ProcessSpec::new("sleeper", "/bin/sleep")
                .args(["5"])
                .nice(nice);
            let mut child = spawn(&spec, "udpm://239.255.76.67:7667?ttl=0", &dir.join("s.log"))
                .expect("spawn sleep");
            let own = unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) };
            let got = unsafe { libc::getpriority(libc::PRIO_PROCESS, child.id()) };
            let _ = child.kill();
            let _ = child.wait();
            assert_eq!(got, own + nice, "niceness of the child");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
