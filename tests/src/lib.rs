//! Multi-process test harness.
//!
//! Tests start the real process binaries (sim, estimator, controller, planner, foothold)
//! as child processes on an LCM URL of their own, so parallel tests never cross-talk and
//! no traffic leaves the host (ttl=0, group routed to `lo`). Children are killed when
//! their guard drops, including when a test panics.

pub mod session;
pub mod success_rate;

use anyhow::{bail, Context, Result};
use std::net::UdpSocket;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// LCM's default multicast group; tests vary only the port.
pub const LCM_GROUP: &str = "239.255.76.67";

/// A fresh LCM URL on a port no other socket holds right now, with ttl=0.
pub fn private_lcm_url() -> Result<String> {
    // The kernel hands out an unused ephemeral port; multicast sockets of other tests
    // hold their own ports, so this one is ours.
    let probe = UdpSocket::bind("0.0.0.0:0").context("binding a probe UDP socket")?;
    let port = probe.local_addr()?.port();
    Ok(format!("udpm://{LCM_GROUP}:{port}?ttl=0"))
}

/// The workspace root (the parent of this crate).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests crate sits in the workspace")
        .to_path_buf()
}

/// Path of a workspace binary built in the same profile as the running test.
pub fn bin_path(name: &str) -> Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the test executable")?;
    // target/<profile>/deps/<test> -> target/<profile>/<name>
    let profile_dir = exe
        .parent()
        .and_then(|deps| deps.parent())
        .context("test executable has no target/<profile> parent")?;
    let path = profile_dir.join(name);
    if !path.exists() {
        bail!(
            "binary `{name}` not found at {}; build it first with \
             `cargo build --release --workspace --bins` (or run `cargo test --workspace --release`)",
            path.display()
        );
    }
    Ok(path)
}

/// A child process killed (SIGTERM, then SIGKILL) when dropped.
pub struct ProcessGuard {
    name: String,
    child: Option<Child>,
}

impl ProcessGuard {
    /// Spawn a workspace binary with `args` on the given LCM URL.
    pub fn spawn(name: &str, args: &[&str], lcm_url: &str) -> Result<Self> {
        Self::spawn_program(name, &bin_path(name)?, args, lcm_url)
    }

    /// Spawn the program at `path` (a system tool, say) with `args` on the LCM URL.
    pub fn spawn_program(
        name: &str,
        path: &std::path::Path,
        args: &[&str],
        lcm_url: &str,
    ) -> Result<Self> {
        let child = Command::new(path)
            .args(args)
            .env("LCM_DEFAULT_URL", lcm_url)
            .stdin(Stdio::null())
            .spawn()
            .with_context(|| format!("spawning {}", path.display()))?;
        Ok(Self {
            name: name.to_string(),
            child: Some(child),
        })
    }

    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(|c| c.id())
    }

    /// Whether the child has exited (and with what status), without blocking.
    pub fn try_status(&mut self) -> Result<Option<std::process::ExitStatus>> {
        match self.child.as_mut() {
            Some(c) => Ok(c.try_wait()?),
            None => bail!("{} was already stopped", self.name),
        }
    }

    /// Stop the child: SIGTERM, then SIGKILL after `grace`.
    pub fn stop(&mut self, grace: Duration) -> Option<std::process::ExitStatus> {
        let mut child = self.child.take()?;
        if let Ok(Some(status)) = child.try_wait() {
            return Some(status);
        }
        // SAFETY: kill(2) on our own child's pid has no memory-safety preconditions.
        unsafe {
            libc::kill(child.id() as i32, libc::SIGTERM);
        }
        let deadline = Instant::now() + grace;
        while Instant::now() < deadline {
            if let Ok(Some(status)) = child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = child.kill();
        child.wait().ok()
    }
}

impl Drop for ProcessGuard {
    fn drop(&mut self) {
        self.stop(Duration::from_secs(2));
    }
}
