//! The controller's pure step: robot state in, joint command and status out, no sockets.
//!
//! Per tick: the model pass, the walking state machine, foothold estimation, the ICP
//! feedback law, the whole-body QP and inverse dynamics. A failed or non-finite tick
//! never reaches the robot: the last good command is held for a few ticks, then the
//! controller drops to safe damping (DESIGN §4).

// Per-foot loops index several parallel [left, right] arrays at once.
#![allow(clippy::needless_range_loop)]

use crate::balance::cmp_law::{CmpLaw, CmpLawInput, CmpLawSettings};
use crate::balance::com_height::{ComHeight, ComHeightSettings};
use crate::balance::leg_stretch::{com_height_cap, SupportLeg};
use crate::balance::lunging::{Lunging, LungingSettings};
use crate::foothold::landing::{expected_at_landing, partial_at_landing};
use crate::foothold::{FootMeasurement, FootholdEstimator, FootholdEstimatorSettings};
use crate::polygon::{ConvexPolygon, MAX_VERTICES};
use crate::robot_state::RobotState;
use crate::walking::{
    check_plan, FootSense, FootholdKind, Footstep, Phase, PlanCheckSettings, PlanRejection, Side,
    Walking, WalkingOutput, WalkingSettings,
};
use crate::wbc::{MomentumWeight, WbcError, WbcSettings};
use crate::whole_body::{Kinematics, WholeBodyController, WholeBodyDesired, WholeBodyGains};
use model::atlas::NUM_JOINTS;
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector2, Vector3};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafetySettings {
    /// Ticks a failed solve may hold the last good command before safe damping.
    pub hold_ticks: u32,
    /// Safe damping gain per joint, as a fraction of its effort limit [N m s/rad per N m].
    pub damping_per_effort: f64,
    /// A measured CoM this far below its nominal height means a fall: stop walking [m].
    pub fall_height_drop: f64,
    /// Fraction of the ankle effort limits the contact forces may ask for.
    pub ankle_torque_margin: f64,
    /// Which support feet the QP keeps within their ankles' effort limits (rows on ρ
    /// bounding the contact moments about the ankle); without, only the contact points
    /// and the CMP's support are clipped to what the measured F_z allows, which a
    /// sideways force misses. On every foot the flat main walk fell in 3 of 5 runs at a
    /// fraction of 0.85 and 1 of 6 at 1.0 (the stance ankle roll held at its bound
    /// through a swing while the ICP ran off sideways), against none of 30 without. On
    /// lines and points only (the default): off, a `random-lines` stance ankle roll
    /// saturated at 45 N m on a line 2 cm beside the ankle and the foot rolled 38° onto
    /// the block's face; seeds 1 to 40 walked 34/40 in each of two sets with the rows,
    /// 31/40 in each of two without.
    pub ankle_torque_in_qp: AnkleTorqueRows,
    /// Fraction of the ankle effort limits those rows allow.
    pub ankle_torque_qp_fraction: f64,
}

impl Default for SafetySettings {
    fn default() -> Self {
        Self {
            hold_ticks: 20,
            damping_per_effort: 0.1,
            fall_height_drop: 0.35,
            ankle_torque_margin: 0.85,
            ankle_torque_in_qp: AnkleTorqueRows::OnHinges,
            ankle_torque_qp_fraction: 1.0,
        }
    }
}

/// Where the QP bounds a foot's contact moments about its ankle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnkleTorqueRows {
    Off,
    /// A foot on a line or a point, where a sideways force loads the ankle roll most.
    OnHinges,
    Always,
}

/// Everything tunable, from defaults with named overrides (TOML through serde).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerSettings {
    pub wbc: WbcSettings,
    pub gains: WholeBodyGains,
    pub walking: WalkingSettings,
    pub cmp: CmpLawSettings,
    pub lunging: LungingSettings,
    pub plan_check: PlanCheckSettings,
    pub safety: SafetySettings,
}

impl ControllerSettings {
    /// Every number in the settings is a gain, weight, time, length or force: finite and
    /// not negative. The first one that is not, by its TOML path.
    pub fn check(&self) -> Result<(), String> {
        fn walk(path: &str, v: &toml::Value) -> Result<(), String> {
            match v {
                toml::Value::Float(x) if !(x.is_finite() && *x >= 0.0) => Err(format!(
                    "`{path}` is {x}: it must be finite and not negative"
                )),
                toml::Value::Integer(i) if *i < 0 => {
                    Err(format!("`{path}` is {i}: it must not be negative"))
                }
                toml::Value::Table(t) => t.iter().try_for_each(|(k, v)| {
                    let sub = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(&sub, v)
                }),
                toml::Value::Array(a) => a
                    .iter()
                    .enumerate()
                    .try_for_each(|(i, v)| walk(&format!("{path}[{i}]"), v)),
                _ => Ok(()),
            }
        }
        let value = toml::Value::try_from(self).map_err(|e| format!("settings: {e}"))?;
        walk("", &value)
    }
}

impl Default for ControllerSettings {
    fn default() -> Self {
        Self {
            // DESIGN's 0.5 left the swing foot 8° short of its yaw when turning in place
            // in our sim (the pelvis and chest objectives win); 5 lands it within 1-3°.
            wbc: WbcSettings {
                swing_foot_angular_weight: 5.0,
                ..WbcSettings::default()
            },
            gains: WholeBodyGains::default(),
            walking: WalkingSettings::default(),
            cmp: CmpLawSettings::default(),
            lunging: LungingSettings::default(),
            plan_check: PlanCheckSettings::default(),
            safety: SafetySettings::default(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The QP drives the robot.
    Active,
    /// The last solve failed: holding the last good command.
    Hold,
    /// Joint damping only, until inputs are good again and the robot is re-initialised.
    SafeDamping,
}

/// The command for the 30 joints, before it becomes an ATLAS_COMMAND.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointCommand {
    pub effort: [f64; NUM_JOINTS],
    pub velocity: [f64; NUM_JOINTS],
    pub k_qd_p: [f64; NUM_JOINTS],
    /// Whether `effort` is applied (ff_f_d = 1) or not (damping mode).
    pub feed_forward: bool,
}

impl JointCommand {
    pub fn damping(gains: &[f64; NUM_JOINTS]) -> Self {
        Self {
            effort: [0.0; NUM_JOINTS],
            velocity: [0.0; NUM_JOINTS],
            k_qd_p: *gains,
            feed_forward: false,
        }
    }

    pub fn is_finite(&self) -> bool {
        self.effort
            .iter()
            .chain(self.velocity.iter())
            .chain(self.k_qd_p.iter())
            .all(|v| v.is_finite())
    }
}

/// Event counters, reported in CONTROLLER_STATUS.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    pub ticks: i64,
    pub qp_failures: i64,
    /// Ticks the reduced QP path could not solve and the full problem did.
    pub qp_full_problem_ticks: i64,
    pub nonfinite_rejected: i64,
    pub stale_state_events: i64,
    pub safe_mode_entries: i64,
    pub plans_accepted: i64,
    pub plans_rejected: i64,
}

/// What one tick produced, for the status message and the tests.
#[derive(Clone, Copy, Debug, Default)]
pub struct TickReport {
    pub icp: Vector2<f64>,
    pub icp_desired: Vector2<f64>,
    pub cmp_desired: Vector2<f64>,
    pub cmp_qp: Vector2<f64>,
    pub cop_world: Vector2<f64>,
    /// The CoP the QP's contact forces put on the ground (world x, y).
    pub cop_qp_world: Vector2<f64>,
    pub com: Vector3<f64>,
    pub com_velocity: Vector3<f64>,
    pub qp_ok: bool,
    pub qp_iterations: u32,
    pub qp_solve_us: f64,
    pub qp_full_problem: bool,
    pub lunging: bool,
    pub momentum_weight: [f64; 3],
    pub cop_desired_sole: [Option<Vector2<f64>>; 2],
    /// Measured normal force [N] and CoP (sole frame) of each foot.
    pub foot_fz: [f64; 2],
    pub foot_cop_sole: [Option<Vector2<f64>>; 2],
}

pub struct ControllerCore {
    pub settings: ControllerSettings,
    whole_body: WholeBodyController,
    cmp_law: CmpLaw,
    lunging: Lunging,
    /// Lunging on a line or point stance, after a push (see `hinge_push_icp_error`).
    pushed_on_hinge: bool,
    /// When each foot last landed on a line or a point.
    hinge_landing_time: [Option<f64>; 2],
    walking: Option<Walking>,
    footholds: [FootholdEstimator; 2],
    full_sole: ConvexPolygon,
    /// The sole the planner cuts partial footholds from (the main box).
    plan_sole: ConvexPolygon,
    com_height: ComHeight,
    yaw: f64,
    mode: Mode,
    failed_ticks: u32,
    last_good: Option<JointCommand>,
    damping: [f64; NUM_JOINTS],
    cop_desired_last: [Vector2<f64>; 2],
    kinematics: Option<Kinematics>,
    last_output: Option<WalkingOutput>,
    pub counters: Counters,
    pub last_rejection: String,
    pub last_error: String,
    pub report: TickReport,
    plan_id: i64,
    last_time: f64,
    /// The ankles' effort limits [pitch (aky), roll (akx)] [N m].
    ankle_effort: [f64; 2],
    /// A support leg's length with its knee at `walking.com_height_min_knee` [m].
    leg_length_max: Option<f64>,
    /// FOOTHOLD_DEBUG set: print the joints whose torques saturate.
    debug_saturation: bool,
}

/// The part of `foothold` (sole frame, origin under the ankle) where a CoP carrying `fz`
/// stays within the ankle's torque limits: |cop_x| fz ≤ τ_aky and |cop_y| fz ≤ τ_akx.
/// The QP does not see joint torque limits, so its contact points must not ask for more.
fn ankle_feasible(foothold: &ConvexPolygon, fz: f64, limits: &[f64; 2]) -> ConvexPolygon {
    let fz = fz.max(1.0);
    let p = foothold.clipped_to_box(limits[0] / fz, limits[1] / fz);
    if p.is_empty() {
        *foothold
    } else {
        p
    }
}

/// The hull, world x, y, of the usable footholds (sole frame) of the feet in contact.
fn feasible_support(
    usable: &[ConvexPolygon; 2],
    sole_pose: &[Isometry3<f64>; 2],
    in_contact: &[bool; 2],
) -> ConvexPolygon {
    let mut pts = [Vector2::zeros(); MAX_VERTICES];
    let mut n = 0;
    for side in 0..2 {
        if !in_contact[side] {
            continue;
        }
        for p in usable[side].vertices() {
            if n < pts.len() {
                pts[n] = (sole_pose[side] * Point3::new(p.x, p.y, 0.0)).coords.xy();
                n += 1;
            }
        }
    }
    ConvexPolygon::hull(&pts[..n])
}

fn yaw_of(p: &Isometry3<f64>) -> f64 {
    p.rotation.euler_angles().2
}

fn mean_yaw(a: f64, b: f64) -> f64 {
    let d = (b - a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
        - std::f64::consts::PI;
    a + d / 2.0
}

impl ControllerCore {
    pub fn new(settings: ControllerSettings) -> Result<Self, WbcError> {
        let whole_body = WholeBodyController::new(settings.gains.clone(), settings.wbc.clone())?;
        let mut damping = [0.0; NUM_JOINTS];
        for (d, e) in damping.iter_mut().zip(whole_body.effort_limits()) {
            *d = settings.safety.damping_per_effort * e;
        }
        let sole = crate::sole::full_sole();
        let effort_of = |name: &str| {
            let j = model::atlas::JOINT_NAMES
                .iter()
                .position(|n| *n == name)
                .unwrap_or(0);
            whole_body.effort_limits()[j]
        };
        let ankle_effort = [effort_of("l_leg_aky"), effort_of("l_leg_akx")];
        let leg_length_max = settings
            .walking
            .com_height_leg_cap
            .then(|| whole_body.leg_length_at_knee(settings.walking.com_height_min_knee));
        Ok(Self {
            cmp_law: CmpLaw::new(settings.cmp),
            lunging: Lunging::new(settings.lunging),
            pushed_on_hinge: false,
            hinge_landing_time: [None; 2],
            whole_body,
            walking: None,
            // An unknown foothold starts from the QP's four points: the main box's wider
            // front corners made `lines-unknown` fall (3/8, README). One that nothing
            // rotated on ends as what a flat foot bears on, the main box, as a planned
            // full foothold is; the four points' toe reaches the toe box, which bears only
            // once the foot pitches, and left such footholds 23 cm² short.
            footholds: [0, 1].map(|_| {
                FootholdEstimator::new(FootholdEstimatorSettings::default(), sole)
                    .with_flat_sole(crate::sole::main_box_sole())
            }),
            full_sole: sole,
            plan_sole: crate::sole::main_box_sole(),
            com_height: ComHeight::new(0.0, 0.0, 0.0),
            yaw: 0.0,
            mode: Mode::Active,
            failed_ticks: 0,
            last_good: None,
            damping,
            cop_desired_last: [Vector2::zeros(); 2],
            kinematics: None,
            last_output: None,
            counters: Counters::default(),
            last_rejection: String::new(),
            last_error: String::new(),
            report: TickReport::default(),
            plan_id: 0,
            last_time: f64::NAN,
            ankle_effort,
            leg_length_max,
            debug_saturation: std::env::var_os("FOOTHOLD_DEBUG").is_some(),
            settings,
        })
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }

    pub fn walking(&self) -> Option<&Walking> {
        self.walking.as_ref()
    }

    pub fn footholds(&self) -> &[FootholdEstimator; 2] {
        &self.footholds
    }

    pub fn kinematics(&self) -> Option<&Kinematics> {
        self.kinematics.as_ref()
    }

    pub fn last_walking_output(&self) -> Option<&WalkingOutput> {
        self.last_output.as_ref()
    }

    pub fn plan_id(&self) -> i64 {
        self.plan_id
    }

    pub fn damping_command(&self) -> JointCommand {
        JointCommand::damping(&self.damping)
    }

    /// Inputs stopped or became unusable: go to safe damping now.
    pub fn enter_safe_mode(&mut self, reason: &str, stale: bool) {
        if stale {
            self.counters.stale_state_events += 1;
        }
        if self.mode != Mode::SafeDamping {
            self.counters.safe_mode_entries += 1;
            self.mode = Mode::SafeDamping;
        }
        // Torques from before the inputs stopped are no longer worth holding.
        self.last_good = None;
        self.last_error = reason.to_string();
    }

    /// Check a committed plan against the current stance, and start walking it.
    pub fn commit_plan(
        &mut self,
        plan_id: i64,
        plan_time: f64,
        start_feet: &[Isometry3<f64>; 2],
        steps: Vec<Footstep>,
    ) -> Result<(), PlanRejection> {
        let result = self.try_commit(plan_time, start_feet, steps);
        match &result {
            Ok(()) => {
                self.counters.plans_accepted += 1;
                self.plan_id = plan_id;
                self.last_rejection.clear();
            }
            Err(e) => {
                self.counters.plans_rejected += 1;
                self.last_rejection = e.to_string();
            }
        }
        result
    }

    fn try_commit(
        &mut self,
        plan_time: f64,
        start_feet: &[Isometry3<f64>; 2],
        steps: Vec<Footstep>,
    ) -> Result<(), PlanRejection> {
        if self.mode != Mode::Active {
            return Err(PlanRejection::Busy("in a safe mode"));
        }
        let (Some(kin), Some(walking)) = (self.kinematics, self.walking.as_mut()) else {
            return Err(PlanRejection::Busy("no robot state yet"));
        };
        if !walking.is_standing() {
            return Err(PlanRejection::Busy("walking"));
        }
        let age = self.last_time - plan_time;
        check_plan(
            &self.settings.plan_check,
            age,
            start_feet,
            &kin.sole_pose,
            &steps,
        )?;
        walking.start_plan(steps, self.last_time);
        Ok(())
    }

    pub fn stop_walking(&mut self) {
        if let Some(w) = self.walking.as_mut() {
            w.request_stop();
        }
    }

    /// One control tick.
    pub fn step(&mut self, state: &RobotState) -> JointCommand {
        self.counters.ticks += 1;
        self.last_time = state.time;
        if self.mode == Mode::SafeDamping {
            // Recover only by re-initialising from the measured state: stand where we are.
            // The mode stays until a tick succeeds, so a run of failures is one entry.
            self.walking = None;
            self.whole_body.reset_integrators(state);
        }
        match self.active_tick(state) {
            Ok(cmd) if cmd.is_finite() => {
                self.failed_ticks = 0;
                if self.report.qp_full_problem {
                    self.counters.qp_full_problem_ticks += 1;
                }
                self.mode = Mode::Active;
                self.last_good = Some(cmd);
                self.report.qp_ok = true;
                cmd
            }
            Ok(_) => {
                self.counters.nonfinite_rejected += 1;
                self.fail("non-finite command rejected".into())
            }
            Err(e) => {
                self.counters.qp_failures += 1;
                self.fail(e.to_string())
            }
        }
    }

    fn fail(&mut self, reason: String) -> JointCommand {
        self.report.qp_ok = false;
        self.last_error = reason;
        self.failed_ticks += 1;
        match self.last_good {
            Some(cmd) if self.failed_ticks <= self.settings.safety.hold_ticks => {
                self.mode = Mode::Hold;
                cmd
            }
            _ => {
                if self.mode != Mode::SafeDamping {
                    self.counters.safe_mode_entries += 1;
                }
                self.mode = Mode::SafeDamping;
                self.damping_command()
            }
        }
    }

    fn active_tick(&mut self, state: &RobotState) -> Result<JointCommand, WbcError> {
        let kin = self.whole_body.update_kinematics(state)?;
        self.kinematics = Some(kin);
        let time = state.time;
        let feet = [
            FootSense {
                sole_pose: kin.sole_pose[0],
                fz: state.feet[0].fz,
                exploring: self.footholds[0].is_exploring(),
            },
            FootSense {
                sole_pose: kin.sole_pose[1],
                fz: state.feet[1].fz,
                exploring: self.footholds[1].is_exploring(),
            },
        ];
        if self.walking.is_none() {
            let feet_z = 0.5 * (kin.sole_pose[0].translation.z + kin.sole_pose[1].translation.z);
            self.com_height =
                ComHeight::new(kin.com.z, feet_z, self.settings.walking.com_height_drop);
            self.yaw = mean_yaw(yaw_of(&kin.sole_pose[0]), yaw_of(&kin.sole_pose[1]));
            for f in self.footholds.iter_mut() {
                f.touchdown(time, None, false);
            }
            let mut walking_settings = self.settings.walking;
            if walking_settings.cmp_ankle_box.is_none() {
                let weight = kin.mass * 9.81;
                let [pitch, roll] = self
                    .ankle_effort
                    .map(|e| e * self.settings.safety.ankle_torque_margin);
                walking_settings.cmp_ankle_box = Some([pitch / weight, roll / weight]);
            }
            self.walking = Some(Walking::new(
                walking_settings,
                &feet,
                [self.full_sole, self.full_sole],
                time,
            ));
        }
        let walking = self.walking.as_mut().expect("initialised above");
        let omega0 = self.settings.walking.omega0;
        let icp = kin.com.xy() + kin.com_velocity.xy() / omega0;
        let out = walking.step(time, &feet, Some(icp));
        if let Some(step) = out.touchdown {
            // The terrain stays put when a foot lands off its plan: `random-lines` seed 8
            // landed 2.4 cm short of a platform edge, and with the plan's edge kept in the
            // sole frame its CoP went over the gap until the heel dropped.
            let landed_pose = &kin.sole_pose[step.side.index()];
            let landed = match step.foothold_kind {
                FootholdKind::Partial => partial_at_landing(
                    &step.foothold,
                    &step.sole_pose,
                    landed_pose,
                    &self.plan_sole,
                ),
                k if k.is_partial() => expected_at_landing(
                    &step.foothold,
                    &step.sole_pose,
                    landed_pose,
                    &self.full_sole,
                ),
                _ => step.foothold,
            };
            let expected = (!landed.is_empty()).then_some((&landed, step.foothold_kind));
            let explore = step.explore && self.settings.walking.explore_footholds;
            self.footholds[step.side.index()].touchdown(time, expected, explore);
            self.hinge_landing_time[step.side.index()] =
                step.foothold_kind.is_hinge().then_some(time);
        }
        // Foothold estimation on the feet in contact.
        let dt = self.settings.wbc.dt;
        for side in 0..2 {
            if !out.in_contact[side] {
                continue;
            }
            let Some(cop) = state.feet[side].cop_sole else {
                continue;
            };
            let m = FootMeasurement {
                cop_sole: cop,
                fz: state.feet[side].fz,
                omega_world: kin.sole_angular_velocity[side],
                sole_orientation: kin.sole_pose[side].rotation,
                ground_normal_world: Vector3::z(),
            };
            let u = self.footholds[side].update(time, dt, &m, &self.cop_desired_last[side]);
            let estimate = &self.footholds[side];
            if u.cropped || estimate.foothold() != &walking.footholds()[side] {
                walking.set_foothold(
                    Side::from_index(side),
                    *estimate.foothold(),
                    estimate.kind(),
                );
            }
            self.report.cop_desired_sole[side] = u.cop_desired;
        }
        // What the feet can carry within the ankle torque limits: the QP's contact
        // points, and the support the CMP is kept in.
        let ankle_limits = self
            .ankle_effort
            .map(|e| e * self.settings.safety.ankle_torque_margin);
        let usable = [0, 1].map(|side| {
            ankle_feasible(
                self.footholds[side].foothold(),
                state.feet[side].fz,
                &ankle_limits,
            )
        });
        let contact_points = usable.map(|u| crate::foothold::contact_points::contact_points(&u));
        let support = feasible_support(&usable, &kin.sole_pose, &out.in_contact);
        // ICP feedback, lunging when the ICP leaves the safe area.
        let single_support = out.in_contact != [true, true];
        let safe = self
            .lunging
            .safe_area(&support, &out.next_foothold, single_support);
        // A foot in contact on a line or a point cannot hold the foot's roll: it is held
        // flat, and the torso may turn more (see below).
        let on_hinge =
            [0, 1].map(|side| out.in_contact[side] && self.footholds[side].kind().is_hinge());
        // No lunging (momentum weight high, CMP off the support) in single support on a
        // line or a point, unless pushed (`hinge_push_icp_error`): with it, 7 of 18 runs walked `lines` end to end; without it in
        // single support, 8 of 12 (the partial_footholds benchmark). In double support it
        // stays: the explore hold on two edges needed it to catch the ICP at the thin
        // support's edge (without it 2 of 6 runs of the edge-walking test passed, with it
        // 10 of 10).
        let on_a_hinge = on_hinge.iter().any(|h| *h);
        let hinge_stance = single_support && on_a_hinge;
        let pushed = (icp - out.icp.icp).norm() > self.settings.lunging.hinge_push_icp_error;
        self.pushed_on_hinge =
            hinge_stance && (pushed || self.pushed_on_hinge && self.lunging.is_active());
        let landing = self
            .hinge_landing_time
            .iter()
            .flatten()
            .any(|t0| time - t0 < self.settings.lunging.hinge_landing_pause);
        let lunge_allowed = (!hinge_stance || self.pushed_on_hinge) && !landing;
        // Pushed there it lunges at once, though the ICP may still be between the feet:
        // it would leave the safe area only as the next foot landed, too late for the
        // next line to hold it (`lines`, 150 N: the walk went on in 3 of 8 pushed runs
        // lunging at the landing, in 10 of 12 lunging at the push).
        let lunging = self.lunging.update(time, &icp, &safe, self.pushed_on_hinge) && lunge_allowed;
        let cmp = self.cmp_law.evaluate(&CmpLawInput {
            icp,
            icp_desired: out.icp.icp,
            icp_velocity_desired: out.icp.icp_velocity,
            com: kin.com,
            omega0,
            mass: kin.mass,
            gravity: 9.81,
            motion_direction: out.motion_direction,
            support: &support,
            lunging,
            hinge_stance,
        });
        if matches!(out.phase, Phase::Standing) {
            self.yaw = mean_yaw(yaw_of(&walking.planted()[0]), yaw_of(&walking.planted()[1]));
        } else if let Some((side, s)) = out.swing {
            let stance = walking.planted()[side.other().index()];
            self.yaw = mean_yaw(yaw_of(&stance), s.orientation.euler_angles().2);
        }
        let mut cop_desired = [None; 2];
        for side in 0..2 {
            cop_desired[side] = self.report.cop_desired_sole[side];
            if out.phase != Phase::Standing && !self.footholds[side].is_exploring() {
                cop_desired[side] = None;
            }
        }
        // So is a foot cut at a line of rotation this support phase: its CoP is at the new
        // edge (paper §IV: foot flat near a foothold edge), and unheld it rolled on about it
        // (40° onto a block's face on `lines-unknown`). And so is a foot still exploring a
        // foothold nobody knew: it may be on an edge (it rolled 23° before the first crop).
        let unsure = [0, 1].map(|side| {
            let f = &self.footholds[side];
            out.in_contact[side]
                && (f.crops() > 0 || f.is_exploring() && f.kind() == FootholdKind::Unknown)
        });
        let foot_flat = [0, 1].map(|side| {
            (on_hinge[side] || unsure[side]).then(|| {
                UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_of(&walking.planted()[side]))
            })
        });
        let support_z = (0..2)
            .filter(|&side| out.in_contact[side])
            .map(|side| kin.sole_pose[side].translation.z)
            .fold(None, |range: Option<(f64, f64)>, z| {
                Some(range.map_or((z, z), |(lo, hi)| (lo.min(z), hi.max(z))))
            });
        // The reserve: kept on every walk, flat walks fell (6 of 6 runs) with the trailing
        // leg stretched straight behind on 0.38 m steps; kept only while a step up was
        // among the next two steps, `random-lines` fell sooner (3 to 11 of 21 to 24
        // steps); kept while any support foot was on the start platform, the pushed walks
        // on `lines` recovered less often (5 of 10, against 8 of 8 without the reserve
        // and 7 of 8 with it ending once a foot stands higher).
        let w = &self.settings.walking;
        // The swing leg counts with its ankle where it lands: reaching a long step at the
        // standing height, it arrived straight and stayed locked there once loaded. The
        // cap holds only while a foot in contact or landing has a partial foothold: on
        // full footholds, as in the flat main walk, it lowered the CoM 5 to 18 cm in the
        // weight shifts, and 9 of 10 walks fell (5 of 5 walked without it).
        let lead = icp - kin.com.xy();
        let lead = Vector3::new(lead.x, lead.y, 0.0);
        let landing_step = match out.phase {
            Phase::Swing { step } => Some(&walking.steps()[step]),
            _ => None,
        };
        let on_partial_footholds = landing_step.is_some_and(|s| s.foothold_kind.is_partial())
            || (0..2).any(|side| out.in_contact[side] && self.footholds[side].kind().is_partial());
        let landing_leg = landing_step.map(|step| {
            let side = step.side.index();
            let ankle_in_sole = Point3::from(self.whole_body.ankle_in_sole(side));
            SupportLeg {
                hip: kin.hip[side] + lead,
                ankle: (step.sole_pose * ankle_in_sole).coords,
            }
        });
        let support_legs = (0..2)
            .filter(|&side| out.in_contact[side])
            .map(|side| SupportLeg {
                hip: kin.hip[side] + lead,
                ankle: kin.ankle[side],
            })
            .chain(landing_leg);
        let leg_cap = self
            .leg_length_max
            .filter(|_| on_partial_footholds)
            .and_then(|l| com_height_cap(kin.com.z, support_legs, l));
        let com_height = self.com_height.update(
            dt,
            support_z,
            walking.steps().iter().map(|s| s.sole_pose.translation.z),
            leg_cap,
            &ComHeightSettings {
                reserve: w.com_height_reserve,
                step_up: w.com_height_step_up,
                time_constant: w.com_height_time_constant,
                rise_time_constant: w.com_height_rise_time_constant,
            },
        );
        let desired = WholeBodyDesired {
            in_contact: out.in_contact,
            contact_points_sole: contact_points,
            cop_desired_sole: cop_desired,
            foot_flat,
            on_point: (0..2).any(|side| {
                out.in_contact[side] && self.footholds[side].kind() == FootholdKind::Point
            }),
            swing: out.swing,
            swing_lands_on_hinge: match out.phase {
                Phase::Swing { step } => walking.steps()[step].foothold_kind.is_hinge(),
                _ => false,
            },
            momentum_rate_xy: cmp.linear_momentum_rate.xy(),
            momentum_weight: if lunging {
                MomentumWeight::High
            } else {
                MomentumWeight::Normal
            },
            com_height,
            yaw: self.yaw,
            ankle_torque_limits: {
                let s = &self.settings.safety;
                let limits = self.ankle_effort.map(|e| e * s.ankle_torque_qp_fraction);
                [0, 1].map(|side| {
                    let on = match s.ankle_torque_in_qp {
                        AnkleTorqueRows::Off => false,
                        AnkleTorqueRows::OnHinges => on_hinge[side],
                        AnkleTorqueRows::Always => true,
                    };
                    on.then_some(limits)
                })
            },
        };
        let wb = self.whole_body.solve(state, &desired)?;
        if wb.saturated != 0 && self.debug_saturation {
            let names: Vec<String> = (0..NUM_JOINTS)
                .filter(|j| wb.saturated & (1 << j) != 0)
                .map(|j| {
                    format!(
                        "{} {:.0}",
                        model::atlas::JOINT_NAMES[j],
                        wb.tau_requested[j]
                    )
                })
                .collect();
            eprintln!(
                "t={:.3} saturated: {:?} cop_qp {:?} fz_qp {:?} fz_meas [{:.0}, {:.0}]",
                time, names, wb.cop_qp_sole, wb.normal_force_qp, state.feet[0].fz, state.feet[1].fz
            );
        }
        for side in 0..2 {
            self.cop_desired_last[side] = cop_desired[side]
                .or(wb.cop_qp_sole[side])
                .unwrap_or_default();
        }
        let mut cop_world = Vector2::zeros();
        let mut fz = 0.0;
        for side in 0..2 {
            if let Some(c) = state.feet[side].cop_sole {
                let p = kin.sole_pose[side] * nalgebra::Point3::new(c.x, c.y, 0.0);
                cop_world += p.coords.xy() * state.feet[side].fz;
                fz += state.feet[side].fz;
            }
        }
        let mut cop_qp = Vector2::zeros();
        let mut fz_qp = 0.0;
        for side in 0..2 {
            if let Some(c) = wb.cop_qp_sole[side] {
                let p = kin.sole_pose[side] * nalgebra::Point3::new(c.x, c.y, 0.0);
                cop_qp += p.coords.xy() * wb.normal_force_qp[side];
                fz_qp += wb.normal_force_qp[side];
            }
        }
        self.report = TickReport {
            cop_qp_world: if fz_qp > 0.0 {
                cop_qp / fz_qp
            } else {
                Vector2::zeros()
            },
            icp,
            icp_desired: out.icp.icp,
            cmp_desired: cmp.cmp_desired,
            cmp_qp: wb.cmp_qp,
            cop_world: if fz > 0.0 {
                cop_world / fz
            } else {
                Vector2::zeros()
            },
            com: kin.com,
            com_velocity: kin.com_velocity,
            qp_ok: true,
            qp_iterations: wb.qp_iterations,
            qp_solve_us: wb.qp_solve_us,
            qp_full_problem: wb.qp_full_problem,
            lunging,
            momentum_weight: if lunging {
                self.settings.wbc.momentum_weight_high
            } else {
                self.settings.wbc.momentum_weight
            },
            cop_desired_sole: cop_desired,
            foot_fz: [state.feet[0].fz, state.feet[1].fz],
            foot_cop_sole: [state.feet[0].cop_sole, state.feet[1].cop_sole],
        };
        self.last_output = Some(out);
        Ok(JointCommand {
            effort: wb.tau_joints,
            velocity: wb.qd_desired,
            k_qd_p: wb.velocity_gain,
            feed_forward: true,
        })
    }

    /// Footholds the controller currently uses, sole frame, with their plan kind.
    pub fn foothold_kind(&self, side: Side) -> FootholdKind {
        self.footholds[side.index()].kind()
    }
}
