//! A closed-loop session for tests: sim, estimator and controller as separate processes
//! on a private LCM URL, with the test playing operator (plans, stops, pushes) and
//! judge (SIM_TRUTH). The controller never sees SIM_TRUTH; only the judge does.

use crate::{private_lcm_url, ProcessGuard};
use anyhow::{bail, Context, Result};
use crossbeam_channel::Receiver;
use lcm::{Delivery, Lcm, Received};
use lcmtypes::bot_core::position_3d_t;
use lcmtypes::foothold::{
    controller_status_t, foothold_t, footstep_plan_t, footstep_t, plan_control_t, sim_command_t,
    sim_truth_t,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector2, Vector3};
use std::time::{Duration, Instant};

pub struct Session {
    pub url: String,
    _procs: Vec<ProcessGuard>,
    lcm: Lcm,
    truth_rx: Receiver<Received<sim_truth_t>>,
    status_rx: Receiver<Received<controller_status_t>>,
    pub truth: Option<sim_truth_t>,
    pub status: Option<controller_status_t>,
    /// Lowest pelvis height seen [m] and whether the sim ever said "fallen".
    pub min_pelvis_z: f64,
    pub fell: bool,
    /// Controller statuses received, when `keep_statuses` is set.
    pub statuses: Vec<controller_status_t>,
    pub keep_statuses: bool,
    /// Sim times [s] of the truths that show a push (SIM_TRUTH's push_force), as
    /// [first, last] spans.
    pub pushes: Vec<[f64; 2]>,
}

/// Set to a directory, this makes every session a test starts record its LCM traffic
/// there with Debian's lcm-logger, to look into a failure afterwards.
pub const RECORD_LCM_LOG: &str = "FOOTHOLD_TEST_LCMLOG";

pub fn pose_to_msg(p: &Isometry3<f64>) -> position_3d_t {
    let mut m = position_3d_t::default();
    m.translation.x = p.translation.x;
    m.translation.y = p.translation.y;
    m.translation.z = p.translation.z;
    m.rotation.w = p.rotation.w;
    m.rotation.x = p.rotation.i;
    m.rotation.y = p.rotation.j;
    m.rotation.z = p.rotation.k;
    m
}

pub fn pose_from_msg(p: &position_3d_t) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        UnitQuaternion::from_quaternion(Quaternion::new(
            p.rotation.w,
            p.rotation.x,
            p.rotation.y,
            p.rotation.z,
        )),
    )
}

pub fn yaw(p: &Isometry3<f64>) -> f64 {
    p.rotation.euler_angles().2
}

pub fn angle_diff(a: f64, b: f64) -> f64 {
    ((a - b + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI)
        .abs()
}

/// A planar footstep relative to a frame: side (0 left, 1 right), x, y, yaw.
#[derive(Clone, Copy, Debug)]
pub struct StepSpec {
    pub side: i8,
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

/// `n` steps straight ahead, alternating from the left foot, each `length` ahead of the
/// last, the feet `half_width` either side of the mid-feet line (mid-feet frame).
pub fn forward_steps(n: usize, length: f64, half_width: f64) -> Vec<StepSpec> {
    (0..n)
        .map(|i| {
            let side = (i % 2) as i8;
            StepSpec {
                side,
                x: length * (i + 1) as f64,
                y: if side == 0 { half_width } else { -half_width },
                yaw: 0.0,
            }
        })
        .collect()
}

impl Session {
    /// Start sim (with `sim_args`), estimator and controller on a fresh URL.
    pub fn start(scenario: &str, max_time: f64, sim_args: &[&str]) -> Result<Self> {
        Self::start_with(scenario, max_time, sim_args, false)
    }

    /// As `start`, and the planner too when `with_planner`.
    pub fn start_with(
        scenario: &str,
        max_time: f64,
        sim_args: &[&str],
        with_planner: bool,
    ) -> Result<Self> {
        let url = private_lcm_url()?;
        let mut lcm = Lcm::new(Some(&url)).with_context(|| format!("opening {url}"))?;
        let (_t, truth_rx) =
            lcm.subscribe_channel::<sim_truth_t>("SIM_TRUTH", Delivery::Queue(1 << 16))?;
        let (_s, status_rx) = lcm.subscribe_channel::<controller_status_t>(
            "CONTROLLER_STATUS",
            Delivery::Queue(1 << 16),
        )?;
        let max = format!("{max_time}");
        let mut args = vec!["--scenario", scenario, "--max-time", &max];
        args.extend_from_slice(sim_args);
        let mut procs = vec![
            ProcessGuard::spawn("estimator", &[], &url)?,
            ProcessGuard::spawn("controller", &[], &url)?,
        ];
        if with_planner {
            procs.push(ProcessGuard::spawn("planner", &[], &url)?);
        }
        if let Some(dir) = std::env::var_os(RECORD_LCM_LOG) {
            // named by scenario and port, so parallel tests keep their own logs
            let port = url
                .rsplit(':')
                .next()
                .unwrap_or("")
                .split('?')
                .next()
                .unwrap_or("");
            let file = std::path::Path::new(&dir).join(format!("{scenario}-{port}.lcmlog"));
            let file = file.to_string_lossy().into_owned();
            procs.push(ProcessGuard::spawn_program(
                "lcm-logger",
                std::path::Path::new("lcm-logger"),
                &["--quiet", "--force", "--lcm-url", &url, &file],
                &url,
            )?);
            eprintln!("recording the session's LCM log in {file}");
        }
        procs.push(ProcessGuard::spawn("sim", &args, &url)?);
        Ok(Self {
            url,
            _procs: procs,
            lcm,
            truth_rx,
            status_rx,
            truth: None,
            status: None,
            min_pelvis_z: f64::INFINITY,
            fell: false,
            statuses: Vec::new(),
            keep_statuses: false,
            pushes: Vec::new(),
        })
    }

    /// Sim time of the latest truth [s].
    pub fn time(&self) -> f64 {
        self.truth.as_ref().map_or(0.0, |t| t.utime as f64 * 1e-6)
    }

    fn pump(&mut self, timeout: Duration) -> Result<()> {
        self.lcm.handle_timeout(timeout)?;
        self.lcm.handle_pending()?;
        while let Ok(r) = self.truth_rx.try_recv() {
            let z = r.msg.pelvis_pose.translation.z;
            self.min_pelvis_z = self.min_pelvis_z.min(z);
            self.fell |= r.msg.fallen;
            if r.msg.push_force.iter().any(|f| *f != 0.0) {
                let t = r.msg.utime as f64 * 1e-6;
                let previous = self.truth.as_ref().map(|p| p.push_force);
                match self.pushes.last_mut() {
                    Some(span) if previous.is_some_and(|f| f.iter().any(|f| *f != 0.0)) => {
                        span[1] = t
                    }
                    _ => self.pushes.push([t, t]),
                }
            }
            self.truth = Some(r.msg);
        }
        while let Ok(r) = self.status_rx.try_recv() {
            if self.keep_statuses {
                self.statuses.push(r.msg.clone());
            }
            self.status = Some(r.msg);
        }
        Ok(())
    }

    /// Run the operator CLI (`foothold ARGS`) against this session; its stdout on success.
    pub fn operator(&self, args: &[&str]) -> Result<String> {
        let out = std::process::Command::new(crate::bin_path("foothold")?)
            .args(args)
            .env("LCM_DEFAULT_URL", &self.url)
            .output()
            .context("running foothold")?;
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        if !out.status.success() {
            bail!(
                "foothold {:?} failed ({}): {}{}",
                args,
                out.status,
                stdout,
                String::from_utf8_lossy(&out.stderr)
            );
        }
        Ok(stdout)
    }

    /// Run until sim time `t`, calling `each` after every pump. Fails on a wall timeout.
    pub fn run_until(
        &mut self,
        t: f64,
        mut each: impl FnMut(&mut Session) -> Result<()>,
    ) -> Result<()> {
        let wall_limit = Duration::from_secs_f64(60.0 + 15.0 * t);
        let start = Instant::now();
        while self.time() < t {
            if start.elapsed() > wall_limit {
                bail!(
                    "sim time {:.3} s after {:?} of wall time; the session stalled",
                    self.time(),
                    start.elapsed()
                );
            }
            self.pump(Duration::from_millis(5))?;
            each(self)?;
        }
        Ok(())
    }

    /// Wait for the controller to stand (after `t_settle` s of sim time).
    pub fn wait_standing(&mut self, t_settle: f64) -> Result<controller_status_t> {
        self.run_until(t_settle, |_| Ok(()))?;
        match &self.status {
            Some(s) if s.state_name == "standing" => Ok(s.clone()),
            Some(s) => bail!(
                "controller is `{}`, not standing, at t = {:.2}",
                s.state_name,
                self.time()
            ),
            None => bail!("no CONTROLLER_STATUS by t = {:.2}", self.time()),
        }
    }

    pub fn publish_plan(&self, plan: &footstep_plan_t) -> Result<()> {
        self.lcm.publish("COMMITTED_FOOTSTEP_PLAN", plan)?;
        Ok(())
    }

    pub fn stop_walking(&self) -> Result<()> {
        let msg = plan_control_t {
            command: plan_control_t::STOP,
            ..Default::default()
        };
        self.lcm.publish("STOP_WALKING", &msg)?;
        Ok(())
    }

    /// A push on the pelvis: `force` [N] (world) for `duration` [s].
    pub fn push(&self, force: [f64; 3], duration: f64) -> Result<()> {
        let msg = sim_command_t {
            command: sim_command_t::PUSH,
            body: "pelvis".into(),
            force,
            point: [0.0; 3],
            duration,
            ..Default::default()
        };
        self.lcm.publish("SIM_COMMAND", &msg)?;
        Ok(())
    }

    /// A push on the pelvis as `push`, starting `delay` [s] after the next lift-off of
    /// `foot` (0 left, 1 right) by the sim's true contact (PUSH_AFTER_LIFT_OFF): at a set
    /// phase of a swing however late this process reads the session.
    pub fn push_after_lift_off(
        &self,
        force: [f64; 3],
        duration: f64,
        foot: usize,
        delay: f64,
    ) -> Result<()> {
        let msg = sim_command_t {
            command: sim_command_t::PUSH_AFTER_LIFT_OFF,
            body: "pelvis".into(),
            force,
            duration,
            foot: [sim_command_t::LEFT, sim_command_t::RIGHT][foot],
            delay,
            ..Default::default()
        };
        self.lcm.publish("SIM_COMMAND", &msg)?;
        Ok(())
    }

    /// The true sole poses [left, right].
    pub fn true_feet(&self) -> Result<[Isometry3<f64>; 2]> {
        let t = self.truth.as_ref().context("no SIM_TRUTH received")?;
        Ok([
            pose_from_msg(&t.feet[0].sole_pose),
            pose_from_msg(&t.feet[1].sole_pose),
        ])
    }
}

/// The mid-feet frame of the controller's estimated soles (x forward between the feet).
pub fn mid_feet(status: &controller_status_t) -> Isometry3<f64> {
    let l = pose_from_msg(&status.feet[0].sole_pose);
    let r = pose_from_msg(&status.feet[1].sole_pose);
    let c = (l.translation.vector + r.translation.vector) / 2.0;
    let y = (yaw(&l) + yaw(&r)) / 2.0;
    Isometry3::from_parts(
        Translation3::new(c.x, c.y, c.z),
        UnitQuaternion::from_euler_angles(0.0, 0.0, y),
    )
}

/// A plan of `steps` given in the mid-feet frame of `status`, starting from its feet.
pub fn plan_in_mid_feet(
    status: &controller_status_t,
    steps: &[StepSpec],
    swing: f64,
    transfer: f64,
) -> footstep_plan_t {
    let frame = mid_feet(status);
    let steps: Vec<footstep_t> = steps
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let local = Isometry3::from_parts(
                Translation3::new(s.x, s.y, 0.0),
                UnitQuaternion::from_euler_angles(0.0, 0.0, s.yaw),
            );
            let mut world = frame * local;
            world.translation.vector.z = frame.translation.z;
            footstep_t {
                id: i as i32,
                side: s.side,
                sole_pose: pose_to_msg(&world),
                swing_time: swing,
                transfer_time: transfer,
                swing_height: 0.08,
                expected_foothold: foothold_t {
                    kind: foothold_t::KIND_FULL,
                    confidence: 1.0,
                    ..Default::default()
                },
                explore: false,
                feasible: true,
                reason: String::new(),
            }
        })
        .collect();
    footstep_plan_t {
        utime: status.utime,
        plan_id: 1,
        request_id: 0,
        status: footstep_plan_t::STATUS_OK,
        reason: String::new(),
        start_feet: [
            status.feet[0].sole_pose.clone(),
            status.feet[1].sole_pose.clone(),
        ],
        num_steps: steps.len() as i32,
        steps,
        planning_time: 0.0,
        cost: 0.0,
    }
}

/// Where the plan leaves each foot [left, right] (the start pose if it never steps).
pub fn final_stance(plan: &footstep_plan_t) -> [Isometry3<f64>; 2] {
    let mut feet = [
        pose_from_msg(&plan.start_feet[0]),
        pose_from_msg(&plan.start_feet[1]),
    ];
    for s in &plan.steps {
        feet[s.side as usize] = pose_from_msg(&s.sole_pose);
    }
    feet
}

/// Position [m] and yaw [rad] errors of the true feet against `want`, worst foot.
pub fn stance_error(truth: &[Isometry3<f64>; 2], want: &[Isometry3<f64>; 2]) -> (f64, f64) {
    let mut pos: f64 = 0.0;
    let mut ang: f64 = 0.0;
    for s in 0..2 {
        let d: Vector3<f64> = truth[s].translation.vector - want[s].translation.vector;
        pos = pos.max(Vector2::new(d.x, d.y).norm());
        ang = ang.max(angle_diff(yaw(&truth[s]), yaw(&want[s])));
    }
    (pos, ang)
}
