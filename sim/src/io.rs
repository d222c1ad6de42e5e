//! Every channel the sim reads and writes, and its two run loops.
//!
//! | channel | type | direction | rate |
//! |---|---|---|---|
//! | ATLAS_STATE | foothold.atlas_state_t | out | every tick (1 kHz of sim time) |
//! | SIM_TRUTH | foothold.sim_truth_t | out | every `truth_every` ticks |
//! | TERRAIN_MAP | foothold.terrain_map_t | out | every `terrain_map_period` of sim time and at least 1 Hz wall, on change |
//! | PROCESS_STATUS | foothold.process_status_t | out | 1 Hz wall |
//! | ATLAS_COMMAND | bot_core.atlas_command_t | in | one per tick, `utime` = the answered state's |
//! | SIM_COMMAND | foothold.sim_command_t | in | on demand |
//!
//! **Lockstep** (default): the state of tick k is published, and tick k is
//! stepped only with the ATLAS_COMMAND whose `utime` equals that state's
//! `utime`; other commands are stale and dropped. So a run depends on
//! nothing but its inputs. *Startup rule*: until the first matching command
//! arrives, the tick-0 state is republished every 100 ms (wall), so a
//! controller may start after the sim; `startup_timeout` bounds that wait
//! (none by default). After the first command, a tick that waits longer
//! than `command_timeout` (5 s) ends the run with an error; while waiting the
//! state is republished every 100 ms in case a datagram was lost.
//!
//! **Real time**: the same startup rule, then ticks are paced by the wall
//! clock. A command that has not arrived by the tick's deadline is a miss
//! (counted, reported in SIM_TRUTH and PROCESS_STATUS): the last command is
//! held for up to `hold_ticks`, then the joints go to safe damping.

use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use lcm::{Delivery, Lcm, Received};
use lcmtypes::bot_core::atlas_command_t;
use lcmtypes::foothold::{process_status_t, sim_command_t};

use crate::step::{Actuation, Sim};

pub const ATLAS_STATE: &str = "ATLAS_STATE";
pub const SIM_TRUTH: &str = "SIM_TRUTH";
pub const TERRAIN_MAP: &str = "TERRAIN_MAP";
pub const PROCESS_STATUS: &str = "PROCESS_STATUS";
pub const ATLAS_COMMAND: &str = "ATLAS_COMMAND";
pub const SIM_COMMAND: &str = "SIM_COMMAND";

const REPUBLISH_PERIOD: Duration = Duration::from_millis(100);
const STATUS_PERIOD: Duration = Duration::from_secs(1);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Lockstep,
    RealTime,
}

/// How the process runs; see the module docs for the rules.
#[derive(Clone, Debug)]
pub struct IoSettings {
    pub url: Option<String>,
    pub mode: Mode,
    /// Stop after this much sim time [s]; `None`: the scenario's time limit.
    pub max_time: Option<f64>,
    pub startup_timeout: Option<Duration>,
    pub command_timeout: Duration,
    /// Real time: ticks a missing command is held before safe damping.
    pub hold_ticks: u32,
    pub truth_every: u32,
    /// Busy-poll this long for a command before blocking (0: always block).
    pub spin: Duration,
}

impl Default for IoSettings {
    fn default() -> Self {
        IoSettings {
            url: None,
            mode: Mode::Lockstep,
            max_time: None,
            startup_timeout: None,
            command_timeout: Duration::from_secs(5),
            hold_ticks: 20,
            truth_every: 1,
            spin: Duration::ZERO,
        }
    }
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct RunStats {
    pub ticks: u64,
    /// Wall time from the first command to the end [s].
    pub wall_seconds: f64,
    /// CPU time of this process over the same span [s] (the machine may be shared).
    pub cpu_seconds: f64,
    pub sim_seconds: f64,
    pub misses: i64,
    pub invalid_commands: u64,
    pub stale_commands: u64,
}

impl RunStats {
    pub fn real_time_factor(&self) -> f64 {
        self.sim_seconds / self.wall_seconds.max(1e-9)
    }
}

struct Io {
    lcm: Lcm,
    commands: crossbeam_channel::Receiver<Received<atlas_command_t>>,
    sim_commands: crossbeam_channel::Receiver<Received<sim_command_t>>,
    subscriptions: Vec<lcm::Subscription>,
    settings: IoSettings,
    stats: RunStats,
    last_status: Instant,
    status_ticks: u64,
    last_map_tick: u64,
    last_map_version: i64,
    last_map_wall: Instant,
    status: process_status_t,
}

impl Io {
    fn new(settings: IoSettings) -> Result<Io> {
        let mut lcm = Lcm::new(settings.url.as_deref()).context("opening LCM")?;
        let (s1, commands) =
            lcm.subscribe_channel::<atlas_command_t>(ATLAS_COMMAND, Delivery::Queue(256))?;
        let (s2, sim_commands) =
            lcm.subscribe_channel::<sim_command_t>(SIM_COMMAND, Delivery::Queue(64))?;
        let now = Instant::now();
        // The first status goes out at once.
        let last_status = now.checked_sub(STATUS_PERIOD).unwrap_or(now);
        Ok(Io {
            lcm,
            commands,
            sim_commands,
            subscriptions: vec![s1, s2],
            settings,
            stats: RunStats::default(),
            last_status,
            status_ticks: 0,
            last_map_tick: 0,
            last_map_version: -1,
            last_map_wall: now,
            status: process_status_t {
                name: "sim".into(),
                pid: std::process::id() as i32,
                ..Default::default()
            },
        })
    }

    fn publish_tick(&mut self, sim: &Sim) -> Result<()> {
        self.lcm.publish(ATLAS_STATE, &sim.state)?;
        if sim
            .tick()
            .is_multiple_of(self.settings.truth_every.max(1) as u64)
        {
            self.lcm.publish(SIM_TRUTH, &sim.truth)?;
        }
        // Also once a wall second: a sim running slower than real time would otherwise
        // leave a planner that missed the first map without one when the plan is asked.
        let period = (sim.scenario_map_period_ticks()).max(1);
        if sim.terrain_version() != self.last_map_version
            || sim.tick() >= self.last_map_tick + period
            || self.last_map_wall.elapsed() >= STATUS_PERIOD
        {
            self.publish_map(sim)?;
        }
        self.maybe_status(sim)
    }

    fn publish_map(&mut self, sim: &Sim) -> Result<()> {
        self.lcm.publish(TERRAIN_MAP, &sim.terrain_map())?;
        self.last_map_version = sim.terrain_version();
        self.last_map_tick = sim.tick();
        self.last_map_wall = Instant::now();
        Ok(())
    }

    fn maybe_status(&mut self, sim: &Sim) -> Result<()> {
        let now = Instant::now();
        let elapsed = now - self.last_status;
        if elapsed < STATUS_PERIOD {
            return Ok(());
        }
        let decode_errors: u64 = self
            .subscriptions
            .iter()
            .map(|s| s.stats().decode_errors())
            .sum();
        let s = &mut self.status;
        s.utime = sim.utime();
        s.wall_time = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_micros() as i64);
        s.rate_hz = (self.stats.ticks - self.status_ticks) as f64 / elapsed.as_secs_f64();
        s.ticks = self.stats.ticks as i64;
        s.decode_errors = (decode_errors + self.stats.invalid_commands) as i64;
        let fallen = sim.truth.fallen;
        s.health = if fallen || self.stats.misses > 0 || self.stats.invalid_commands > 0 {
            process_status_t::HEALTH_WARN
        } else {
            process_status_t::HEALTH_OK
        };
        s.message = format!(
            "{:?} {} t={:.3}s misses={} invalid={} stale={}{}{}",
            self.settings.mode,
            sim.scenario().name,
            sim.time(),
            self.stats.misses,
            self.stats.invalid_commands,
            self.stats.stale_commands,
            if fallen { " FALLEN" } else { "" },
            if sim.paused() { " paused" } else { "" },
        );
        self.lcm.publish(PROCESS_STATUS, &self.status)?;
        self.last_status = now;
        self.status_ticks = self.stats.ticks;
        Ok(())
    }

    /// Applies queued SIM_COMMANDs; true if the sim was reset.
    fn sim_commands(&mut self, sim: &mut Sim) -> Result<bool> {
        let mut reset = false;
        while let Ok(r) = self.sim_commands.try_recv() {
            match sim.handle_sim_command(&r.msg) {
                Ok(()) => reset |= r.msg.command == sim_command_t::RESET,
                Err(e) => eprintln!("sim: SIM_COMMAND ignored: {e}"),
            }
        }
        if reset {
            self.publish_tick(sim)?;
        }
        Ok(reset)
    }

    /// Waits until `deadline` for the command answering the current state.
    /// Republishes the state (and, at startup, the map) while waiting.
    fn wait_command(
        &mut self,
        sim: &mut Sim,
        deadline: Option<Instant>,
        republish: bool,
    ) -> Result<Option<atlas_command_t>> {
        let mut last_publish = Instant::now();
        let entered = last_publish;
        loop {
            let want = sim.utime();
            while let Ok(r) = self.commands.try_recv() {
                if r.msg.utime != want {
                    self.stats.stale_commands += 1;
                    continue;
                }
                match sim.accept_command(&r.msg) {
                    Ok(()) => return Ok(Some(r.msg)),
                    Err(e) => {
                        self.stats.invalid_commands += 1;
                        if self.stats.invalid_commands <= 10 {
                            eprintln!("sim: ATLAS_COMMAND rejected: {e}");
                        }
                    }
                }
            }
            if self.sim_commands(sim)? {
                continue;
            }
            let now = Instant::now();
            if deadline.is_some_and(|d| now >= d) {
                return Ok(None);
            }
            if republish && now - last_publish >= REPUBLISH_PERIOD {
                self.lcm.publish(ATLAS_STATE, &sim.state)?;
                self.lcm.publish(SIM_TRUTH, &sim.truth)?;
                if now - self.last_map_wall >= STATUS_PERIOD {
                    self.publish_map(sim)?;
                }
                last_publish = now;
            }
            self.maybe_status(sim)?;
            let mut wait = REPUBLISH_PERIOD;
            if let Some(d) = deadline {
                wait = wait.min(d.saturating_duration_since(now));
            }
            // A controller answers within a few hundred µs: poll that long
            // before sleeping, which saves a scheduler wake-up per tick.
            if now - entered < self.settings.spin {
                self.lcm.handle_timeout(Duration::ZERO)?;
                std::hint::spin_loop();
                continue;
            }
            self.lcm.handle_timeout(wait)?;
        }
    }
}

impl Sim {
    fn scenario_map_period_ticks(&self) -> u64 {
        (self.map_period() / self.dt()).round() as u64
    }
}

/// Runs the sim over LCM until the time limit (or an error).
pub fn run(sim: &mut Sim, settings: IoSettings) -> Result<RunStats> {
    let max_time = settings.max_time.unwrap_or(sim.scenario().time_limit);
    let max_ticks = (max_time / sim.dt()).round() as u64;
    let mode = settings.mode;
    let mut io = Io::new(settings)?;
    io.publish_tick(sim)?;
    // Startup: wait (republishing tick 0) for the first command.
    let startup_deadline = io.settings.startup_timeout.map(|t| Instant::now() + t);
    let Some(mut last) = io.wait_command(sim, startup_deadline, true)? else {
        bail!("no ATLAS_COMMAND for the first state within the startup timeout");
    };
    let t0 = Instant::now();
    let cpu0 = process_cpu_seconds();
    let tick0 = sim.tick();
    let mut consecutive_misses = 0u32;
    let mut first = Some(last.clone());
    while sim.tick() < max_ticks {
        if sim.paused() {
            io.wait_paused(sim)?;
            continue;
        }
        let cmd = match first.take() {
            Some(c) => Some(c),
            None => match mode {
                Mode::Lockstep => {
                    let deadline = Instant::now() + io.settings.command_timeout;
                    match io.wait_command(sim, Some(deadline), true)? {
                        Some(c) => Some(c),
                        None => bail!(
                            "lockstep: no ATLAS_COMMAND for utime {} within {:?}",
                            sim.utime(),
                            io.settings.command_timeout
                        ),
                    }
                }
                Mode::RealTime => {
                    let deadline =
                        t0 + Duration::from_secs_f64((sim.tick() - tick0 + 1) as f64 * sim.dt());
                    io.wait_command(sim, Some(deadline), false)?
                }
            },
        };
        match cmd {
            Some(c) => {
                consecutive_misses = 0;
                sim.step(Actuation::Command(&c))?;
                last = c;
            }
            None => {
                io.stats.misses += 1;
                sim.command_misses = io.stats.misses;
                consecutive_misses += 1;
                if consecutive_misses <= io.settings.hold_ticks {
                    sim.step(Actuation::Command(&last))?;
                } else {
                    sim.step(Actuation::Damp)?;
                }
            }
        }
        io.stats.ticks += 1;
        if mode == Mode::RealTime {
            // Pace: publish the new state at its wall time.
            let due = t0 + Duration::from_secs_f64((sim.tick() - tick0) as f64 * sim.dt());
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        io.publish_tick(sim)?;
    }
    io.stats.wall_seconds = t0.elapsed().as_secs_f64();
    io.stats.cpu_seconds = process_cpu_seconds() - cpu0;
    io.stats.sim_seconds = (sim.tick() - tick0) as f64 * sim.dt();
    Ok(io.stats)
}

/// User plus system CPU time of this process [s].
pub fn process_cpu_seconds() -> f64 {
    // SAFETY: getrusage fills the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}

impl Io {
    fn wait_paused(&mut self, sim: &mut Sim) -> Result<()> {
        self.sim_commands(sim)?;
        self.maybe_status(sim)?;
        self.lcm.handle_timeout(REPUBLISH_PERIOD)?;
        // Drop commands that arrive while paused; they answer nothing new.
        while self.commands.try_recv().is_ok() {}
        Ok(())
    }
}
