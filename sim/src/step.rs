//! The sim's pure core: one 1 kHz tick of Atlas in Bullet, with no sockets.
//! [`Sim::step`] applies an actuation, advances the physics by one step and
//! refreshes [`Sim::state`] (ATLAS_STATE) and [`Sim::truth`] (SIM_TRUTH).
//! [`crate::io`] moves these over LCM.

use std::path::PathBuf;

use lcmtypes::bot_core::{atlas_command_t, position_3d_t, quaternion_t, twist_t, vector_3d_t};
use lcmtypes::foothold::{
    atlas_state_t, body_contact_t, foot_truth_t, sim_command_t, sim_truth_t, terrain_map_t,
};
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use scenario::Scenario;

use crate::atlas;
use crate::contact_truth::{sole_pose, FootTruth, TOUCH_DISTANCE};
use crate::joint_command::{CommandError, JointFeedback, JointServo};
use crate::robot_model::{ModelError, RobotModel};
use crate::sensors::Sensors;
use crate::world::{BaseState, TerrainBox, World, WorldError, WorldSettings};

/// Settings of the sim core. Physics defaults are DESIGN §6's.
#[derive(Clone, Debug)]
pub struct SimSettings {
    pub world: WorldSettings,
    pub urdf: PathBuf,
    /// Fallen when the pelvis is less than this above the lower sole [m].
    pub fallen_pelvis_height: f64,
    /// Joint damping [N m s/rad] of the safe damping mode (real-time misses).
    pub safe_damping: f64,
    /// TERRAIN_MAP period in sim time [s] (also sent on every change).
    pub terrain_map_period: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            world: WorldSettings::default(),
            urdf: atlas::default_urdf_path(),
            fallen_pelvis_height: 0.5,
            safe_damping: 20.0,
            terrain_map_period: 1.0,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    World(#[from] WorldError),
    #[error("the URDF lacks joint or link {0:?} that the sim needs")]
    MissingPart(String),
    #[error("push on unknown body {0:?}")]
    UnknownBody(String),
    #[error("push: {0}")]
    BadPush(String),
    #[error("unknown sim command {0}")]
    UnknownCommand(i8),
}

/// How the joints are driven for one tick.
#[derive(Clone, Copy, Debug)]
pub enum Actuation<'a> {
    /// An accepted ATLAS_COMMAND (a held one is simply passed again).
    Command(&'a atlas_command_t),
    /// Safe mode: pure joint damping.
    Damp,
}

#[derive(Clone, Debug)]
struct Push {
    link: i32,
    force_world: Vector3<f64>,
    point_link: Point3<f64>,
    start_tick: u64,
    end_tick: u64,
    /// Not yet started: it starts `delay_ticks` after this foot's next lift-off.
    after_lift_off: Option<LiftOffTrigger>,
}

#[derive(Clone, Copy, Debug)]
struct LiftOffTrigger {
    foot: usize,
    delay_ticks: u64,
    duration_ticks: u64,
}

/// When a push starts.
#[derive(Clone, Copy, Debug)]
enum PushStart {
    /// At this sim time [s] (now if it has passed).
    At(f64),
    /// This long [s] after the foot's next lift-off.
    AfterLiftOff { foot: usize, delay: f64 },
}

/// The simulated world and everything one tick needs, allocated once.
pub struct Sim {
    settings: SimSettings,
    scenario: Scenario,
    model: RobotModel,
    world: World,
    /// Bullet link index of each contract joint.
    bullet_of: [usize; 30],
    effort_limit: [f64; 30],
    damping: [f64; 30],
    foot_links: [i32; 2],
    /// Links whose terrain contact means a fall (not feet, talus or shins).
    fall_links: Vec<bool>,
    link_names: Vec<String>,
    tick: u64,
    q: [f64; 30],
    qd: [f64; 30],
    /// Motor torque of the last step (contract order), the "f" of the law.
    tau: [f64; 30],
    q_bullet: Vec<f64>,
    qd_bullet: Vec<f64>,
    tau_bullet: Vec<f64>,
    servo: JointServo,
    sensors: Sensors,
    feet: [FootTruth; 2],
    pelvis_velocity_prev: Vector3<f64>,
    pushes: Vec<Push>,
    /// The pushes' summed force this tick, world [N] (SIM_TRUTH).
    push_force: Vector3<f64>,
    /// Each foot touched something last tick (lift-off triggers).
    foot_touching: [bool; 2],
    paused: bool,
    fallen: bool,
    /// Real-time misses, counted by [`crate::io`] and reported in SIM_TRUTH.
    pub command_misses: i64,
    terrain_version: i64,
    pub state: atlas_state_t,
    pub truth: sim_truth_t,
}

fn quat_msg(q: &UnitQuaternion<f64>) -> quaternion_t {
    quaternion_t {
        w: q.w,
        x: q.i,
        y: q.j,
        z: q.k,
    }
}

fn pose_msg(p: &Isometry3<f64>) -> position_3d_t {
    let t = p.translation.vector;
    position_3d_t {
        translation: vector_3d_t {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        rotation: quat_msg(&p.rotation),
    }
}

fn vec_msg(v: &Vector3<f64>) -> vector_3d_t {
    vector_3d_t {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

impl Sim {
    pub fn new(scenario: Scenario, settings: SimSettings) -> Result<Sim, SimError> {
        let model = RobotModel::from_urdf_file(&settings.urdf, &atlas::LOCKED_JOINTS)?;
        let mut bullet_of = [0usize; 30];
        let mut effort_limit = [0.0; 30];
        let mut damping = [0.0; 30];
        for (k, name) in atlas::JOINT_NAMES.iter().enumerate() {
            let i = model
                .joint_index(name)
                .ok_or_else(|| SimError::MissingPart(name.to_string()))?;
            bullet_of[k] = i;
            let j = &model.joints[i];
            effort_limit[k] = if j.locked { 0.0 } else { j.effort_limit };
            damping[k] = j.damping;
        }
        let mut foot_links = [0i32; 2];
        for (s, f) in atlas::FOOT_LINKS.iter().enumerate() {
            foot_links[s] = model
                .link_index(f)
                .ok_or_else(|| SimError::MissingPart(f.to_string()))?;
        }
        let mut link_names = Vec::with_capacity(model.num_links() + 1);
        link_names.push(model.base_link.clone());
        link_names.extend(model.joints.iter().map(|j| j.child_link.clone()));
        let fall_links = link_names
            .iter()
            .map(|n| !(n.ends_with("_foot") || n.ends_with("_talus") || n.ends_with("_lleg")))
            .collect();
        let world = World::new(&settings.world, &model, &[])?;
        let n = model.num_links();
        let dt = settings.world.dt;
        let sensors = Sensors::new(&scenario.sensors, 30, dt, scenario.seed);
        let mut sim = Sim {
            world,
            bullet_of,
            effort_limit,
            damping,
            foot_links,
            fall_links,
            link_names,
            tick: 0,
            q: [0.0; 30],
            qd: [0.0; 30],
            tau: [0.0; 30],
            q_bullet: vec![0.0; n],
            qd_bullet: vec![0.0; n],
            tau_bullet: vec![0.0; n],
            servo: JointServo::new(30),
            sensors,
            feet: Default::default(),
            pelvis_velocity_prev: Vector3::zeros(),
            pushes: Vec::new(),
            push_force: Vector3::zeros(),
            foot_touching: [false; 2],
            paused: false,
            fallen: false,
            command_misses: 0,
            terrain_version: 0,
            state: atlas_state_t::default(),
            truth: sim_truth_t::default(),
            settings,
            scenario,
            model,
        };
        sim.reset()?;
        Ok(sim)
    }

    /// Back to the scenario's start: a fresh Bullet world (so no solver
    /// cache survives), tick 0, scheduled pushes re-armed.
    pub fn reset(&mut self) -> Result<(), SimError> {
        let terrain: Vec<TerrainBox> = self
            .scenario
            .terrain
            .iter()
            .map(|o| TerrainBox {
                pose_world: o.pose(),
                size: o.size,
            })
            .collect();
        self.world = World::new(&self.settings.world, &self.model, &terrain)?;
        let start = &self.scenario.robot;
        self.q_bullet.iter_mut().for_each(|v| *v = 0.0);
        for (name, v) in &start.joints {
            let i = self
                .model
                .joint_index(name)
                .ok_or_else(|| SimError::MissingPart(name.clone()))?;
            if !self.model.joints[i].locked {
                self.q_bullet[i] = *v;
            }
        }
        self.qd_bullet.iter_mut().for_each(|v| *v = 0.0);
        self.world.set_joints(&self.q_bullet, &self.qd_bullet);
        // Put the pelvis where the scenario says, then lift or lower the
        // robot so the lower sole touches its start height exactly.
        let mut pelvis = self.scenario.start_pelvis();
        let feet = self.scenario.start_feet();
        self.world.set_base(&BaseState {
            pose_world: pelvis,
            linear_velocity_world: Vector3::zeros(),
            angular_velocity_world: Vector3::zeros(),
        });
        let mut lift = f64::NEG_INFINITY;
        for (foot, link) in feet.iter().zip(self.foot_links) {
            let sole = sole_pose(&self.world.link_pose(link), atlas::SOLE_Z_IN_FOOT);
            lift = lift.max(foot.translation.z - sole.translation.z);
        }
        pelvis.translation.z += lift;
        self.world.set_base(&BaseState {
            pose_world: pelvis,
            linear_velocity_world: Vector3::zeros(),
            angular_velocity_world: Vector3::zeros(),
        });
        self.tick = 0;
        self.tau = [0.0; 30];
        self.tau_bullet.iter_mut().for_each(|v| *v = 0.0);
        self.world.set_joint_torques(&self.tau_bullet);
        self.servo.reset();
        let dt = self.settings.world.dt;
        self.sensors = Sensors::new(&self.scenario.sensors, 30, dt, self.scenario.seed);
        self.pelvis_velocity_prev = Vector3::zeros();
        self.fallen = false;
        self.paused = false;
        self.pushes.clear();
        self.push_force = Vector3::zeros();
        self.foot_touching = [false; 2];
        for p in self.scenario.pushes.clone() {
            self.add_push(&p.body, p.force, p.point, PushStart::At(p.time), p.duration)?;
        }
        self.terrain_version += 1;
        self.observe();
        Ok(())
    }

    fn add_push(
        &mut self,
        body: &str,
        force: [f64; 3],
        point: [f64; 3],
        start: PushStart,
        duration: f64,
    ) -> Result<(), SimError> {
        let link = self
            .model
            .link_index(body)
            .ok_or_else(|| SimError::UnknownBody(body.to_string()))?;
        let start_ok = match start {
            PushStart::At(t) => t.is_finite(),
            PushStart::AfterLiftOff { foot, delay } => {
                foot < 2 && delay.is_finite() && delay >= 0.0
            }
        };
        if !duration.is_finite()
            || duration < 0.0
            || !force.iter().chain(&point).all(|v| v.is_finite())
            || !start_ok
        {
            return Err(SimError::BadPush(format!(
                "force {force:?}, point {point:?}, start {start:?}, duration {duration}"
            )));
        }
        let dt = self.settings.world.dt;
        let duration_ticks = (duration / dt).round() as u64;
        let (start_tick, after_lift_off) = match start {
            PushStart::At(t) => ((t / dt).round().max(0.0) as u64, None),
            PushStart::AfterLiftOff { foot, delay } => (
                u64::MAX,
                Some(LiftOffTrigger {
                    foot,
                    delay_ticks: (delay / dt).round() as u64,
                    duration_ticks,
                }),
            ),
        };
        self.pushes.push(Push {
            link,
            force_world: Vector3::from(force),
            point_link: Point3::from(point),
            start_tick,
            end_tick: start_tick.saturating_add(duration_ticks),
            after_lift_off,
        });
        Ok(())
    }

    /// Applies an operator command (SIM_COMMAND).
    pub fn handle_sim_command(&mut self, cmd: &sim_command_t) -> Result<(), SimError> {
        match cmd.command {
            sim_command_t::PUSH => {
                let now = PushStart::At(self.time());
                self.add_push(&cmd.body, cmd.force, cmd.point, now, cmd.duration)
            }
            sim_command_t::PUSH_AT => {
                let start = PushStart::At(self.time().max(cmd.utime as f64 * 1e-6));
                self.add_push(&cmd.body, cmd.force, cmd.point, start, cmd.duration)
            }
            sim_command_t::PUSH_AFTER_LIFT_OFF => {
                let foot = match cmd.foot {
                    sim_command_t::LEFT => 0,
                    sim_command_t::RIGHT => 1,
                    other => return Err(SimError::BadPush(format!("foot {other}"))),
                };
                let start = PushStart::AfterLiftOff {
                    foot,
                    delay: cmd.delay,
                };
                self.add_push(&cmd.body, cmd.force, cmd.point, start, cmd.duration)
            }
            sim_command_t::RESET => self.reset(),
            sim_command_t::PAUSE => {
                self.paused = true;
                self.truth.paused = true;
                Ok(())
            }
            sim_command_t::RESUME => {
                self.paused = false;
                self.truth.paused = false;
                Ok(())
            }
            other => Err(SimError::UnknownCommand(other)),
        }
    }

    pub fn paused(&self) -> bool {
        self.paused
    }

    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Sim time of the current state [s].
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.settings.world.dt
    }

    /// `utime` of the current state [µs of sim time].
    pub fn utime(&self) -> i64 {
        (self.tick as f64 * self.settings.world.dt * 1e6).round() as i64
    }

    /// Physics step [s].
    pub fn dt(&self) -> f64 {
        self.settings.world.dt
    }

    /// TERRAIN_MAP period [s of sim time].
    pub fn map_period(&self) -> f64 {
        self.settings.terrain_map_period
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Checks a joint command before it is used.
    pub fn accept_command(&mut self, cmd: &atlas_command_t) -> Result<(), CommandError> {
        self.servo.accept(cmd, &atlas::JOINT_NAMES)
    }

    /// Bumped on every change of the published terrain (start, reset).
    pub fn terrain_version(&self) -> i64 {
        self.terrain_version
    }

    /// TERRAIN_MAP: the scenario's terrain with its map errors applied.
    pub fn terrain_map(&self) -> terrain_map_t {
        let mut map = scenario::terrain_map::to_terrain_map(
            &self.scenario.published_terrain(),
            self.utime(),
            self.terrain_version,
        );
        map.footholds = match self.scenario.plan.footholds {
            scenario::FootholdPrior::Unknown => terrain_map_t::FOOTHOLDS_UNKNOWN,
            _ => terrain_map_t::FOOTHOLDS_FROM_MAP,
        };
        map
    }

    /// One tick: joint torques from `actuation`, pushes, one physics step,
    /// then new sensor and truth messages. A paused sim does not move. A
    /// command that fails [`Sim::accept_command`] is not used: the tick runs
    /// in safe damping and the error is returned.
    pub fn step(&mut self, actuation: Actuation) -> Result<(), CommandError> {
        if self.paused {
            return Ok(());
        }
        let dt = self.settings.world.dt;
        let mut actuation = actuation;
        let mut result = Ok(());
        if let Actuation::Command(cmd) = actuation {
            if let Err(e) = self.servo.accept(cmd, &atlas::JOINT_NAMES) {
                actuation = Actuation::Damp;
                result = Err(e);
            }
        }
        match actuation {
            Actuation::Command(cmd) => {
                let mut tau = [0.0; 30];
                let fb = JointFeedback {
                    q: &self.q,
                    qd: &self.qd,
                    effort: &self.tau,
                    effort_limit: &self.effort_limit,
                };
                self.servo.torques(cmd, &fb, dt, &mut tau);
                self.tau = tau;
            }
            Actuation::Damp => {
                for k in 0..30 {
                    let l = self.effort_limit[k];
                    self.tau[k] = (-self.settings.safe_damping * self.qd[k]).clamp(-l, l);
                }
            }
        }
        // Motor torque plus the joints' own viscous damping.
        for k in 0..30 {
            self.tau_bullet[self.bullet_of[k]] = self.tau[k] - self.damping[k] * self.qd[k];
        }
        self.world.set_joint_torques(&self.tau_bullet);
        self.push_force = Vector3::zeros();
        for p in &self.pushes {
            if (p.start_tick..p.end_tick).contains(&self.tick) {
                let point = self.world.link_pose(p.link) * p.point_link;
                self.world
                    .add_external_force(p.link, &p.force_world, &point);
                self.push_force += p.force_world;
            }
        }
        let now = self.tick;
        self.pushes
            .retain(|p| p.end_tick > now + 1 || p.start_tick > now);
        self.world.step();
        self.tick += 1;
        self.observe();
        result
    }

    /// Fills `state` and `truth` from the world's current state.
    /// Starts the pushes waiting for a foot whose last contact point went this tick.
    fn start_lift_off_pushes(&mut self) {
        for foot in 0..2 {
            let touching = !self.feet[foot].polygon_sole.is_empty();
            let lift_off = self.foot_touching[foot] && !touching;
            self.foot_touching[foot] = touching;
            if !lift_off {
                continue;
            }
            for p in &mut self.pushes {
                if let Some(trigger) = p.after_lift_off.filter(|t| t.foot == foot) {
                    p.start_tick = self.tick.saturating_add(trigger.delay_ticks);
                    p.end_tick = p.start_tick.saturating_add(trigger.duration_ticks);
                    p.after_lift_off = None;
                }
            }
        }
    }

    fn observe(&mut self) {
        let dt = self.settings.world.dt;
        self.world.joints(&mut self.q_bullet, &mut self.qd_bullet);
        for k in 0..30 {
            self.q[k] = self.q_bullet[self.bullet_of[k]];
            self.qd[k] = self.qd_bullet[self.bullet_of[k]];
        }
        let base = self.world.base();
        let momentum = self.world.momentum();
        let contacts = self.world.contacts();
        for s in 0..2 {
            let foot = self.world.link_pose(self.foot_links[s]);
            self.feet[s].update(
                contacts,
                self.foot_links[s],
                &sole_pose(&foot, atlas::SOLE_Z_IN_FOOT),
            );
        }

        // SIM_TRUTH.
        let utime = self.utime();
        let t = &mut self.truth;
        t.utime = utime;
        t.pelvis_pose = pose_msg(&base.pose_world);
        t.pelvis_twist = twist_t {
            linear_velocity: vec_msg(&base.linear_velocity_world),
            angular_velocity: vec_msg(&base.angular_velocity_world),
        };
        t.com = momentum.com_world.into();
        t.com_velocity = momentum.com_velocity_world.into();
        t.num_joints = 30;
        t.joint_position.clear();
        t.joint_position.extend_from_slice(&self.q);
        t.joint_velocity.clear();
        t.joint_velocity.extend_from_slice(&self.qd);
        t.joint_torque.clear();
        t.joint_torque.extend_from_slice(&self.tau);
        for s in 0..2 {
            let f = &self.feet[s];
            let out: &mut foot_truth_t = &mut t.feet[s];
            out.sole_pose = pose_msg(&f.sole_pose_world);
            out.normal_force = f.normal_force;
            out.vertices.clear();
            out.vertices.extend_from_slice(&f.polygon_sole);
            out.num_vertices = out.vertices.len() as i32;
        }
        // Other contacts, one entry per touching link: force-weighted mean point.
        t.other_contacts.clear();
        let mut touched_fall_link = false;
        for link in -1..self.world.num_links() as i32 {
            if self.foot_links.contains(&link) {
                continue;
            }
            let (mut force, mut point) = (0.0, Vector3::zeros());
            for c in contacts.iter().filter(|c| c.link == link) {
                if c.distance <= TOUCH_DISTANCE && c.normal_force > 0.0 {
                    force += c.normal_force;
                    point += Vector3::from(c.position_world) * c.normal_force;
                }
            }
            if force > 0.0 {
                touched_fall_link |= self.fall_links[(link + 1) as usize];
                let p = point / force;
                t.other_contacts.push(body_contact_t {
                    body: self.link_names[(link + 1) as usize].clone(),
                    position: p.into(),
                    normal_force: force,
                });
            }
        }
        t.num_other_contacts = t.other_contacts.len() as i32;
        let lowest_sole = self.feet[0]
            .sole_pose_world
            .translation
            .z
            .min(self.feet[1].sole_pose_world.translation.z);
        let low = base.pose_world.translation.z - lowest_sole < self.settings.fallen_pelvis_height;
        self.fallen |= low || touched_fall_link;
        t.push_force = self.push_force.into();
        t.fallen = self.fallen;
        t.paused = self.paused;
        t.command_misses = self.command_misses;
        self.start_lift_off_pushes();

        // ATLAS_STATE: the sensors.
        let st = &mut self.state;
        st.utime = utime;
        st.num_joints = 30;
        if st.joint_name.len() != 30 {
            st.joint_name = atlas::JOINT_NAMES.iter().map(|s| s.to_string()).collect();
        }
        st.joint_position.resize(30, 0.0);
        st.joint_velocity.resize(30, 0.0);
        st.joint_effort.resize(30, 0.0);
        let sn = &mut self.sensors;
        sn.joint_position
            .sense(&self.q, &mut sn.rng, &mut st.joint_position);
        sn.joint_velocity
            .sense(&self.qd, &mut sn.rng, &mut st.joint_velocity);
        sn.joint_effort
            .sense(&self.tau, &mut sn.rng, &mut st.joint_effort);
        for s in 0..2 {
            let f = &self.feet[s];
            sn.foot_force[s].sense(
                f.force_sole.as_slice(),
                &mut sn.rng,
                &mut st.foot_wrench[s].force,
            );
            sn.foot_torque[s].sense(
                f.torque_sole.as_slice(),
                &mut sn.rng,
                &mut st.foot_wrench[s].torque,
            );
        }
        // The IMU sits at the pelvis link frame (the URDF has no IMU frame).
        let r = base.pose_world.rotation;
        let accel_world = (base.linear_velocity_world - self.pelvis_velocity_prev) / dt;
        self.pelvis_velocity_prev = base.linear_velocity_world;
        let g = Vector3::from(self.settings.world.gravity);
        let specific_force_imu = r.inverse() * (accel_world - g);
        let omega_imu = r.inverse() * base.angular_velocity_world;
        let mut q4 = [0.0; 4];
        sn.imu_orientation_delay
            .sense(&[r.w, r.i, r.j, r.k], &mut sn.rng, &mut q4);
        let delayed =
            UnitQuaternion::new_normalize(nalgebra::Quaternion::new(q4[0], q4[1], q4[2], q4[3]));
        let mut out3 = [0.0; 3];
        sn.imu_orientation.sense(&[0.0; 3], &mut sn.rng, &mut out3);
        let noisy = delayed * UnitQuaternion::from_scaled_axis(Vector3::from(out3));
        st.imu.orientation = quat_msg(&noisy);
        sn.imu_angular_velocity.sense(
            omega_imu.as_slice(),
            &mut sn.rng,
            &mut st.imu.angular_velocity,
        );
        sn.imu_linear_acceleration.sense(
            specific_force_imu.as_slice(),
            &mut sn.rng,
            &mut st.imu.linear_acceleration,
        );
    }
}
