//! The session launcher against real processes: restarts by policy, and no
//! process left behind after SIGTERM (checked in /proc, not by the launcher's
//! own bookkeeping).

use std::collections::HashSet;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use foothold::session::{
    ExitInfo, ProcState, ProcessSpec, RestartPolicy, Session, SessionEvent, SessionSettings,
};

/// (pid, ppid, pgrp, state) of every process, from /proc.
fn processes() -> Vec<(u32, u32, u32, char)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc")
        .expect("/proc is readable")
        .flatten()
    {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // "pid (comm) S ppid pgrp ..."; comm may hold spaces and parens.
        let Some(close) = stat.rfind(')') else {
            continue;
        };
        let rest: Vec<&str> = stat[close + 1..].split_whitespace().collect();
        if rest.len() < 3 {
            continue;
        }
        let state = rest[0].chars().next().unwrap_or('?');
        let (Ok(ppid), Ok(pgrp)) = (rest[1].parse(), rest[2].parse()) else {
            continue;
        };
        out.push((pid, ppid, pgrp, state));
    }
    out
}

/// Live (non-zombie) processes that are in one of `groups` or are children of `parent`.
fn live_in(groups: &HashSet<u32>, parent: Option<u32>) -> Vec<(u32, u32, u32, char)> {
    processes()
        .into_iter()
        .filter(|&(_, ppid, pgrp, st)| {
            st != 'Z' && (groups.contains(&pgrp) || Some(ppid) == parent)
        })
        .collect()
}

fn alive(pid: u32) -> bool {
    processes()
        .iter()
        .any(|&(p, _, _, st)| p == pid && st != 'Z')
}

fn fast_restart(max: u32) -> RestartPolicy {
    RestartPolicy::OnFailure {
        max_restarts: max,
        backoff: Duration::from_millis(100),
        max_backoff: Duration::from_millis(400),
    }
}

fn poll_until(
    s: &mut Session,
    timeout: Duration,
    mut done: impl FnMut(&Session, &[SessionEvent]) -> bool,
) -> Vec<SessionEvent> {
    let deadline = Instant::now() + timeout;
    let mut all = Vec::new();
    while Instant::now() < deadline {
        all.extend(s.poll(Instant::now()));
        if done(s, &all) {
            return all;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("condition not reached in {timeout:?}; events so far: {all:#?}");
}

#[test]
fn killed_process_is_restarted_and_crash_loop_gives_up() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("foothold-session-lib-{}", std::process::id()));
    let specs = vec![
        ProcessSpec::new("sleeper", "/bin/sleep")
            .args(["30"])
            .restart(fast_restart(3)),
        ProcessSpec::new("crasher", "/bin/sh")
            .args(["-c", "echo crashing; exit 3"])
            .restart(fast_restart(2)),
        ProcessSpec::new("oneshot", "/bin/sh")
            .args(["-c", "exit 0"])
            .restart(fast_restart(2)),
        ProcessSpec::new("missing", "/nonexistent/program").restart(RestartPolicy::Never),
    ];
    let settings = SessionSettings::new(&dir, "udpm://239.255.76.67:17800?ttl=0")
        .kill_timeout(Duration::from_secs(2));
    let (mut s, started) = Session::start(specs, settings, Instant::now()).unwrap();
    assert!(started
        .iter()
        .any(|e| matches!(e, SessionEvent::SpawnFailed { name, .. } if name == "missing")));
    let first_pid = s.rows()[0].pid().expect("sleeper runs");
    assert!(alive(first_pid));

    // SIGKILL the sleeper from outside, as a crash would.
    unsafe { libc::kill(first_pid as i32, libc::SIGKILL) };
    let events = poll_until(&mut s, Duration::from_secs(5), |s, _| {
        s.rows()[0].restarts == 1 && s.rows()[0].pid().is_some()
    });
    assert!(events.contains(&SessionEvent::Exited {
        name: "sleeper".into(),
        pid: first_pid,
        exit: ExitInfo::Signal(libc::SIGKILL),
    }));
    assert!(events.iter().any(|e| matches!(e,
        SessionEvent::RestartScheduled { name, attempt: 1, .. } if name == "sleeper")));
    let second_pid = s.rows()[0].pid().unwrap();
    assert_ne!(first_pid, second_pid);
    assert!(alive(second_pid), "the restarted sleeper runs");
    assert!(!alive(first_pid));

    // The crasher exits 3 every time: two restarts, then the policy gives up.
    poll_until(&mut s, Duration::from_secs(5), |s, _| {
        matches!(s.rows()[1].state, ProcState::Exited { gave_up: true, .. })
    });
    assert_eq!(s.rows()[1].restarts, 2);
    assert_eq!(s.rows()[1].last_exit, Some(ExitInfo::Code(3)));
    let log = std::fs::read_to_string(dir.join("crasher.log")).unwrap();
    assert_eq!(
        log.matches("crashing").count(),
        3,
        "each run appends to the log"
    );
    // A clean exit is not a failure: no restart.
    assert_eq!(s.rows()[2].restarts, 0);
    assert!(matches!(
        s.rows()[2].state,
        ProcState::Exited {
            gave_up: false,
            last: ExitInfo::Code(0)
        }
    ));
    assert!(matches!(
        s.rows()[3].state,
        ProcState::SpawnFailed { gave_up: true, .. }
    ));

    let report = s.shutdown();
    assert_eq!(report.terminated, vec!["sleeper".to_string()]);
    assert!(report.killed.is_empty());
    assert!(!alive(second_pid));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The launcher under test; stopped (SIGTERM, then SIGKILL) if a test
/// fails before it does so itself, so a failing test leaves nothing behind.
struct Launcher(std::process::Child);

impl std::ops::Deref for Launcher {
    type Target = std::process::Child;
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

impl std::ops::DerefMut for Launcher {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.0
    }
}

impl Drop for Launcher {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            unsafe { libc::kill(self.0.id() as i32, libc::SIGTERM) };
            let deadline = Instant::now() + Duration::from_secs(5);
            while let Ok(None) = self.0.try_wait() {
                if Instant::now() > deadline {
                    let _ = self.0.kill();
                    let _ = self.0.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    }
}

/// Start `foothold run` with a session file; returns the launcher and a channel of its stdout lines.
fn launch(
    toml: &str,
    tag: &str,
    kill_timeout: &str,
) -> (Launcher, mpsc::Receiver<String>, std::path::PathBuf) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("foothold-session-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("session.toml");
    std::fs::write(&file, toml).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_foothold"))
        .args([
            "--lcm-url",
            "udpm://239.255.76.67:17801?ttl=0",
            "run",
            "--no-tui",
        ])
        .arg("--session")
        .arg(&file)
        .arg("--run-dir")
        .arg(dir.join("run"))
        .args([
            "--status-period",
            "0.5",
            "--kill-timeout",
            kill_timeout,
            "--no-log",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("the foothold binary starts");
    let out = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (Launcher(child), rx, dir)
}

/// Wait for a line containing `pat`, counting lines already seen.
fn wait_line(rx: &mpsc::Receiver<String>, pat: &str, timeout: Duration, seen: &mut Vec<String>) {
    if seen.iter().any(|l| l.contains(pat)) {
        return;
    }
    let deadline = Instant::now() + timeout;
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        match rx.recv_timeout(left) {
            Ok(l) => {
                let hit = l.contains(pat);
                seen.push(l);
                if hit {
                    return;
                }
            }
            Err(_) => break,
        }
    }
    panic!(
        "no line with {pat:?} in {timeout:?}; output:\n{}",
        seen.join("\n")
    );
}

fn wait_exit(child: &mut std::process::Child, timeout: Duration) -> std::process::ExitStatus {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("launcher did not exit within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn sigterm_to_launcher_leaves_no_process_behind() {
    // "forker" leaves a grandchild in its group; "stubborn" ignores SIGTERM
    // (and so does its exec'd sleep), so it needs the SIGKILL escalation.
    let toml = r#"
        [[process]]
        name = "plain"
        command = "sleep"
        args = ["300"]
        backoff_s = 0.1
        [[process]]
        name = "forker"
        command = "sh"
        args = ["-c", "sleep 300 & sleep 300"]
        backoff_s = 0.1
        [[process]]
        name = "stubborn"
        command = "sh"
        args = ["-c", "trap '' TERM; sleep 300"]
        restart = "never"
    "#;
    let (mut launcher, rx, dir) = launch(toml, "term", "1.0");
    let lpid = launcher.id();
    let mut seen = Vec::new();
    for name in ["plain", "forker", "stubborn"] {
        wait_line(
            &rx,
            &format!("{name} started"),
            Duration::from_secs(10),
            &mut seen,
        );
    }
    // Wait until the forker's grandchild exists, then collect the groups.
    let deadline = Instant::now() + Duration::from_secs(5);
    let (groups, kids) = loop {
        let kids: Vec<_> = processes()
            .into_iter()
            .filter(|&(_, ppid, _, _)| ppid == lpid)
            .collect();
        let groups: HashSet<u32> = kids.iter().map(|&(_, _, g, _)| g).collect();
        let members = live_in(&groups, None).len();
        if kids.len() == 3 && members >= 4 {
            break (groups, kids);
        }
        assert!(Instant::now() < deadline, "children: {kids:?}");
        std::thread::sleep(Duration::from_millis(20));
    };
    for &(pid, _, pgrp, _) in &kids {
        assert_eq!(pid, pgrp, "each child leads its own process group");
    }

    // Kill "plain" in the middle of the session: reported, then restarted.
    let plain_pid: u32 = seen
        .iter()
        .find_map(|l| {
            l.split("plain started (pid ")
                .nth(1)
                .and_then(|r| r.split(')').next())
                .and_then(|p| p.parse().ok())
        })
        .expect("the start line names the pid");
    unsafe { libc::kill(plain_pid as i32, libc::SIGKILL) };
    wait_line(&rx, "ended: signal 9", Duration::from_secs(5), &mut seen);
    wait_line(&rx, "plain restarted", Duration::from_secs(5), &mut seen);
    let mut groups = groups;
    for (pid, ppid, pgrp, _) in processes() {
        if ppid == lpid {
            groups.insert(pgrp);
            assert!(pid != plain_pid);
        }
    }

    unsafe { libc::kill(lpid as i32, libc::SIGTERM) };
    let status = wait_exit(&mut launcher, Duration::from_secs(10));
    assert!(status.success(), "launcher exit status {status:?}");
    let left = live_in(&groups, Some(lpid));
    assert!(left.is_empty(), "left behind: {left:?}");
    for _ in 0..50 {
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(l) => seen.push(l),
            Err(_) => break,
        }
    }
    let text = seen.join("\n");
    assert!(text.contains("shutting down (signal)"), "{text}");
    assert!(
        text.contains("SIGKILLed after the timeout: stubborn"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigkill_to_launcher_still_stops_its_children() {
    // PR_SET_PDEATHSIG: even a launcher that cannot clean up takes its
    // direct children with it.
    let toml = r#"
        [[process]]
        name = "a"
        command = "sleep"
        args = ["300"]
        [[process]]
        name = "b"
        command = "sleep"
        args = ["300"]
    "#;
    let (mut launcher, rx, dir) = launch(toml, "kill", "1.0");
    let lpid = launcher.id();
    let mut seen = Vec::new();
    wait_line(&rx, "a started", Duration::from_secs(10), &mut seen);
    wait_line(&rx, "b started", Duration::from_secs(10), &mut seen);
    let kids: Vec<u32> = processes()
        .into_iter()
        .filter(|&(_, ppid, _, _)| ppid == lpid)
        .map(|(p, ..)| p)
        .collect();
    assert_eq!(kids.len(), 2, "{kids:?}");
    launcher.kill().unwrap();
    launcher.wait().unwrap();
    let deadline = Instant::now() + Duration::from_secs(5);
    while kids.iter().any(|&k| alive(k)) {
        assert!(
            Instant::now() < deadline,
            "children outlived a SIGKILLed launcher"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A session entry for a stand-in named `name` that fails (exit code 3) `after` s into
/// each run, with one restart.
fn crash_looping(name: &str, after: f64) -> String {
    let exe = env!("CARGO_BIN_EXE_foothold");
    format!(
        r#"
        [[process]]
        name = "{name}"
        command = "{exe}"
        args = ["stand-in", "{name}", "--exit-after", "{after}", "--exit-code", "3"]
        max_restarts = 1
        backoff_s = 0.1"#
    )
}

#[test]
fn health_and_rate_come_from_process_status() {
    let exe = env!("CARGO_BIN_EXE_foothold");
    let toml = format!(
        r#"
        [[process]]
        name = "alpha"
        command = "{exe}"
        args = ["stand-in", "alpha"]
        [[process]]
        name = "beta"
        command = "{exe}"
        args = ["stand-in", "beta", "--health", "1"]
        [[process]]
        name = "silent"
        command = "sleep"
        args = ["300"]
        {flaky}
    "#,
        flaky = crash_looping("flaky", 0.5)
    );
    // The launcher gives its children its --lcm-url through LCM_DEFAULT_URL.
    let (mut launcher, rx, dir) = launch(&toml, "health", "1.0");
    let mut seen = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(15);
    let (mut alpha_ok, mut beta_warn, mut silent_none) = (false, false, false);
    while !(alpha_ok && beta_warn && silent_none) {
        assert!(
            Instant::now() < deadline,
            "no health lines:\n{}",
            seen.join("\n")
        );
        let Ok(l) = rx.recv_timeout(Duration::from_millis(500)) else {
            continue;
        };
        let rate = |l: &str| -> Option<f64> {
            l.split("rate")
                .nth(1)?
                .split_whitespace()
                .next()?
                .parse()
                .ok()
        };
        // The first heartbeat has no rate yet (0); the next ones measure it.
        if l.contains("] alpha") && l.contains("health ok") && rate(&l).is_some_and(|r| r > 0.0) {
            let r = rate(&l).unwrap();
            assert!((r - 100.0).abs() < 10.0, "alpha's loop runs at 100 Hz: {l}");
            alpha_ok = true;
        }
        beta_warn |= l.contains("] beta") && l.contains("health warn");
        silent_none |= l.contains("] silent") && l.contains("health no status");
        seen.push(l);
    }
    wait_line(&rx, "flaky (pid", Duration::from_secs(5), &mut seen);
    wait_line(&rx, "flaky restarted", Duration::from_secs(5), &mut seen);
    wait_line(
        &rx,
        "flaky: failed, not restarting (after 1 restarts)",
        Duration::from_secs(5),
        &mut seen,
    );
    unsafe { libc::kill(launcher.id() as i32, libc::SIGTERM) };
    assert!(wait_exit(&mut launcher, Duration::from_secs(10)).success());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_controller_out_of_restarts_ends_the_session() {
    // The sim would wait for commands forever; the launcher must end by itself.
    let toml = format!(
        r#"
        [[process]]
        name = "sim"
        command = "sleep"
        args = ["300"]
        {controller}
    "#,
        controller = crash_looping("controller", 0.3)
    );
    let (mut launcher, rx, dir) = launch(&toml, "gave-up", "1.0");
    let mut seen = Vec::new();
    wait_line(
        &rx,
        "controller: failed, not restarting (after 1 restarts)",
        Duration::from_secs(10),
        &mut seen,
    );
    wait_line(
        &rx,
        "shutting down (a process that holds the robot failed for good)",
        Duration::from_secs(5),
        &mut seen,
    );
    assert!(wait_exit(&mut launcher, Duration::from_secs(10)).success());
    let _ = std::fs::remove_dir_all(&dir);
}
