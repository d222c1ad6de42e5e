//! `foothold run`: start the session, watch it, stop it cleanly.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

use lcm::{Delivery, Lcm, Received};
use lcmtypes::foothold::process_status_t;

use crate::cli::RunArgs;
use crate::operator::OperatorBus;
use crate::session::{
    ui, Heartbeat, ProcState, ProcessSpec, ProgramSearch, RestartPolicy, RunMonitor, Session,
    SessionFile, SessionSettings,
};
use crate::util::utc_stamp;
use crate::walk::{WalkAction, WalkPhase, WalkSettings, WalkTask};

/// What the launcher hears on LCM: every process's heartbeat.
struct LauncherBus {
    lcm: Lcm,
    status: crossbeam_channel::Receiver<Received<process_status_t>>,
    _sub: lcm::Subscription,
}

impl LauncherBus {
    fn open(url: &str) -> Result<Self> {
        let mut lcm = crate::bus::open(url)?;
        let (sub, status) = lcm
            .subscribe_channel::<process_status_t>(
                crate::stand_in::PROCESS_STATUS,
                Delivery::Queue(256),
            )
            .context("subscribing to PROCESS_STATUS")?;
        Ok(LauncherBus {
            lcm,
            status,
            _sub: sub,
        })
    }

    /// Wait up to `budget` for traffic and pass heartbeats to the monitor.
    fn pump(&mut self, budget: Duration, monitor: &mut RunMonitor) -> Result<()> {
        crate::bus::pump_lcm(&mut self.lcm, budget)?;
        let now = Instant::now();
        while let Ok(r) = self.status.try_recv() {
            let m = r.msg;
            monitor.heartbeat(
                Heartbeat {
                    name: m.name,
                    pid: m.pid,
                    health: m.health,
                    message: m.message,
                    rate_hz: m.rate_hz,
                    ticks: m.ticks,
                    decode_errors: m.decode_errors,
                },
                now,
            );
        }
        Ok(())
    }
}

/// The robot processes in start order, each restarted on failure.
pub const DEFAULT_PROCESSES: [&str; 4] = ["sim", "estimator", "controller", "planner"];

/// The embedded scenario `run` uses when none is named.
pub const DEFAULT_SCENARIO: &str = "flat";

/// The processes between the sim and the robot's joints: one of them failing for good
/// ends the session, as the sim ending does.
pub const HOLDS_THE_ROBOT: [&str; 2] = ["estimator", "controller"];

/// What the session logger records: everything but the raw 1 kHz sensor and
/// command streams (GLib regex, anchored by liblcm).
pub const LOG_CHANNELS: &str = "(?!ATLAS_STATE$|ATLAS_COMMAND$).*";

/// Niceness of the sim, estimator and controller in lockstep. They step as fast as the
/// machine lets them, and at equal priority they left the planner a fraction of a core:
/// a `random-lines` plan that takes 0.5 to 2 s on an idle core took 12 s and more (out of
/// its budget) beside another session on two cores. Sim time does not care how fast the
/// lockstep loop runs; in real time (`--realtime`) they keep the default priority.
pub const LOCKSTEP_NICE: i32 = 10;

/// The default process list: the four robot processes, found next to this
/// executable or on $PATH.
pub fn default_specs(
    search: &ProgramSearch,
    args: &RunArgs,
    scenario: &str,
) -> Result<Vec<ProcessSpec>> {
    let mut specs = Vec::new();
    for name in DEFAULT_PROCESSES {
        let program = search.find(name).with_context(|| {
            format!("the {name} binary is needed; build it with `cargo build --release -p {name}` or pass --bin-dir")
        })?;
        let mut spec = ProcessSpec::new(name, program).restart(RestartPolicy::on_failure_default());
        if !args.realtime && name != "planner" {
            spec = spec.nice(LOCKSTEP_NICE);
        }
        if name == "sim" {
            spec = spec.args(["--scenario", scenario]);
            if args.realtime {
                spec = spec.args(["--realtime"]);
            }
        }
        specs.push(spec);
    }
    Ok(specs)
}

/// The session logger: this executable's `log record` as one more process.
pub fn logger_spec(log: &std::path::Path) -> Result<ProcessSpec> {
    let exe = std::env::current_exe().context("finding this executable for the logger")?;
    Ok(ProcessSpec::new("logger", exe)
        .args([
            "log".to_string(),
            "record".into(),
            log.display().to_string(),
        ])
        .args(["--channels", LOG_CHANNELS, "--heartbeat", "logger"])
        .restart(RestartPolicy::on_failure_default()))
}

enum Frontend {
    Tui(ratatui::DefaultTerminal),
    Plain { next: Instant, period: Duration },
}

impl Frontend {
    fn restore(&mut self) {
        if let Frontend::Tui(_) = self {
            ratatui::restore();
        }
    }
}

pub fn run(lcm_url: &str, args: RunArgs) -> Result<()> {
    let search = ProgramSearch::from_env(args.bin_dir.as_deref());
    let scenario_name = args
        .scenario
        .clone()
        .unwrap_or_else(|| DEFAULT_SCENARIO.into());
    let scenario = match scenario::load(&scenario_name) {
        Ok(s) => Some(s),
        // A session file may run something other than the robot.
        Err(e) if args.session.is_some() => {
            eprintln!("note: scenario {scenario_name:?} not loaded ({e}); no walking task");
            None
        }
        Err(e) => return Err(e).with_context(|| format!("loading scenario {scenario_name:?}")),
    };
    let run_dir = args
        .run_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(utc_stamp(std::time::SystemTime::now())));
    let log_path = run_dir.join("session.lcmlog");
    let mut specs = match &args.session {
        Some(path) => SessionFile::load(path)
            .and_then(|f| f.into_specs(&search))
            .with_context(|| format!("session file {}", path.display()))?,
        None => default_specs(&search, &args, &scenario_name)?,
    };
    let record_log = !args.no_log;
    if record_log {
        specs.push(logger_spec(&log_path)?);
    }
    let mut walk = match (&scenario, args.no_walk) {
        (Some(sc), false) => sc
            .goal
            .map(|g| WalkTask::new(WalkSettings::new([g.x, g.y, g.yaw], sc.time_limit))),
        _ => None,
    };
    let kill_timeout = Duration::try_from_secs_f64(args.kill_timeout)
        .context("--kill-timeout must be a non-negative number of seconds")?;
    let duration = args
        .duration
        .map(Duration::try_from_secs_f64)
        .transpose()
        .context("--duration must be a non-negative number of seconds")?;
    let period = Duration::try_from_secs_f64(args.status_period.max(0.05))
        .context("--status-period must be a positive number of seconds")?;

    // Signals set a flag; the loop below notices within one tick.
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [
        signal_hook::consts::SIGINT,
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGHUP,
    ] {
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .with_context(|| format!("installing the handler for signal {sig}"))?;
    }

    let settings = SessionSettings::new(&run_dir, lcm_url).kill_timeout(kill_timeout);
    let t0 = Instant::now();
    let (mut session, events) = Session::start(specs, settings, t0)?;
    let mut events_log = std::fs::File::create(run_dir.join("session.log"))
        .with_context(|| format!("creating {}", run_dir.join("session.log").display()))?;
    let mut monitor = RunMonitor::new(format!("foothold run {}", run_dir.display()), t0);
    monitor.set_rows(session.rows());
    let mut record = |monitor: &mut RunMonitor, now: Instant, text: String, tui: bool| {
        let t = now.saturating_duration_since(t0).as_secs_f64();
        let _ = writeln!(events_log, "[{t:7.1}s] {text}");
        if !tui {
            say(&format!("[{t:7.1}s] {text}"));
        }
        monitor.event(now, text);
    };

    let mut bus = match LauncherBus::open(lcm_url) {
        Ok(b) => Some(b),
        Err(e) => {
            record(
                &mut monitor,
                t0,
                format!("no LCM, so no health column: {e:#}"),
                false,
            );
            None
        }
    };

    let mut operator = match walk {
        Some(_) => match OperatorBus::open(lcm_url) {
            Ok(b) => Some(b),
            Err(e) => {
                record(&mut monitor, t0, format!("no walking task: {e:#}"), false);
                walk = None;
                None
            }
        },
        None => None,
    };
    let mut walk_ended: Option<Instant> = None;

    let use_tui = !args.no_tui && std::io::stdout().is_terminal();
    let mut front = if use_tui {
        Frontend::Tui(ratatui::try_init().context("starting the terminal UI (try --no-tui)")?)
    } else {
        Frontend::Plain { next: t0, period }
    };
    record(
        &mut monitor,
        t0,
        format!("session in {} on {lcm_url}", run_dir.display()),
        use_tui,
    );
    for e in &events {
        record(&mut monitor, t0, e.to_string(), use_tui);
    }

    let result = (|| -> Result<&'static str> {
        loop {
            let now = Instant::now();
            if stop.load(Ordering::Relaxed) {
                return Ok("signal");
            }
            if duration.is_some_and(|d| now.duration_since(t0) >= d) {
                return Ok("duration reached");
            }
            for e in session.poll(now) {
                record(&mut monitor, now, e.to_string(), use_tui);
            }
            monitor.set_rows(session.rows());
            if session.all_ended() {
                return Ok("every process ended");
            }
            // The sim ends a run (its time limit, or a crash it does not
            // come back from): nothing is left to watch.
            if session.rows().iter().any(|r| {
                r.name == "sim"
                    && matches!(
                        r.state,
                        ProcState::Exited { .. } | ProcState::SpawnFailed { gave_up: true, .. }
                    )
            }) {
                return Ok("the sim ended");
            }
            // The estimator or the controller out of restarts leaves the sim waiting for
            // commands that never come, the robot held by nothing.
            if session.rows().iter().any(|r| {
                HOLDS_THE_ROBOT.contains(&r.name.as_str())
                    && matches!(
                        r.state,
                        ProcState::Exited { gave_up: true, .. }
                            | ProcState::SpawnFailed { gave_up: true, .. }
                    )
            }) {
                return Ok("a process that holds the robot failed for good");
            }
            match &mut bus {
                Some(b) => b.pump(Duration::from_millis(50), &mut monitor)?,
                None => std::thread::sleep(Duration::from_millis(50)),
            }
            if let (Some(w), Some(op)) = (walk.as_mut(), operator.as_mut()) {
                let responses = op.pump(Duration::ZERO)?;
                let before = w.phase.clone();
                for a in w.step(
                    now,
                    op.last_status.as_ref(),
                    op.last_truth.as_ref(),
                    &responses,
                ) {
                    match a {
                        WalkAction::RequestPlan(req) => {
                            op.lcm
                                .publish(crate::operator::FOOTSTEP_PLAN_REQUEST, &*req)?;
                            record(
                                &mut monitor,
                                now,
                                format!("requested a plan (request {})", req.request_id),
                                use_tui,
                            );
                        }
                        WalkAction::Commit(plan) => {
                            op.lcm
                                .publish(crate::operator::COMMITTED_FOOTSTEP_PLAN, &*plan)?;
                            let _ = crate::operator::save_plan(&plan, &run_dir.join("plan.json"));
                            let _ = crate::plot::plan_png(
                                &plan,
                                op.last_terrain.as_ref(),
                                &run_dir.join("plan.png"),
                            );
                            record(
                                &mut monitor,
                                now,
                                format!(
                                    "committed plan {} ({} steps)",
                                    plan.plan_id,
                                    plan.steps.len()
                                ),
                                use_tui,
                            );
                        }
                    }
                }
                if w.phase != before {
                    if let WalkPhase::Done(r) | WalkPhase::Failed(r) = &w.phase {
                        record(&mut monitor, now, format!("walk ended: {r}"), use_tui);
                        walk_ended = Some(now);
                    }
                }
                monitor.progress = w.progress(op.last_status.as_ref(), op.last_truth.as_ref());
            }
            // Keep logging a moment after the walk ends, then stop.
            if walk_ended.is_some_and(|t| now.duration_since(t) > Duration::from_secs(2)) {
                return Ok("walk ended");
            }
            match &mut front {
                Frontend::Tui(term) => {
                    term.draw(|f| ui::draw(f, &monitor, now))
                        .context("drawing the terminal UI")?;
                    if poll_keys(Duration::ZERO)? {
                        return Ok("quit key");
                    }
                }
                Frontend::Plain { next, period } => {
                    if now >= *next {
                        for line in ui::plain_table(&monitor, now) {
                            say(&line);
                        }
                        *next = now + *period;
                    }
                }
            }
        }
    })();
    front.restore();

    let why = match &result {
        Ok(w) => (*w).to_string(),
        Err(e) => format!("error: {e:#}"),
    };
    let now = Instant::now();
    record(&mut monitor, now, format!("shutting down ({why})"), false);
    let report = session.shutdown();
    record(
        &mut monitor,
        Instant::now(),
        format!(
            "stopped: {} ended on SIGTERM, {} killed",
            report.terminated.len(),
            report.killed.len()
        ),
        false,
    );
    if !report.killed.is_empty() {
        record(
            &mut monitor,
            Instant::now(),
            format!("SIGKILLed after the timeout: {}", report.killed.join(", ")),
            false,
        );
    }
    if record_log && log_path.exists() {
        finish_run(&run_dir, &log_path, &scenario_name, scenario.as_ref());
    }
    say(&format!("run directory: {}", run_dir.display()));
    result.map(|_| ())
}

/// After the session: the summary (JSON and text) and the figures, from the
/// session's log. Problems are reported, not fatal: the log is still there.
fn finish_run(
    run_dir: &std::path::Path,
    log: &std::path::Path,
    name: &str,
    sc: Option<&scenario::Scenario>,
) {
    let goal = sc.and_then(|s| s.goal).map(|g| [g.x, g.y, g.yaw]);
    match crate::summary::summarize_log(log, name, goal) {
        Ok(s) => {
            let text = crate::summary::text(&s);
            let _ = std::fs::write(run_dir.join("summary.txt"), &text);
            if let Ok(j) = serde_json::to_string_pretty(&s) {
                let _ = std::fs::write(run_dir.join("summary.json"), j);
            }
            for l in text.lines() {
                say(l);
            }
        }
        Err(e) => say(&format!("no summary: {e:#}")),
    }
    match crate::plot::plot_log(log, run_dir, 10) {
        Ok(files) => {
            for f in files {
                say(&format!("figure: {}", f.display()));
            }
        }
        Err(e) => say(&format!("no figures: {e:#}")),
    }
}

/// A line on stdout; a closed stdout (a pipe whose reader went away) must
/// not stop the launcher, which still has processes to shut down.
fn say(line: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{line}");
    let _ = out.flush();
}

/// True when the operator asked to quit (q, Esc or Ctrl-C in raw mode).
fn poll_keys(timeout: Duration) -> Result<bool> {
    use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
    if !event::poll(timeout).context("reading the terminal")? {
        return Ok(false);
    }
    if let Event::Key(k) = event::read().context("reading the terminal")? {
        if k.kind == KeyEventKind::Press {
            return Ok(matches!(k.code, KeyCode::Char('q') | KeyCode::Esc)
                || (k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL)));
        }
    }
    Ok(false)
}
