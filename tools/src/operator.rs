//! Operator commands against a running session (DESIGN §1): plan, commit,
//! stop, push. Every channel these commands read or write is named here.
//!
//! | channel | type | dir |
//! |---|---|---|
//! | FOOTSTEP_PLAN_REQUEST | foothold.footstep_plan_request_t | out |
//! | FOOTSTEP_PLAN_RESPONSE | foothold.footstep_plan_t | in (matched by request id) |
//! | COMMITTED_FOOTSTEP_PLAN | foothold.footstep_plan_t | out |
//! | STOP_WALKING | foothold.plan_control_t | out |
//! | SIM_COMMAND | foothold.sim_command_t | out |
//! | CONTROLLER_STATUS | foothold.controller_status_t | in: start feet, plan id |
//! | SIM_TRUTH | foothold.sim_truth_t | in: start feet when no controller runs |
//! | TERRAIN_MAP | foothold.terrain_map_t | in: for the plan picture |

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use lcm::{Delivery, Lcm, Received};
use lcmtypes::bot_core::position_3d_t;
use lcmtypes::foothold::{
    controller_status_t, foothold_t, footstep_plan_request_t, footstep_plan_t, footstep_t,
    plan_control_t, sim_command_t, sim_truth_t, terrain_map_t,
};
use lcmtypes::Message;

use crate::cli::{CommitArgs, Foot, PlanArgs, PushArgs, StopArgs};
use crate::util::wall_us;

pub const FOOTSTEP_PLAN_REQUEST: &str = "FOOTSTEP_PLAN_REQUEST";
pub const FOOTSTEP_PLAN_RESPONSE: &str = "FOOTSTEP_PLAN_RESPONSE";
pub const COMMITTED_FOOTSTEP_PLAN: &str = "COMMITTED_FOOTSTEP_PLAN";
pub const STOP_WALKING: &str = "STOP_WALKING";
pub const SIM_COMMAND: &str = "SIM_COMMAND";
pub const CONTROLLER_STATUS: &str = "CONTROLLER_STATUS";
pub const SIM_TRUTH: &str = "SIM_TRUTH";
pub const TERRAIN_MAP: &str = "TERRAIN_MAP";

type Rx<T> = crossbeam_channel::Receiver<Received<T>>;

/// The subscriptions an operator command listens on.
pub struct OperatorBus {
    pub lcm: Lcm,
    responses: Rx<footstep_plan_t>,
    status: Rx<controller_status_t>,
    truth: Rx<sim_truth_t>,
    terrain: Rx<terrain_map_t>,
    _subs: Vec<lcm::Subscription>,
    pub last_status: Option<controller_status_t>,
    pub last_truth: Option<sim_truth_t>,
    pub last_terrain: Option<terrain_map_t>,
}

impl OperatorBus {
    pub fn open(url: &str) -> Result<Self> {
        let mut lcm = crate::bus::open(url)?;
        let (s1, responses) =
            lcm.subscribe_channel::<footstep_plan_t>(FOOTSTEP_PLAN_RESPONSE, Delivery::Queue(64))?;
        let (s2, status) =
            lcm.subscribe_channel::<controller_status_t>(CONTROLLER_STATUS, Delivery::KeepLatest)?;
        let (s3, truth) = lcm.subscribe_channel::<sim_truth_t>(SIM_TRUTH, Delivery::KeepLatest)?;
        let (s4, terrain) =
            lcm.subscribe_channel::<terrain_map_t>(TERRAIN_MAP, Delivery::KeepLatest)?;
        Ok(OperatorBus {
            lcm,
            responses,
            status,
            truth,
            terrain,
            _subs: vec![s1, s2, s3, s4],
            last_status: None,
            last_truth: None,
            last_terrain: None,
        })
    }

    /// Handle traffic for up to `budget`; returns plan responses that came.
    pub fn pump(&mut self, budget: Duration) -> Result<Vec<footstep_plan_t>> {
        crate::bus::pump_lcm(&mut self.lcm, budget)?;
        if let Some(r) = self.status.try_iter().last() {
            self.last_status = Some(r.msg);
        }
        if let Some(r) = self.truth.try_iter().last() {
            self.last_truth = Some(r.msg);
        }
        if let Some(r) = self.terrain.try_iter().last() {
            self.last_terrain = Some(r.msg);
        }
        Ok(self.responses.try_iter().map(|r| r.msg).collect())
    }

    /// The latest sim time heard (µs), for the utime of what we send.
    pub fn sim_utime(&self) -> i64 {
        self.last_status
            .as_ref()
            .map(|s| s.utime)
            .or(self.last_truth.as_ref().map(|t| t.utime))
            .unwrap_or(0)
    }

    /// The sole poses [LEFT, RIGHT] to plan from: the controller's estimate,
    /// else the sim's truth.
    pub fn start_feet(&self) -> Option<([position_3d_t; 2], &'static str)> {
        if let Some(s) = &self.last_status {
            return Some((
                [s.feet[0].sole_pose.clone(), s.feet[1].sole_pose.clone()],
                "CONTROLLER_STATUS",
            ));
        }
        self.last_truth.as_ref().map(|t| {
            (
                [t.feet[0].sole_pose.clone(), t.feet[1].sole_pose.clone()],
                "SIM_TRUTH",
            )
        })
    }

    /// Wait until the start feet are known.
    pub fn wait_start_feet(
        &mut self,
        timeout: Duration,
    ) -> Result<([position_3d_t; 2], &'static str)> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(f) = self.start_feet() {
                return Ok(f);
            }
            if Instant::now() >= deadline {
                bail!(
                    "no CONTROLLER_STATUS or SIM_TRUTH within {:.1} s: is a session running on this LCM URL?",
                    timeout.as_secs_f64()
                );
            }
            self.pump(Duration::from_millis(50))?;
        }
    }

    /// Publish `req` and wait for the response with its request id; others
    /// (answers to someone else's request) are ignored.
    pub fn request_plan(
        &mut self,
        req: &footstep_plan_request_t,
        timeout: Duration,
    ) -> Result<footstep_plan_t> {
        self.lcm
            .publish(FOOTSTEP_PLAN_REQUEST, req)
            .context("publishing FOOTSTEP_PLAN_REQUEST")?;
        let deadline = Instant::now() + timeout;
        let mut ignored = 0;
        loop {
            for p in self.pump(Duration::from_millis(20))? {
                if p.request_id == req.request_id {
                    return Ok(p);
                }
                ignored += 1;
            }
            if Instant::now() >= deadline {
                bail!(
                    "no FOOTSTEP_PLAN_RESPONSE for request {} within {:.1} s ({ignored} responses to other requests): is the planner running?",
                    req.request_id,
                    timeout.as_secs_f64()
                );
            }
        }
    }
}

/// A request to plan from `start_feet` to `goal` (mid-feet x, y, yaw), or to
/// check and snap `steps` if given. Parameters left 0 take the planner's defaults.
pub fn plan_request(
    sim_utime: i64,
    start_feet: [position_3d_t; 2],
    goal: Option<[f64; 3]>,
    steps: Vec<footstep_t>,
) -> footstep_plan_request_t {
    let now = wall_us();
    let mode = if goal.is_some() {
        footstep_plan_request_t::MODE_GOAL
    } else {
        footstep_plan_request_t::MODE_CHECK_STEPS
    };
    footstep_plan_request_t {
        // Message times are sim time (DESIGN §3).
        utime: sim_utime,
        // Unique enough across operators: wall time in µs.
        request_id: now,
        mode,
        start_feet,
        first_side: steps.first().map(|s| s.side).unwrap_or(footstep_t::LEFT),
        goal: goal.unwrap_or([0.0; 3]),
        num_steps: steps.len() as i32,
        steps,
        terrain_source: footstep_plan_request_t::TERRAIN_FROM_MAP,
        ..Default::default()
    }
}

/// Operator steps file (JSON): `[{"side": "left"|"right", "x", "y", "z", "yaw"}]`.
pub fn read_steps(path: &Path) -> Result<Vec<footstep_t>> {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Step {
        side: String,
        x: f64,
        y: f64,
        #[serde(default)]
        z: f64,
        #[serde(default)]
        yaw: f64,
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let steps: Vec<Step> = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: expected a JSON list of {{\"side\": \"left\"|\"right\", \"x\", \"y\", \"z\", \"yaw\"}}",
            path.display()
        )
    })?;
    if steps.is_empty() {
        bail!("{}: no steps", path.display());
    }
    steps
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            let side = match s.side.as_str() {
                "left" | "l" => footstep_t::LEFT,
                "right" | "r" => footstep_t::RIGHT,
                other => bail!("step {i}: side must be \"left\" or \"right\", not {other:?}"),
            };
            if ![s.x, s.y, s.z, s.yaw].iter().all(|v| v.is_finite()) {
                bail!("step {i}: coordinates must be finite numbers");
            }
            let mut pose = position_3d_t::default();
            pose.translation.x = s.x;
            pose.translation.y = s.y;
            pose.translation.z = s.z;
            pose.rotation.w = (s.yaw / 2.0).cos();
            pose.rotation.z = (s.yaw / 2.0).sin();
            Ok(footstep_t {
                id: i as i32,
                side,
                sole_pose: pose,
                expected_foothold: foothold_t {
                    kind: foothold_t::KIND_UNKNOWN,
                    ..Default::default()
                },
                explore: true,
                feasible: true,
                ..Default::default()
            })
        })
        .collect()
}

pub fn status_name(s: i8) -> &'static str {
    match s {
        footstep_plan_t::STATUS_OK => "ok",
        footstep_plan_t::STATUS_PARTIAL => "partial",
        footstep_plan_t::STATUS_NO_PATH => "no path",
        footstep_plan_t::STATUS_GOAL_OFF_TERRAIN => "goal off terrain",
        footstep_plan_t::STATUS_START_OFF_TERRAIN => "start off terrain",
        footstep_plan_t::STATUS_BAD_PARAMETERS => "bad parameters",
        footstep_plan_t::STATUS_TIMEOUT => "timeout",
        footstep_plan_t::STATUS_INFEASIBLE_STEPS => "infeasible steps",
        footstep_plan_t::STATUS_BAD_REQUEST => "bad request",
        _ => "unknown status",
    }
}

pub fn kind_name(k: i8) -> &'static str {
    match k {
        foothold_t::KIND_FULL => "full",
        foothold_t::KIND_PARTIAL => "partial",
        foothold_t::KIND_LINE => "line",
        foothold_t::KIND_POINT => "point",
        _ => "unknown",
    }
}

/// The plan as a table.
pub fn plan_table(p: &footstep_plan_t) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "plan {} (request {}): {}{} - {} steps, planned in {:.3} s, cost {:.2}",
        p.plan_id,
        p.request_id,
        status_name(p.status),
        if p.reason.is_empty() {
            String::new()
        } else {
            format!(" ({})", p.reason)
        },
        p.steps.len(),
        p.planning_time,
        p.cost
    );
    let _ = writeln!(
        s,
        "{:>3} {:<5} {:>7} {:>7} {:>7} {:>7} {:>6} {:>6} {:<8} {:>5} {:>8} {:>7} {:<}",
        "#",
        "side",
        "x m",
        "y m",
        "z m",
        "yaw deg",
        "swing",
        "xfer",
        "foothold",
        "conf",
        "area cm2",
        "explore",
        "check"
    );
    for st in &p.steps {
        let poly: Vec<(f64, f64)> = st
            .expected_foothold
            .vertices
            .iter()
            .map(|v| (v[0], v[1]))
            .collect();
        let area = crate::geometry::polygon_area(&poly).abs() * 1e4;
        let _ = writeln!(
            s,
            "{:>3} {:<5} {:>7.3} {:>7.3} {:>7.3} {:>7.1} {:>6.2} {:>6.2} {:<8} {:>5.2} {:>8.1} {:>7} {}",
            st.id,
            if st.side == footstep_t::LEFT { "left" } else { "right" },
            st.sole_pose.translation.x,
            st.sole_pose.translation.y,
            st.sole_pose.translation.z,
            crate::geometry::yaw(&st.sole_pose).to_degrees(),
            st.swing_time,
            st.transfer_time,
            kind_name(st.expected_foothold.kind),
            st.expected_foothold.confidence,
            area,
            if st.explore { "yes" } else { "no" },
            if st.feasible {
                "ok".to_string()
            } else {
                format!("INFEASIBLE: {}", st.reason)
            }
        );
    }
    s
}

/// Where `plan` saves and `commit` finds the last plan.
pub fn last_plan_path() -> PathBuf {
    crate::types::cache_dir().join("last-plan.json")
}

/// Save a plan as JSON (the runtime type database's mapping), so an operator
/// can read and edit it; `load_plan` re-encodes and checks it.
pub fn save_plan(p: &footstep_plan_t, path: &Path) -> Result<()> {
    let db = crate::types::typedb(&[])?;
    let bytes = p.encode().context("encoding the plan")?;
    let value = db
        .decode_as(footstep_plan_t::TYPE_NAME, &bytes)
        .context("converting the plan to JSON")?;
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let doc = serde_json::json!({ "type": footstep_plan_t::TYPE_NAME, "plan": value });
    std::fs::write(path, serde_json::to_string_pretty(&doc)?)
        .with_context(|| format!("writing {}", path.display()))
}

pub fn load_plan(path: &Path) -> Result<footstep_plan_t> {
    let text = std::fs::read_to_string(path).with_context(|| {
        format!(
            "reading {} (run `foothold plan` first, or name a plan file)",
            path.display()
        )
    })?;
    let doc: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", path.display()))?;
    if doc["type"] != footstep_plan_t::TYPE_NAME {
        bail!(
            "{}: not a saved {} plan",
            path.display(),
            footstep_plan_t::TYPE_NAME
        );
    }
    let db = crate::types::typedb(&[])?;
    let bytes = db
        .encode(footstep_plan_t::TYPE_NAME, &doc["plan"])
        .with_context(|| format!("{}: the plan does not fit the message type", path.display()))?;
    footstep_plan_t::decode(&bytes)
        .with_context(|| format!("{}: decoding the plan", path.display()))
}

pub fn plan(lcm_url: &str, args: PlanArgs) -> Result<()> {
    let timeout = Duration::try_from_secs_f64(args.timeout).context("--timeout must be >= 0 s")?;
    let steps = match &args.steps {
        Some(p) => read_steps(p)?,
        None => Vec::new(),
    };
    let mut bus = OperatorBus::open(lcm_url)?;
    let (feet, source) = bus.wait_start_feet(timeout)?;
    eprintln!("start feet from {source}");
    let req = plan_request(bus.sim_utime(), feet, args.goal, steps);
    let plan = bus.request_plan(&req, timeout)?;
    print!("{}", plan_table(&plan));
    let save = args.save.unwrap_or_else(last_plan_path);
    save_plan(&plan, &save)?;
    eprintln!("saved to {} (`foothold commit` sends it)", save.display());
    // Terrain for the picture: what has come so far, else wait a little (1 Hz).
    if bus.last_terrain.is_none() {
        let deadline = Instant::now() + Duration::from_millis(1500);
        while bus.last_terrain.is_none() && Instant::now() < deadline {
            bus.pump(Duration::from_millis(50))?;
        }
    }
    let png = args.png.unwrap_or_else(|| save.with_extension("png"));
    crate::plot::plan_png(&plan, bus.last_terrain.as_ref(), &png)?;
    eprintln!("picture: {}", png.display());
    if plan.status != footstep_plan_t::STATUS_OK && plan.status != footstep_plan_t::STATUS_PARTIAL {
        bail!(
            "the planner refused: {} ({})",
            status_name(plan.status),
            plan.reason
        );
    }
    Ok(())
}

/// Why a plan should not be sent, judged locally before the controller does.
pub fn commit_check(p: &footstep_plan_t) -> Result<()> {
    if p.status != footstep_plan_t::STATUS_OK && p.status != footstep_plan_t::STATUS_PARTIAL {
        bail!(
            "plan {} has status {:?} ({}): not committing it",
            p.plan_id,
            status_name(p.status),
            p.reason
        );
    }
    if p.steps.is_empty() {
        bail!("plan {} has no steps", p.plan_id);
    }
    if let Some(s) = p.steps.iter().find(|s| !s.feasible) {
        bail!(
            "plan {} step {} is infeasible: {}",
            p.plan_id,
            s.id,
            s.reason
        );
    }
    Ok(())
}

pub fn commit(lcm_url: &str, args: CommitArgs) -> Result<()> {
    let path = args.plan.unwrap_or_else(last_plan_path);
    let plan = load_plan(&path)?;
    commit_check(&plan)?;
    let lcm = crate::bus::open(lcm_url)?;
    lcm.publish(COMMITTED_FOOTSTEP_PLAN, &plan)
        .context("publishing COMMITTED_FOOTSTEP_PLAN")?;
    eprintln!(
        "committed plan {} ({} steps) from {}",
        plan.plan_id,
        plan.steps.len(),
        path.display()
    );
    Ok(())
}

pub fn stop(lcm_url: &str, args: StopArgs) -> Result<()> {
    let mut bus = OperatorBus::open(lcm_url)?;
    // The plan being walked, if the controller says (it ignores a foreign id).
    bus.pump(Duration::from_millis(300))?;
    let plan_id = bus.last_status.as_ref().map(|s| s.plan_id).unwrap_or(0);
    let msg = plan_control_t {
        utime: bus.sim_utime(),
        plan_id,
        command: plan_control_t::STOP,
        reason: args.reason,
    };
    bus.lcm
        .publish(STOP_WALKING, &msg)
        .context("publishing STOP_WALKING")?;
    println!(
        "sent STOP_WALKING for plan {plan_id} at sim time {:.3} s",
        msg.utime as f64 * 1e-6
    );
    Ok(())
}

pub fn push(lcm_url: &str, args: PushArgs) -> Result<()> {
    if !(args.duration.is_finite() && args.duration > 0.0) {
        bail!("--duration must be a positive number of seconds");
    }
    if args.at.is_some_and(|t| !(t.is_finite() && t >= 0.0)) {
        bail!("--at must be a sim time in seconds, 0 or more");
    }
    if !(args.delay.is_finite() && args.delay >= 0.0) {
        bail!("--delay must be a number of seconds, 0 or more");
    }
    let mut bus = OperatorBus::open(lcm_url)?;
    bus.pump(Duration::from_millis(200))?;
    let (utime, command) = match (args.at, args.after_lift_off) {
        (Some(t), _) => ((t * 1e6).round() as i64, sim_command_t::PUSH_AT),
        (None, Some(_)) => (bus.sim_utime(), sim_command_t::PUSH_AFTER_LIFT_OFF),
        (None, None) => (bus.sim_utime(), sim_command_t::PUSH),
    };
    let foot = match args.after_lift_off {
        Some(Foot::Right) => sim_command_t::RIGHT,
        _ => sim_command_t::LEFT,
    };
    let msg = sim_command_t {
        utime,
        command,
        body: args.body,
        force: args.force,
        point: args.point,
        duration: args.duration,
        foot,
        delay: args.delay,
    };
    bus.lcm
        .publish(SIM_COMMAND, &msg)
        .context("publishing SIM_COMMAND")?;
    let when = match args.after_lift_off {
        Some(f) => format!(", {} s after the next {f:?} lift-off", args.delay).to_lowercase(),
        None => String::new(),
    };
    eprintln!(
        "push {:?} N on {} for {} s{when}",
        msg.force, msg.body, msg.duration
    );
    Ok(())
}
