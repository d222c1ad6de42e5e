//! The command line: one entry point, `foothold`, with a subcommand per
//! operator task. Every command honours `--lcm-url` and `LCM_DEFAULT_URL`.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// The LCM URL of DESIGN.md section 1: multicast on this host only.
pub const DEFAULT_LCM_URL: &str = "udpm://239.255.76.67:7667?ttl=0";

/// Operator tools for foothold: run a session, watch it, plan and commit
/// footsteps, push the robot, record and plot logs.
#[derive(Debug, Parser)]
#[command(name = "foothold", version, propagate_version = true)]
pub struct Cli {
    /// LCM provider URL for every command and for the processes `run` starts.
    #[arg(long, global = true, env = "LCM_DEFAULT_URL", default_value = DEFAULT_LCM_URL)]
    pub lcm_url: String,

    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Start a session (sim, estimator, controller, planner) and watch it.
    ///
    /// Each process runs in its own process group with its output in
    /// RUN_DIR/<name>.log, and is restarted on failure by its policy. In
    /// lockstep the sim, estimator and controller run at nice 10, so the
    /// planner is not starved by a loop that steps as fast as it can. The
    /// live table shows state, health from PROCESS_STATUS, loop rate and
    /// restarts. On a scenario with a goal the launcher requests a plan,
    /// commits it and follows the walk; at the end it writes an LCM log, a
    /// summary and figures into the run directory. The session ends when the
    /// walk or the sim ends, or when the estimator or the controller has no
    /// restarts left. Ctrl-C, `q` or SIGTERM stop every process (SIGTERM,
    /// then SIGKILL after --kill-timeout).
    Run(RunArgs),
    /// Watch LCM traffic: channels, types, rates, bandwidth, jitter.
    ///
    /// Types are found by fingerprint in the project's .lcm files (and any
    /// --lcm-path directory), decoded at run time; no Java needed. In the
    /// terminal UI, select a channel with the arrow keys and press Enter to
    /// see its decoded fields. `--once --json` prints one snapshot and exits;
    /// `--java` starts the official lcm-spy with the project's type jar.
    Spy(SpyArgs),
    /// Record, play, inspect and export LCM logs (lcm-logger format).
    #[command(subcommand)]
    Log(LogCommand),
    /// Ask the running planner for a footstep plan and show it.
    ///
    /// Publishes FOOTSTEP_PLAN_REQUEST (goal, or operator steps to check and
    /// snap) and waits for the FOOTSTEP_PLAN_RESPONSE with the same request
    /// id. Prints the plan as a table, draws it as a PNG (footholds on the
    /// terrain, with the expected partial footholds), and saves it so that
    /// `commit` can send it.
    Plan(PlanArgs),
    /// Send a plan to the controller (COMMITTED_FOOTSTEP_PLAN).
    ///
    /// Without PLAN it commits the last plan `plan` saved.
    Commit(CommitArgs),
    /// Tell the controller to stop walking (STOP_WALKING): at the next touchdown the
    /// trailing foot steps beside the other and the robot stands.
    Stop(StopArgs),
    /// Push the simulated robot: a force in world axes for a duration
    /// (SIM_COMMAND).
    Push(PushArgs),
    /// Draw figures from an LCM log: the ground reference points (CoP, CMP,
    /// ICP with footholds), ICP error over time, joint torques against limits.
    Plot(PlotArgs),
    /// A stand-in process for tests and dry runs: publishes PROCESS_STATUS at
    /// 1 Hz under NAME until stopped.
    #[command(hide = true)]
    StandIn(StandInArgs),
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario name (embedded) or scenario file; the embedded default when absent.
    pub scenario: Option<String>,
    /// A session file (TOML, [[process]] entries) replacing the default
    /// process list.
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// Directory for logs and results (default: runs/<UTC timestamp>).
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// Where to look for the process binaries first (default: next to this
    /// executable, then $PATH).
    #[arg(long)]
    pub bin_dir: Option<PathBuf>,
    /// Plain status lines instead of the terminal UI (automatic when stdout
    /// is not a terminal).
    #[arg(long)]
    pub no_tui: bool,
    /// Stop the session after this many seconds.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Only start and watch the processes; do not plan, commit or walk.
    #[arg(long)]
    pub no_walk: bool,
    /// Seconds between plain status lines.
    #[arg(long, default_value_t = 2.0)]
    pub status_period: f64,
    /// Seconds SIGTERM gets before SIGKILL at shutdown.
    #[arg(long, default_value_t = 3.0)]
    pub kill_timeout: f64,
    /// Run the sim in real time instead of lockstep.
    #[arg(long)]
    pub realtime: bool,
    /// Do not record the session's LCM log (and so no summary or figures).
    #[arg(long)]
    pub no_log: bool,
}

#[derive(Debug, Args)]
pub struct SpyArgs {
    /// Print one snapshot and exit.
    #[arg(long)]
    pub once: bool,
    /// Snapshot as JSON (with --once).
    #[arg(long)]
    pub json: bool,
    /// How long to listen for the snapshot [s].
    #[arg(long, default_value_t = 2.0)]
    pub duration: f64,
    /// More directories with .lcm files to decode with.
    #[arg(long = "lcm-path")]
    pub lcm_path: Vec<PathBuf>,
    /// Only channels matching this regular expression.
    #[arg(long, default_value = ".*")]
    pub channels: String,
    /// Start the official Java lcm-spy with the project's type jar instead.
    #[arg(long)]
    pub java: bool,
    /// With --java: build the jar and print the java command instead of
    /// starting it.
    #[arg(long, requires = "java")]
    pub print_command: bool,
}

#[derive(Debug, Subcommand)]
pub enum LogCommand {
    /// Record traffic to an LCM log file (lcm-logger format).
    Record {
        /// Output log file.
        file: PathBuf,
        /// Only channels matching this regular expression.
        #[arg(long, default_value = ".*")]
        channels: String,
        /// Stop after this many seconds (default: until Ctrl-C).
        #[arg(long)]
        duration: Option<f64>,
        /// Publish a 1 Hz PROCESS_STATUS under this name (the session's
        /// logger does, so the launcher shows its health and rate).
        #[arg(long)]
        heartbeat: Option<String>,
    },
    /// Play a log back onto LCM, with its original timing.
    Play {
        file: PathBuf,
        /// Playback speed factor (2 = twice as fast).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Only channels matching this regular expression.
        #[arg(long, default_value = ".*")]
        channels: String,
    },
    /// Summarise a log: channels, counts, types, rates, duration.
    Info {
        file: PathBuf,
        #[arg(long = "lcm-path")]
        lcm_path: Vec<PathBuf>,
        /// Output as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Summarise a walking session from its log, as `run` does at its end: steps, falls,
    /// and each exploration's foothold against SIM_TRUTH's true contact.
    Summary {
        file: PathBuf,
        /// The session's scenario (name, `family:seed` or TOML file), for its goal.
        #[arg(long)]
        scenario: Option<String>,
        /// Output as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Export a log to JSON Lines, one decoded event per line.
    Export {
        file: PathBuf,
        /// Output file (default: stdout).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Only channels matching this regular expression.
        #[arg(long, default_value = ".*")]
        channels: String,
        #[arg(long = "lcm-path")]
        lcm_path: Vec<PathBuf>,
    },
}

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("target").required(true).args(["goal", "steps"])))]
pub struct PlanArgs {
    /// Goal of the mid-feet frame: x,y,yaw [m, m, rad].
    #[arg(long, value_parser = parse_triple, allow_hyphen_values = true)]
    pub goal: Option<[f64; 3]>,
    /// Operator steps to check and snap (JSON: list of {side, x, y, z, yaw}).
    #[arg(long)]
    pub steps: Option<PathBuf>,
    /// How long to wait for the robot state, the terrain and the plan [s].
    #[arg(long, default_value_t = 10.0)]
    pub timeout: f64,
    /// Where to save the plan for `commit` (default: the last-plan file).
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// Where to draw the plan (PNG; default: next to the saved plan).
    #[arg(long)]
    pub png: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct CommitArgs {
    /// A plan saved by `plan` (default: the last one).
    pub plan: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct StopArgs {
    /// Reason, carried in the message.
    #[arg(long, default_value = "operator stop")]
    pub reason: String,
}

#[derive(Debug, Args)]
pub struct PushArgs {
    /// Force in world axes: FX,FY,FZ [N].
    #[arg(value_parser = parse_triple, allow_hyphen_values = true)]
    pub force: [f64; 3],
    /// Duration [s].
    #[arg(long)]
    pub duration: f64,
    /// Body to push.
    #[arg(long, default_value = "pelvis")]
    pub body: String,
    /// Application point in the body frame: x,y,z [m].
    #[arg(long, value_parser = parse_triple, allow_hyphen_values = true, default_value = "0,0,0")]
    pub point: [f64; 3],
    /// Start at this sim time [s] instead of now (a push at a set instant of a
    /// lockstep run); a time already past starts it at once.
    #[arg(long, conflicts_with = "after_lift_off")]
    pub at: Option<f64>,
    /// Start `--delay` s after this foot's next lift-off, by the sim's true contact (a
    /// push at a set phase of the next swing of that foot).
    #[arg(long, value_enum)]
    pub after_lift_off: Option<Foot>,
    /// Delay after the lift-off [s], with `--after-lift-off`.
    #[arg(long, default_value_t = 0.0, requires = "after_lift_off")]
    pub delay: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Foot {
    Left,
    Right,
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// LCM log with CONTROLLER_STATUS (and optionally SIM_TRUTH).
    pub log: PathBuf,
    /// Output directory for the PNGs (default: next to the log).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Plot every N-th controller status sample in the top view.
    #[arg(long, default_value_t = 10)]
    pub every: usize,
}

#[derive(Debug, Args)]
pub struct StandInArgs {
    /// Name to report in PROCESS_STATUS.
    pub name: String,
    /// Health to report (0 ok, 1 warn, 2 error).
    #[arg(long, default_value_t = 0)]
    pub health: i8,
    /// Exit with this code after --exit-after seconds.
    #[arg(long)]
    pub exit_code: Option<i32>,
    #[arg(long)]
    pub exit_after: Option<f64>,
}

/// Parse "a,b,c" into three finite numbers.
pub fn parse_triple(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected three comma-separated numbers, got {s:?}"));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        let v: f64 = p.parse().map_err(|_| format!("{p:?} is not a number"))?;
        if !v.is_finite() {
            return Err(format!("{p:?} is not finite"));
        }
        *o = v;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn triples_parse_and_reject() {
        assert_eq!(parse_triple("1,-2.5, 0.3").unwrap(), [1.0, -2.5, 0.3]);
        assert!(parse_triple("1,2").is_err());
        assert!(parse_triple("1,x,2").is_err());
        assert!(parse_triple("1,inf,2").is_err());
    }

    #[test]
    fn global_url_and_negative_force() {
        let c = Cli::try_parse_from([
            "foothold",
            "push",
            "-100,0,0",
            "--duration",
            "0.2",
            "--lcm-url",
            "udpm://239.255.76.67:17801?ttl=0",
        ])
        .unwrap();
        assert_eq!(c.lcm_url, "udpm://239.255.76.67:17801?ttl=0");
        match c.command {
            Command::Push(p) => assert_eq!(p.force, [-100.0, 0.0, 0.0]),
            other => panic!("parsed as {other:?}"),
        }
    }
}
