//! The walking state machine: standing, transfer, swing, to-standing (DESIGN §4).
//!
//! It decides which feet are in contact, where the swing foot goes, and the ICP
//! reference. The ICP reference is planned at the start of every transfer through the
//! CMP path over the next few footholds (constant CMP on the stance foothold in single
//! support, a straight move between feet in transfer), ending at rest between the feet.

// Per-foot loops index several parallel [left, right] arrays at once.
#![allow(clippy::needless_range_loop)]

use super::footstep::{FootholdKind, Footstep, Side};
use super::swing::{SwingSample, SwingTrajectory, STEP_HEIGHT_THRESHOLD};
use crate::balance::icp_plan::{CmpSegment, IcpPlan, IcpReference, MAX_SEGMENTS};
use crate::polygon::{ConvexPolygon, MAX_VERTICES};
use nalgebra::{Isometry3, Point3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// The most a replanned ICP reference's first CMP point moves to start where the old
/// reference was [m].
const MAX_CONTINUITY_SHIFT: f64 = 0.1;

/// Feet turned less than this from each other count as side by side for a stop [rad].
const SQUARE_UP_YAW_TOLERANCE: f64 = 0.2;

/// A planned line within this angle [rad] and distance [m] of a line found off the map
/// is taken to be the same edge, off by as much.
const EDGE_AHEAD_MAX_ANGLE: f64 = 0.15;
const EDGE_AHEAD_MAX_DISTANCE: f64 = 0.05;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WalkingSettings {
    /// LIPM pendulum constant ω0 = sqrt(g / z) [1/s]; IHMC used ~3.0 in sim.
    pub omega0: f64,
    /// Time to bring the CMP back between the feet after the last step [s]. Short, so
    /// the CoM is already moving over the last step while its foot reaches for the
    /// ground (0.3 m steps are near the leg's reach with the CMP under the ankle).
    pub final_transfer_time: f64,
    /// Normal force that means a foot has landed [N].
    pub touchdown_force: f64,
    /// Fraction of the swing after which a contact counts as touchdown.
    pub touchdown_min_phase: f64,
    /// After the planned swing time the foot keeps descending this fast [m/s]...
    pub overrun_descent_speed: f64,
    /// ...for at most this long before the step is taken as landed [s].
    pub max_swing_overrun: f64,
    /// Steps the ICP plan looks ahead.
    pub lookahead_steps: usize,
    /// Half extents (x, y) of the box around the ankle (the sole origin) where a foot
    /// carrying the whole weight stays within its ankle torque limits [m]. A foot's
    /// planned CMP is the centroid of its foothold within this box. `None`: the
    /// controller derives it from the model's limits and mass.
    pub cmp_ankle_box: Option<[f64; 2]>,
    /// After a stop, and into the hold of an exploring touchdown, how far beyond the ICP
    /// (away from where it comes to rest) the CMP starts on the way back [m].
    pub stop_cmp_lead: f64,
    /// Upper bound of that way back [s].
    pub max_stop_transfer_time: f64,
    /// A stop on full footholds ends at the next touchdown with one more step, unless
    /// the feet are already side by side (within `square_up_tolerance` [m] and
    /// `SQUARE_UP_YAW_TOLERANCE`, `square_up_width` [m] apart): the trailing foot comes
    /// beside the other, and the robot stands there. A stop during a weight shift lets
    /// its step be taken first: the ICP is already on its way to that foot. Standing in
    /// a 0.4 m stride instead, the CoM ran on over the front foot, the trailing knee
    /// locked straight and its unloaded foot slid and rolled; squaring up late in a
    /// weight shift let the ICP run past the stance foot.
    pub square_up_width: f64,
    pub square_up_tolerance: f64,
    /// Off: a stop stands in the first double support that holds the ICP, as on lines,
    /// without the square-up (for a robot whose ankles can stop a full stride).
    pub square_up_on_stop: bool,
    /// Where the feet cannot square up (a line or point foothold), a stop is honoured at
    /// the first double support whose ankle-feasible support holds the ICP at least this
    /// far inside [m]; until then the plan goes on.
    pub stop_capture_margin: f64,
    /// Explore the footholds of steps that ask for it (off: an ablation; steps are then
    /// walked on their expected footholds as planned).
    pub explore_footholds: bool,
    /// While a new foothold is explored (DESIGN §4: "keep the weight on the stance foot
    /// and explore before shifting"), the CMP holds this fraction of the way from the
    /// trailing foot to the new one, so the new foot carries part of the weight and
    /// rotates when its CoP is asked past an edge.
    pub explore_load_fraction: f64,
    /// The exploration hold lasts at least this long, and is cut off after the maximum
    /// if exploration has not ended [s].
    pub min_explore_time: f64,
    pub max_explore_time: f64,
    /// Before lifting a foot off a line or point stance, the weight shift waits (at most
    /// `max_settle_time`, the ICP reference held still) until the ICP is this close to
    /// its reference [m]: on a line nothing but the next step can correct it across.
    pub settle_tolerance: f64,
    pub max_settle_time: f64,
    /// Off a line or point stance, settling also ends once the ICP error has grown this
    /// much [m] past the smallest it reached while settling: where the CMP cannot get
    /// past the ICP (beyond the support's edge) holding the reference still only lets it
    /// run away, and only the next step can catch it. Waiting out `max_settle_time` so
    /// preceded 3 of 5 falls on `random-lines`. Off a full stance the CMP has room to
    /// bring the ICP back: cut short there, `point` fell in 3 of 6 runs (0 of 4 without).
    pub settle_divergence: f64,
    /// Off a full stance the weight shift waits the same way while the ICP is farther
    /// than this from its reference [m]: a hard landing on `point` left the ICP 17 cm
    /// beside the new stance foot as the other lifted, and the last step off `lines`
    /// lifted with the ICP 5.5 cm inside the stance foot and fell after it.
    pub lift_off_icp_tolerance: f64,
    /// Shortest weight shift before a swing that steps up or down [s]. With 0.25 s the
    /// lateral shift was still saturating the stance ankle's roll at lift-off, and the
    /// foot, with no CoP left to lift it, caught the face of a 6 cm block.
    pub step_height_transfer_time: f64,
    /// When exploration finds a line or point foothold farther than `restep_offset` [m]
    /// from the ankle (a map error), the foot steps again, onto the same line or point
    /// with the ankle above it, before the walk goes on: this model's ankle roll (45 N m)
    /// cannot carry the whole weight 2 cm beside a line, and the foot rolled off the edge
    /// at the next lift-off. Once per landing. For a line only the distance across it
    /// counts: the ankle pitch carries a line that ends a few cm ahead of the ankle (the
    /// planner allows 3 cm), and re-stepping onto such ends preceded 2 of 5 falls on
    /// `random-lines`.
    pub restep_off_ankle: bool,
    pub restep_offset: f64,
    /// How high the foot lifts for such a step [m].
    pub restep_swing_height: f64,
    /// A swing off a stance the plan did not know to be a line or point (an unknown
    /// foothold found to be one) takes at most this long [s], as the planner's swings
    /// off a known one do (its `fast_swing_time`): single support on a line is held
    /// only by the next step. With the plan's 0.6 s, `lines-unknown` fell within six
    /// steps in 6 of 6 runs.
    pub found_hinge_swing_time: f64,
    /// A foot that lands on a point and within `landing_confirm_time` [s] comes off
    /// again (below `lost_contact_force` [N] for `lost_contact_time` [s], and
    /// `lost_contact_rise` [m] above where it landed) bounced: it swings on, descending onto its target. Taken
    /// as planted, it drifted 10 cm in the air after a 2 kN impact on a post and came
    /// down with the post under its toe. The rise tells a bounce from a foot resting on
    /// a post with its load flickering (on and off for 0.4 s there, never 0.2 mm up).
    pub landing_confirm_time: f64,
    pub lost_contact_force: f64,
    pub lost_contact_time: f64,
    pub lost_contact_rise: f64,
    /// How far the CoM is lowered from its standing height when the controller takes
    /// the robot [m], everywhere. With 0.04 `lines-map-error` fell in 3 of 6 runs in
    /// session 9 and 4 of 6 in session 10 (1 and 0 of 6 with 0); see `com_height_reserve`.
    pub com_height_drop: f64,
    /// On a walk with a step up (`com_height_step_up`), until a foot first stands on the
    /// higher ground, the CoM is kept at least this much lower above the lowest foot in
    /// contact than it stood above its feet [m] (`balance::com_height`). The scenarios
    /// stand the robot with its knees nearly straight (0.37 rad, 1.4 cm short of full
    /// stretch): on the platform before the first stone a stance knee reached its 0 rad
    /// limit and chattered, and a swing leg lifting off trailed its trajectory by 5 to 7
    /// cm and caught the stone with its toe.
    pub com_height_reserve: f64,
    /// How much higher than the feet the robot stood on a planned sole is for a step up
    /// [m].
    pub com_height_step_up: f64,
    /// Time constant of the set-point's lag [s], going down and going up.
    pub com_height_time_constant: f64,
    pub com_height_rise_time_constant: f64,
    /// On: while a foot in contact or landing has a partial foothold, the CoM is kept
    /// low enough that each leg in contact, and the swing leg at its landing, its hip
    /// taken where the ICP leads the CoM, is no longer than with its knee
    /// `com_height_min_knee` bent [rad] (`balance::leg_stretch`).
    pub com_height_leg_cap: bool,
    pub com_height_min_knee: f64,
}

impl Default for WalkingSettings {
    fn default() -> Self {
        Self {
            omega0: 3.0,
            final_transfer_time: 0.5,
            touchdown_force: 100.0,
            touchdown_min_phase: 0.8,
            overrun_descent_speed: 0.1,
            max_swing_overrun: 0.3,
            lookahead_steps: 3,
            cmp_ankle_box: None,
            stop_cmp_lead: 0.03,
            max_stop_transfer_time: 3.0,
            square_up_width: 0.25,
            square_up_tolerance: 0.08,
            square_up_on_stop: true,
            stop_capture_margin: 0.02,
            explore_footholds: true,
            explore_load_fraction: 0.5,
            min_explore_time: 0.3,
            max_explore_time: 8.0,
            step_height_transfer_time: 0.5,
            settle_tolerance: 0.01,
            max_settle_time: 0.5,
            settle_divergence: 0.02,
            lift_off_icp_tolerance: 0.03,
            restep_off_ankle: true,
            restep_offset: 0.01,
            restep_swing_height: 0.04,
            found_hinge_swing_time: 0.4,
            landing_confirm_time: 0.25,
            lost_contact_force: 20.0,
            lost_contact_time: 0.03,
            lost_contact_rise: 0.001,
            com_height_drop: 0.0,
            com_height_reserve: 0.04,
            com_height_step_up: 0.03,
            com_height_time_constant: 0.2,
            com_height_rise_time_constant: 1.0,
            com_height_leg_cap: true,
            com_height_min_knee: 0.4,
        }
    }
}

/// How a requested stop is honoured, decided at each double support until it is.
// Made and matched at once while stopping, never stored: the step's size does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
enum StopAction {
    /// Walk this one step, the trailing foot beside the other, then stand.
    SquareUp(Footstep),
    /// Come to rest on the feet as they are.
    StandHere,
    /// Not yet: take the planned step (the ICP is already on its way to it).
    KeepWalking,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Standing,
    Transfer {
        step: usize,
    },
    Swing {
        step: usize,
    },
    /// Double support after a touchdown that asked for exploration: the new foothold is
    /// explored before the weight shifts for `step`.
    Explore {
        step: usize,
    },
    ToStanding,
}

/// What the controller senses of one foot this tick.
#[derive(Clone, Copy, Debug)]
pub struct FootSense {
    /// Estimated sole frame in world.
    pub sole_pose: Isometry3<f64>,
    /// Measured normal force [N].
    pub fz: f64,
    /// Its foothold is being explored (the foothold estimator's exploration is running).
    pub exploring: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct WalkingOutput {
    pub phase: Phase,
    /// Feet whose contact points are active in the QP.
    pub in_contact: [bool; 2],
    /// The swing foot and its desired sole motion, in single support.
    pub swing: Option<(Side, SwingSample)>,
    pub icp: IcpReference,
    /// Convex hull of the contact footholds, world x, y.
    pub support_polygon: ConvexPolygon,
    /// In transfer and swing, the foothold of the step under way (world x, y); else empty.
    pub next_foothold: ConvexPolygon,
    /// Unit direction of travel (zero when standing).
    pub motion_direction: Vector2<f64>,
    /// The step whose foot landed this tick.
    pub touchdown: Option<Footstep>,
    /// The plan was walked to the end this tick.
    pub plan_finished: bool,
}

pub struct Walking {
    settings: WalkingSettings,
    steps: Vec<Footstep>,
    phase: Phase,
    phase_start: f64,
    plan_start: f64,
    icp_plan: IcpPlan,
    swing: Option<SwingTrajectory>,
    /// Where each foot is planted (world) and its foothold (sole frame).
    planted: [Isometry3<f64>; 2],
    footholds: [ConvexPolygon; 2],
    /// What each planted foot's foothold is (the plan's kind; full at the start).
    foothold_kinds: [FootholdKind; 2],
    stop_requested: bool,
    /// The plan was replaced by one square-up step to honour a stop.
    squaring_up: bool,
    /// How long the current to-standing phase lasts [s].
    to_standing_time: f64,
    /// The index of the step last inserted to re-place a foot off its ankle.
    restep: Option<usize>,
    /// The smallest ICP error seen while the current weight shift settles [m].
    settle_best_error: f64,
    /// The last touchdown on a point, until it is confirmed.
    landing: Option<Landing>,
}

/// A touchdown not yet confirmed: the step that landed, when and at what sole height,
/// and since when its foot has been unloaded.
#[derive(Clone, Copy, Debug)]
struct Landing {
    step: usize,
    time: f64,
    height: f64,
    unloaded_since: Option<f64>,
}

impl Walking {
    /// Start standing on the feet where they are.
    pub fn new(
        settings: WalkingSettings,
        feet: &[FootSense; 2],
        footholds: [ConvexPolygon; 2],
        time: f64,
    ) -> Self {
        let planted = [feet[0].sole_pose, feet[1].sole_pose];
        let mid = midpoint(&planted, &footholds, settings.cmp_ankle_box);
        let icp_plan = hold_at(settings.omega0, mid);
        Self {
            settings,
            steps: Vec::new(),
            phase: Phase::Standing,
            phase_start: time,
            plan_start: time,
            icp_plan,
            swing: None,
            planted,
            footholds,
            foothold_kinds: [FootholdKind::Full; 2],
            stop_requested: false,
            squaring_up: false,
            to_standing_time: settings.final_transfer_time,
            restep: None,
            settle_best_error: f64::INFINITY,
            landing: None,
        }
    }

    pub fn settings(&self) -> &WalkingSettings {
        &self.settings
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn is_standing(&self) -> bool {
        self.phase == Phase::Standing
    }

    pub fn steps(&self) -> &[Footstep] {
        &self.steps
    }

    pub fn planted(&self) -> &[Isometry3<f64>; 2] {
        &self.planted
    }

    pub fn footholds(&self) -> &[ConvexPolygon; 2] {
        &self.footholds
    }

    /// Replace a foot's foothold (exploration found a better one), and what it is (an
    /// unknown one found to be a line); takes effect in the support polygon now and in
    /// the ICP plan at the next replan.
    pub fn set_foothold(&mut self, side: Side, foothold: ConvexPolygon, kind: FootholdKind) {
        self.footholds[side.index()] = foothold;
        self.foothold_kinds[side.index()] = kind;
    }

    /// Begin walking `steps` (already checked by the plan checker). Only from standing.
    pub fn start_plan(&mut self, steps: Vec<Footstep>, time: f64) -> bool {
        if self.phase != Phase::Standing || steps.is_empty() {
            return false;
        }
        let mut steps = steps;
        let mut feet = self.planted;
        for s in steps.iter_mut() {
            let from = &mut feet[s.side.index()];
            let rise = s.sole_pose.translation.z - from.translation.z;
            if rise.abs() > STEP_HEIGHT_THRESHOLD {
                s.transfer_time = s.transfer_time.max(self.settings.step_height_transfer_time);
            }
            *from = s.sole_pose;
        }
        // room for a re-step at every landing, so the walk never allocates
        steps.reserve(steps.len());
        self.steps = steps;
        self.stop_requested = false;
        self.squaring_up = false;
        self.restep = None;
        self.begin_transfer(0, time);
        true
    }

    /// Stop at the next double support.
    pub fn request_stop(&mut self) {
        if self.phase != Phase::Standing {
            self.stop_requested = true;
        }
    }

    /// The step that brings `side` beside the other foot, side by side, when the feet are
    /// not so already and both stand on full footholds; timed like `like`.
    fn square_up_step(&self, side: Side, like: &Footstep) -> Option<Footstep> {
        let stance = side.other();
        if !self.settings.square_up_on_stop
            || self.foothold_kinds.iter().any(|k| *k != FootholdKind::Full)
        {
            return None;
        }
        let planted = &self.planted[stance.index()];
        let sign = if side == Side::Left { 1.0 } else { -1.0 };
        let offset = Vector3::new(0.0, sign * self.settings.square_up_width, 0.0);
        let target = planted * nalgebra::Translation3::from(offset);
        let now = &self.planted[side.index()];
        let apart = (now.translation.vector - target.translation.vector)
            .xy()
            .norm();
        let turned = now.rotation.angle_to(&target.rotation);
        if apart <= self.settings.square_up_tolerance && turned <= SQUARE_UP_YAW_TOLERANCE {
            return None;
        }
        Some(Footstep {
            side,
            sole_pose: target,
            foothold: self.footholds[side.index()],
            foothold_kind: FootholdKind::Full,
            explore: false,
            ..*like
        })
    }

    /// The step that puts the foot that landed for `step - 1` down again with its ankle
    /// above the line or point exploration found, when that is more than
    /// `restep_offset` away; timed like the landing, and explored again.
    fn restep_step(&self, step: usize) -> Option<Footstep> {
        let landed = self.steps.get(step.checked_sub(1)?)?;
        let side = landed.side.index();
        let foothold = &self.footholds[side];
        if !self.settings.restep_off_ankle
            || self.restep == Some(step - 1)
            || !self.foothold_kinds[side].is_hinge()
            || foothold.is_empty()
        {
            return None;
        }
        let offset = ankle_offset(foothold, self.foothold_kinds[side]);
        if offset.norm() <= self.settings.restep_offset {
            return None;
        }
        // The foothold is in the planted sole frame: keep its yaw, level it.
        let planted = &self.planted[side];
        let yaw = planted.rotation.euler_angles().2;
        let rotation = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        let translation =
            planted.translation.vector + rotation * Vector3::new(offset.x, offset.y, 0.0);
        let mut moved = [Vector2::zeros(); MAX_VERTICES];
        for (m, v) in moved.iter_mut().zip(foothold.vertices()) {
            *m = v - offset;
        }
        Some(Footstep {
            sole_pose: Isometry3::from_parts(translation.into(), rotation),
            swing_height: self.settings.restep_swing_height,
            foothold: ConvexPolygon::hull(&moved[..foothold.len()]),
            explore: true,
            ..*landed
        })
    }

    /// A line found off the map is likely the whole edge off the map: the later steps of
    /// the same foot onto lines along the found one (parallel within
    /// `EDGE_AHEAD_MAX_ANGLE`, within `EDGE_AHEAD_MAX_DISTANCE` of it) move with the
    /// re-step that corrects this one, from `step` on.
    fn correct_edge_ahead(&mut self, step: usize, restep: &Footstep) {
        let side = restep.side;
        let found = restep.foothold_world();
        let v = found.vertices();
        if restep.foothold_kind != FootholdKind::Line || v.len() != 2 {
            return;
        }
        let Some(along) = (v[1] - v[0]).try_normalize(1e-9) else {
            return;
        };
        let normal = Vector2::new(-along.y, along.x);
        let planted = self.planted[side.index()].translation.vector;
        let shift = (restep.sole_pose.translation.vector - planted).xy();
        for s in self.steps[step..].iter_mut() {
            let w = s.foothold_world();
            let u = w.vertices();
            if s.side != side || s.foothold_kind != FootholdKind::Line || u.len() != 2 {
                continue;
            }
            let Some(d) = (u[1] - u[0]).try_normalize(1e-9) else {
                continue;
            };
            let parallel = d.dot(&along).abs() >= EDGE_AHEAD_MAX_ANGLE.cos();
            let near = normal.dot(&(w.centroid() - v[0])).abs() <= EDGE_AHEAD_MAX_DISTANCE;
            if parallel && near {
                s.sole_pose.translation.vector += Vector3::new(shift.x, shift.y, 0.0);
            }
        }
    }

    /// Honour a stop, at a touchdown, by walking one square-up step instead of the rest
    /// of the plan. Its ICP reference starts where the old one is: the plan is linear in
    /// its first CMP point, which is moved (by at most `MAX_CONTINUITY_SHIFT`) to make it
    /// so.
    fn begin_square_up(&mut self, step: Footstep, time: f64) {
        let icp_now = self.icp_reference(time);
        let start_cmp = self.cmp_now(time);
        self.steps.clear();
        self.steps.push(step);
        self.squaring_up = true;
        self.begin_transfer(0, time);
        let base_icp = self.icp_plan.evaluate(0.0).icp;
        let probe = self.plan_from(0, start_cmp + Vector2::new(1.0, 0.0));
        let gain = probe.evaluate(0.0).icp.x - base_icp.x;
        let gap = icp_now - base_icp;
        if gain > 1e-6 && gap.norm() / gain <= MAX_CONTINUITY_SHIFT {
            self.icp_plan = self.plan_from(0, start_cmp + gap / gain);
        }
    }

    /// How to honour the stop now, in double support with `next` the foot due to swing
    /// and `like` the step whose timing a square-up takes; `in_transfer` when the weight
    /// is already shifting onto the other foot.
    fn stop_action(
        &self,
        next: Side,
        like: &Footstep,
        in_transfer: bool,
        time: f64,
        icp: Option<Vector2<f64>>,
    ) -> StopAction {
        match self.square_up_step(next, like) {
            Some(_) if in_transfer => StopAction::KeepWalking,
            Some(step) => StopAction::SquareUp(step),
            None if self.can_stop(time, icp) => StopAction::StandHere,
            None => StopAction::KeepWalking,
        }
    }

    /// Whether the robot can come to rest on the feet it has: the ICP (measured, else the
    /// reference) is `stop_capture_margin` inside their ankle-feasible support.
    fn can_stop(&self, time: f64, icp: Option<Vector2<f64>>) -> bool {
        let icp = icp.unwrap_or_else(|| self.icp_reference(time));
        let support = self.support_polygon([true, true], self.settings.cmp_ankle_box);
        support.contains(&icp)
            && support.signed_distance(&icp) <= -self.settings.stop_capture_margin
    }

    /// Where the ICP reference is at `time`.
    fn icp_reference(&self, time: f64) -> Vector2<f64> {
        self.icp_plan.evaluate(self.plan_time(time)).icp
    }

    fn cmp_now(&self, time: f64) -> Vector2<f64> {
        self.icp_plan.evaluate(time - self.plan_start).cmp
    }

    fn begin_transfer(&mut self, step: usize, time: f64) {
        let stance = self.steps[step].side.other();
        let planned = self.steps[..step]
            .iter()
            .rev()
            .find(|s| s.side == stance)
            .map_or(FootholdKind::Full, |s| s.foothold_kind);
        if self.foothold_kinds[stance.index()].is_hinge() && !planned.is_hinge() {
            let s = &mut self.steps[step];
            s.swing_time = s.swing_time.min(self.settings.found_hinge_swing_time);
        }
        let start_cmp = self.cmp_now(time);
        self.settle_best_error = f64::INFINITY;
        self.phase = Phase::Transfer { step };
        self.phase_start = time;
        self.plan_start = time;
        self.icp_plan = self.plan_from(step, start_cmp);
    }

    /// Hold the CMP part way onto the foot that landed for `step - 1` while its foothold
    /// is explored, then go on with `step`.
    fn begin_explore(&mut self, step: usize, time: f64) {
        let landed = &self.steps[step - 1];
        let (new, trailing) = (landed.side.index(), landed.side.other().index());
        let ankle_box = self.settings.cmp_ankle_box;
        let c_trailing = cmp_point(
            &self.planted[trailing],
            &self.footholds[trailing],
            ankle_box,
        );
        let c_new = cmp_point(&self.planted[new], &self.footholds[new], ankle_box);
        let hold = c_trailing + (c_new - c_trailing) * self.settings.explore_load_fraction;
        // From the swing's ICP reference, without a jump: a plan from the stance foot's
        // CMP restarted the reference 5 to 11 cm back at every such touchdown on
        // `random-lines`, and the ICP law threw the weight onto the new line at once.
        let icp_now = self.icp_reference(time);
        let segments = [
            self.segment_to_rest(icp_now, hold, landed.transfer_time.max(0.1)),
            CmpSegment {
                start: hold,
                end: hold,
                duration: self.settings.max_explore_time + 1.0,
            },
        ];
        self.phase = Phase::Explore { step };
        self.phase_start = time;
        self.plan_start = time;
        self.icp_plan = IcpPlan::new(self.settings.omega0, &segments)
            .unwrap_or_else(|_| hold_at(self.settings.omega0, hold));
    }

    fn begin_to_standing(&mut self, time: f64) {
        let mid = midpoint(&self.planted, &self.footholds, self.settings.cmp_ankle_box);
        let segment = if self.stop_requested {
            // A stop cuts the plan short where its ICP was heading on to the next step:
            // start the way back from where the reference is now, without a jump.
            let icp_now = self.icp_reference(time);
            self.segment_to_rest(icp_now, mid, self.settings.final_transfer_time)
        } else {
            CmpSegment {
                start: self.cmp_now(time),
                end: mid,
                duration: self.settings.final_transfer_time,
            }
        };
        self.phase = Phase::ToStanding;
        self.phase_start = time;
        self.plan_start = time;
        self.to_standing_time = segment.duration;
        self.icp_plan = IcpPlan::new(self.settings.omega0, &[segment])
            .unwrap_or_else(|_| hold_at(self.settings.omega0, mid));
    }

    /// The CMP segment that brings an ICP at `icp_now` to rest at `mid`, its ICP reference
    /// starting at `icp_now`: the CMP starts `stop_cmp_lead` beyond the ICP (away from
    /// `mid`) and the duration is what makes the reference continuous, at least `t_min`.
    fn segment_to_rest(&self, icp_now: Vector2<f64>, mid: Vector2<f64>, t_min: f64) -> CmpSegment {
        let omega0 = self.settings.omega0;
        let lead = self.settings.stop_cmp_lead;
        let away = icp_now - mid;
        let d = away.norm();
        if d < 1e-3 || lead <= 0.0 {
            return CmpSegment {
                start: icp_now,
                end: mid,
                duration: t_min,
            };
        }
        // With a linear CMP from c0 to c1 and the ICP at rest on c1 at the end, the ICP
        // starts at c1 + a(T) (c0 − c1), a rising with T; pick T with a(T) = d/(d + lead).
        let a_of = |t: f64| {
            IcpPlan::new(
                omega0,
                &[CmpSegment {
                    start: Vector2::new(1.0, 0.0),
                    end: Vector2::zeros(),
                    duration: t,
                }],
            )
            .map_or(0.0, |p| p.evaluate(0.0).icp.x)
        };
        let want = d / (d + lead);
        let (mut lo, mut hi) = (t_min, self.settings.max_stop_transfer_time.max(t_min));
        if a_of(lo) >= want {
            hi = lo;
        } else if a_of(hi) <= want {
            lo = hi;
        } else {
            for _ in 0..40 {
                let m = 0.5 * (lo + hi);
                if a_of(m) < want {
                    lo = m;
                } else {
                    hi = m;
                }
            }
        }
        let duration = 0.5 * (lo + hi);
        let a = a_of(duration).max(1e-6);
        CmpSegment {
            start: mid + away / a,
            end: mid,
            duration,
        }
    }

    /// A foot that came off again just after its touchdown (see `landing_confirm_time`)
    /// swings on from where it is, straight to its target and down onto it.
    fn resume_bounced_swing(&mut self, time: f64, feet: &[FootSense; 2]) {
        let Some(landing) = self.landing.as_mut() else {
            return;
        };
        let just_landed = matches!(self.phase,
            Phase::Explore { step } | Phase::Transfer { step } if step == landing.step + 1);
        if !just_landed || time - landing.time > self.settings.landing_confirm_time {
            self.landing = None;
            return;
        }
        let s = self.steps[landing.step];
        let foot = &feet[s.side.index()];
        if foot.fz >= self.settings.lost_contact_force {
            landing.unloaded_since = None;
            return;
        }
        let since = *landing.unloaded_since.get_or_insert(time);
        let risen = foot.sole_pose.translation.z - landing.height;
        if time - since < self.settings.lost_contact_time || risen < self.settings.lost_contact_rise
        {
            return;
        }
        // Sampled from its end on, this swing is over the target and descends onto it.
        self.swing = Some(SwingTrajectory::new(
            foot.sole_pose.translation.vector,
            foot.sole_pose.rotation,
            s.sole_pose.translation.vector,
            s.sole_pose.rotation,
            s.swing_time,
            0.0,
        ));
        self.phase = Phase::Swing { step: landing.step };
        self.phase_start = time - s.swing_time;
        self.landing = None;
    }

    /// Time into the ICP plan; in swing it is held at touchdown time, not run on into
    /// the next transfer.
    fn plan_time(&self, time: f64) -> f64 {
        match self.phase {
            Phase::Transfer { step } => {
                (time - self.plan_start).min(self.steps[step].transfer_time)
            }
            Phase::Swing { step } => {
                let s = &self.steps[step];
                (time - self.plan_start).min(s.transfer_time + s.swing_time)
            }
            _ => time - self.plan_start,
        }
    }

    /// CMP path from `start_cmp` through the stance footholds of steps `first..`.
    fn plan_from(&self, first: usize, start_cmp: Vector2<f64>) -> IcpPlan {
        let mut segments = [CmpSegment {
            start: start_cmp,
            end: start_cmp,
            duration: 1.0,
        }; MAX_SEGMENTS];
        let mut n = 0;
        let mut cmp = start_cmp;
        // Feet as they will be: updated as the look-ahead "lands" steps.
        let mut feet = self.planted;
        let mut holds = self.footholds;
        let mut kinds = self.foothold_kinds;
        let mut end = None;
        let last = (first + self.settings.lookahead_steps).min(self.steps.len());
        for step in &self.steps[first..last] {
            let stance = step.side.other().index();
            let ankle_box = self.settings.cmp_ankle_box;
            let stance_cmp = cmp_point(&feet[stance], &holds[stance], ankle_box);
            segments[n] = CmpSegment {
                start: cmp,
                end: stance_cmp,
                duration: step.transfer_time,
            };
            segments[n + 1] = CmpSegment {
                start: stance_cmp,
                end: stance_cmp,
                duration: step.swing_time,
            };
            n += 2;
            cmp = stance_cmp;
            feet[step.side.index()] = step.sole_pose;
            holds[step.side.index()] = step.foothold;
            // From a good stance onto a point to explore, the weight stays on the stance
            // (DESIGN §4): the plan comes to rest at the explore hold (going on towards
            // the steps beyond, the ICP landed 9 cm past the hold, outside the support
            // of a foot and a post). From a line or point stance it falls on towards the
            // steps beyond; onto lines it does too (resting at the hold, the re-step off
            // a 2 cm map error fell backwards in 6 of 6 runs).
            let explores = step.explore && self.settings.explore_footholds;
            if explores && step.foothold_kind == FootholdKind::Point && !kinds[stance].is_hinge() {
                let c_new = cmp_point(&step.sole_pose, &step.foothold, ankle_box);
                end = Some(stance_cmp + (c_new - stance_cmp) * self.settings.explore_load_fraction);
                break;
            }
            kinds[step.side.index()] = step.foothold_kind;
        }
        let end = end.unwrap_or_else(|| midpoint(&feet, &holds, self.settings.cmp_ankle_box));
        segments[n] = CmpSegment {
            start: cmp,
            end,
            duration: self.settings.final_transfer_time,
        };
        n += 1;
        IcpPlan::new(self.settings.omega0, &segments[..n])
            .unwrap_or_else(|_| hold_at(self.settings.omega0, end))
    }

    /// The hull of the footholds in contact (world x, y), each cut to `ankle_box` when given.
    fn support_polygon(&self, in_contact: [bool; 2], ankle_box: Option<[f64; 2]>) -> ConvexPolygon {
        let mut pts = [Vector2::zeros(); MAX_VERTICES];
        let mut n = 0;
        for side in 0..2 {
            if !in_contact[side] {
                continue;
            }
            for p in ankle_region(&self.footholds[side], ankle_box).vertices() {
                if n < pts.len() {
                    pts[n] = (self.planted[side] * Point3::new(p.x, p.y, 0.0))
                        .coords
                        .xy();
                    n += 1;
                }
            }
        }
        ConvexPolygon::hull(&pts[..n])
    }

    /// Advance one tick. `icp` is the measured ICP (world x, y), if known.
    pub fn step(
        &mut self,
        time: f64,
        feet: &[FootSense; 2],
        icp: Option<Vector2<f64>>,
    ) -> WalkingOutput {
        let mut touchdown = None;
        let mut plan_finished = false;
        self.resume_bounced_swing(time, feet);
        let t_phase = time - self.phase_start;
        match self.phase {
            Phase::Standing => {}
            Phase::Transfer { step } => {
                let s = &self.steps[step];
                let poor_stance = self.foothold_kinds[s.side.other().index()].is_hinge();
                let tolerance = if poor_stance {
                    self.settings.settle_tolerance
                } else {
                    self.settings.lift_off_icp_tolerance
                };
                let error = icp.map(|icp| (icp - self.icp_reference(time)).norm());
                if let (Some(e), true) = (error, t_phase >= s.transfer_time) {
                    self.settle_best_error = self.settle_best_error.min(e);
                }
                let diverging = poor_stance
                    && error.is_some_and(|e| {
                        e > self.settle_best_error + self.settings.settle_divergence
                    });
                let settled = t_phase >= s.transfer_time + self.settings.max_settle_time
                    || error.is_none_or(|e| e <= tolerance)
                    || diverging;
                let stop = (self.stop_requested && !self.squaring_up)
                    .then(|| self.stop_action(s.side, s, true, time, icp));
                if let Some(StopAction::SquareUp(square_up)) = stop {
                    self.begin_square_up(square_up, time);
                } else if stop == Some(StopAction::StandHere) {
                    self.begin_to_standing(time);
                } else if t_phase >= s.transfer_time && settled {
                    let s = &self.steps[step];
                    let lift = feet[s.side.index()].sole_pose;
                    let swing = SwingTrajectory::new(
                        lift.translation.vector,
                        lift.rotation,
                        s.sole_pose.translation.vector,
                        s.sole_pose.rotation,
                        s.swing_time,
                        s.swing_height,
                    );
                    self.swing = Some(if s.foothold_kind == FootholdKind::Point {
                        swing.arriving_early()
                    } else {
                        swing
                    });
                    // the plan resumes where settling held it
                    self.plan_start += t_phase - s.transfer_time;
                    self.phase = Phase::Swing { step };
                    self.phase_start = time;
                }
            }
            Phase::Swing { step } => {
                let s = self.steps[step];
                let phase = t_phase / s.swing_time;
                let loaded = feet[s.side.index()].fz > self.settings.touchdown_force;
                let overrun = t_phase > s.swing_time + self.settings.max_swing_overrun;
                if (phase >= self.settings.touchdown_min_phase && loaded) || overrun {
                    let mut s = s;
                    // Posts only: a foot rolling onto an edge also unloads and rises
                    // for a moment.
                    self.landing = (s.foothold_kind == FootholdKind::Point).then(|| Landing {
                        step,
                        time,
                        height: feet[s.side.index()].sole_pose.translation.z,
                        unloaded_since: None,
                    });
                    self.swing = None;
                    self.planted[s.side.index()] = feet[s.side.index()].sole_pose;
                    self.footholds[s.side.index()] = s.foothold;
                    self.foothold_kinds[s.side.index()] = s.foothold_kind;
                    // Landing with the ICP already outside both feet's support (after a
                    // push), holding the weight back to explore lets it run off: the walk
                    // goes on, on the expected foothold. Explored, 3 of 12 pushed runs on
                    // `lines` recovered by lunging and fell at the next edge.
                    if s.explore && s.foothold_kind != FootholdKind::Unknown {
                        let ankle_box = self.settings.cmp_ankle_box;
                        let support = self.support_polygon([true, true], ankle_box);
                        s.explore = icp.is_none_or(|p| support.contains(&p));
                    }
                    touchdown = Some(s);
                    let stop = (self.stop_requested && !self.squaring_up)
                        .then(|| self.stop_action(s.side.other(), &s, false, time, icp));
                    let walk_on = step + 1 < self.steps.len()
                        && !self.squaring_up
                        && matches!(stop, None | Some(StopAction::KeepWalking));
                    if let Some(StopAction::SquareUp(square_up)) = stop {
                        self.begin_square_up(square_up, time);
                    } else if walk_on {
                        if s.explore && self.settings.explore_footholds {
                            self.begin_explore(step + 1, time);
                        } else {
                            self.begin_transfer(step + 1, time);
                        }
                    } else {
                        plan_finished = step + 1 >= self.steps.len() && !self.squaring_up;
                        self.begin_to_standing(time);
                    }
                }
            }
            Phase::Explore { step } => {
                let landed = self.steps[step - 1].side.index();
                let explored = t_phase >= self.settings.min_explore_time && !feet[landed].exploring;
                // A hinge found off the ankle is stepped off at once: the longer the foot
                // carries weight there, the further it rolls.
                let restep = (t_phase >= self.settings.min_explore_time)
                    .then(|| self.restep_step(step))
                    .flatten();
                if self.stop_requested && self.can_stop(time, icp) {
                    self.begin_to_standing(time);
                } else if let Some(restep) = restep {
                    self.correct_edge_ahead(step, &restep);
                    self.steps.insert(step, restep);
                    self.restep = Some(step);
                    self.begin_transfer(step, time);
                } else if explored || t_phase >= self.settings.max_explore_time {
                    self.begin_transfer(step, time);
                }
            }
            Phase::ToStanding => {
                if t_phase >= self.to_standing_time {
                    self.phase = Phase::Standing;
                    self.phase_start = time;
                    self.plan_start = time;
                    self.steps.clear();
                    self.stop_requested = false;
                    self.squaring_up = false;
                    self.icp_plan = hold_at(
                        self.settings.omega0,
                        midpoint(&self.planted, &self.footholds, self.settings.cmp_ankle_box),
                    );
                }
            }
        }

        let (in_contact, swing) = match self.phase {
            Phase::Swing { step } => {
                let s = &self.steps[step];
                let t = time - self.phase_start;
                let mut sample = self.swing.as_ref().map(|tr| tr.sample(t));
                // Past the planned swing time, keep descending slowly to find the ground.
                if let Some(sm) = sample.as_mut() {
                    let over = (t - s.swing_time).max(0.0);
                    sm.position.z -= over * self.settings.overrun_descent_speed;
                    if over > 0.0 {
                        sm.velocity = Vector3::new(0.0, 0.0, -self.settings.overrun_descent_speed);
                        sm.acceleration = Vector3::zeros();
                    }
                }
                let mut c = [true; 2];
                c[s.side.index()] = false;
                (c, sample.map(|sm| (s.side, sm)))
            }
            _ => ([true, true], None),
        };

        let mut icp = self.icp_plan.evaluate(self.plan_time(time));
        if let Phase::Transfer { step } = self.phase {
            if time - self.plan_start > self.steps[step].transfer_time {
                // settling: the reference holds still
                icp.icp_velocity = Vector2::zeros();
                icp.cmp = icp.icp;
            }
        }
        let motion_direction = match self.phase {
            Phase::Transfer { step } | Phase::Swing { step } | Phase::Explore { step } => {
                let s = &self.steps[step];
                let d = s.sole_pose.translation.vector.xy()
                    - self.planted[s.side.index()].translation.vector.xy();
                if d.norm() > 1e-3 {
                    d.normalize()
                } else {
                    Vector2::zeros()
                }
            }
            _ => Vector2::zeros(),
        };
        // Not while exploring: that hold lasts a second or more before the step, and
        // with the next foothold in the safe area an ICP drifting out of a thin support
        // towards it never set off lunging (`random-lines` seeds 16 and 30 fell so).
        let next_foothold = match self.phase {
            Phase::Transfer { step } | Phase::Swing { step } => self.steps[step].foothold_world(),
            _ => ConvexPolygon::default(),
        };
        WalkingOutput {
            phase: self.phase,
            in_contact,
            swing,
            icp,
            support_polygon: self.support_polygon(in_contact, None),
            next_foothold,
            motion_direction,
            touchdown,
            plan_finished,
        }
    }
}

/// From the ankle (the sole origin) to the foothold: for a line of two vertices, to the
/// line through them; otherwise to its closest point.
fn ankle_offset(foothold: &ConvexPolygon, kind: FootholdKind) -> Vector2<f64> {
    let v = foothold.vertices();
    if kind == FootholdKind::Line && v.len() == 2 {
        if let Some(along) = (v[1] - v[0]).try_normalize(1e-9) {
            return v[0] - along * v[0].dot(&along);
        }
    }
    foothold.closest_point(&Vector2::zeros())
}

/// A foot's planned CMP (world x, y): the centroid of its foothold, within the ankle
/// box when one is given and the two overlap.
fn cmp_point(
    pose: &Isometry3<f64>,
    foothold: &ConvexPolygon,
    ankle_box: Option<[f64; 2]>,
) -> Vector2<f64> {
    let c = ankle_region(foothold, ankle_box).centroid();
    (pose * Point3::new(c.x, c.y, 0.0)).coords.xy()
}

/// The part of `foothold` inside `ankle_box` (the whole foothold when there is no box,
/// or nothing of it is inside).
fn ankle_region(foothold: &ConvexPolygon, ankle_box: Option<[f64; 2]>) -> ConvexPolygon {
    match ankle_box.map(|[hx, hy]| foothold.clipped_to_box(hx, hy)) {
        Some(region) if !region.is_empty() => region,
        _ => *foothold,
    }
}

fn midpoint(
    feet: &[Isometry3<f64>; 2],
    holds: &[ConvexPolygon; 2],
    ankle_box: Option<[f64; 2]>,
) -> Vector2<f64> {
    (cmp_point(&feet[0], &holds[0], ankle_box) + cmp_point(&feet[1], &holds[1], ankle_box)) / 2.0
}

fn hold_at(omega0: f64, p: Vector2<f64>) -> IcpPlan {
    IcpPlan::new(
        omega0,
        &[CmpSegment {
            start: p,
            end: p,
            duration: 1.0,
        }],
    )
    .expect("a one-segment plan with a finite point and positive duration is valid")
}

#[cfg(test)]
mod tests {
    use super::super::footstep::FootholdKind;
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn sole() -> ConvexPolygon {
        ConvexPolygon::hull(&[
            Vector2::new(-0.0905, 0.0669),
            Vector2::new(-0.0905, -0.0669),
            Vector2::new(0.1725, 0.04),
            Vector2::new(0.1725, -0.04),
        ])
    }

    fn pose(x: f64, y: f64) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::new(x, y, 0.0), UnitQuaternion::identity())
    }

    /// Both feet planted side by side, each carrying half the weight.
    fn standing_feet() -> [FootSense; 2] {
        [
            FootSense {
                sole_pose: pose(0.0, 0.12),
                fz: 900.0,
                exploring: false,
            },
            FootSense {
                sole_pose: pose(0.0, -0.12),
                fz: 900.0,
                exploring: false,
            },
        ]
    }

    /// An ideal swing foot: it follows the trajectory unloaded and lands, loaded, exactly
    /// when the planned 0.6 s swing ends. Returns how long this swing has lasted.
    fn follow_swing(
        feet: &mut [FootSense; 2],
        out: &WalkingOutput,
        swing_start: &mut Option<f64>,
        t: f64,
    ) -> Option<f64> {
        let (side, s) = out.swing?;
        let t0 = *swing_start.get_or_insert(t);
        feet[side.index()].fz = 0.0;
        feet[side.index()].sole_pose.translation.vector = s.position;
        if t - t0 >= 0.6 - 1e-9 {
            feet[side.index()].fz = 900.0;
        }
        Some(t - t0)
    }

    fn step(side: Side, x: f64, y: f64) -> Footstep {
        Footstep {
            side,
            sole_pose: pose(x, y),
            swing_time: 0.6,
            transfer_time: 0.25,
            swing_height: 0.1,
            foothold: sole(),
            foothold_kind: FootholdKind::Full,
            explore: false,
        }
    }

    /// Walk a plan with an ideal foot that lands exactly when the swing ends.
    #[test]
    fn walks_through_the_phases_and_ends_standing() {
        let mut feet = standing_feet();
        let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
        let plan = vec![
            step(Side::Left, 0.3, 0.12),
            step(Side::Right, 0.6, -0.12),
            step(Side::Left, 0.6, 0.12),
        ];
        assert!(w.start_plan(plan.clone(), 0.0));
        let dt = 1e-3;
        let mut t = 0.0;
        let mut touchdowns = vec![];
        let mut finished = false;
        let mut swing_start: Option<f64> = None;
        while t < 10.0 && !(finished && w.is_standing()) {
            t += dt;
            let out = w.step(t, &feet, None);
            if let Some(elapsed) = follow_swing(&mut feet, &out, &mut swing_start, t) {
                // ideal landing at the end of the planned swing, never by overrun
                assert!(elapsed < 0.6 + 2.0 * dt, "landing was not detected");
            }
            if let Some(step) = out.touchdown {
                touchdowns.push(step.side);
                swing_start = None;
            }
            finished |= out.plan_finished;
            assert!(out.icp.icp.iter().all(|v| v.is_finite()));
        }
        assert_eq!(touchdowns, vec![Side::Left, Side::Right, Side::Left]);
        assert!(w.is_standing());
        let mid = (w.planted()[0].translation.vector + w.planted()[1].translation.vector) / 2.0;
        assert!((mid.xy() - Vector2::new(0.6, 0.0)).norm() < 1e-9);
    }

    /// The ICP reference stays inside the support polygon in single support on full feet
    /// (the plan is feasible), and ends between the final feet.
    #[test]
    fn icp_reference_respects_single_support() {
        let feet = [
            FootSense {
                sole_pose: pose(0.0, 0.12),
                fz: 900.0,
                exploring: false,
            },
            FootSense {
                sole_pose: pose(0.0, -0.12),
                fz: 0.0,
                exploring: false,
            },
        ];
        let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
        w.start_plan(vec![step(Side::Right, 0.3, -0.12)], 0.0);
        let mut t = 0.0;
        while t < 0.84 {
            t += 1e-3;
            let out = w.step(t, &feet, None);
            if matches!(out.phase, Phase::Swing { .. }) {
                // the desired CMP sits on the stance foothold
                assert!(out.support_polygon.signed_distance(&out.icp.cmp) <= 1e-9);
            }
        }
    }

    /// The planted feet are at these x [left, right].
    fn assert_feet_at(w: &Walking, left_x: f64, right_x: f64) {
        let [l, r] = w.planted().map(|p| p.translation.vector);
        assert!(
            (l.x - left_x).abs() < 1e-9 && (r.x - right_x).abs() < 1e-9,
            "feet at {l:?} {r:?}"
        );
    }

    /// Walk a 6-step plan of 0.3 m strides and request a stop when `stop_when` says so;
    /// the swings started after the stop, and the walking at the end.
    fn walk_and_stop(
        kind: FootholdKind,
        settings: WalkingSettings,
        mut stop_when: impl FnMut(&WalkingOutput, f64) -> bool,
    ) -> (usize, Walking) {
        let mut feet = standing_feet();
        let mut w = Walking::new(settings, &feet, [sole(), sole()], 0.0);
        let plan: Vec<Footstep> = (0..6)
            .map(|i| {
                let side = if i % 2 == 0 { Side::Left } else { Side::Right };
                let y = if i % 2 == 0 { 0.12 } else { -0.12 };
                Footstep {
                    foothold_kind: kind,
                    ..step(side, 0.3 * (i + 1) as f64, y)
                }
            })
            .collect();
        assert!(w.start_plan(plan, 0.0));
        let (dt, mut t) = (1e-3, 0.0);
        let (mut stopped, mut swings_after_stop, mut swing_start) = (false, 0, None);
        while t < 8.0 {
            t += dt;
            let out = w.step(t, &feet, None);
            if stopped && swing_start.is_none() && matches!(out.phase, Phase::Swing { .. }) {
                swings_after_stop += 1;
            }
            follow_swing(&mut feet, &out, &mut swing_start, t);
            if out.touchdown.is_some() {
                swing_start = None;
            }
            if !stopped && stop_when(&out, t) {
                w.request_stop();
                stopped = true;
            }
        }
        assert!(stopped && w.is_standing());
        (swings_after_stop, w)
    }

    /// In a weight shift, early or late, the ICP is on its way to the stance foot: the
    /// planned step is taken, then the square-up.
    #[test]
    fn a_stop_in_a_transfer_takes_its_step_then_squares_up() {
        for into_transfer in [0.02, 0.2] {
            let mut transfer_start = None;
            let (swings, w) =
                walk_and_stop(FootholdKind::Full, WalkingSettings::default(), |out, t| {
                    if out.phase != (Phase::Transfer { step: 2 }) {
                        return false;
                    }
                    let t0 = *transfer_start.get_or_insert(t);
                    t - t0 > into_transfer
                });
            assert_eq!(swings, 2, "stopped {into_transfer} s into the transfer");
            // step 2 put the left foot at 0.9; the right came beside it
            assert_feet_at(&w, 0.9, 0.9);
        }
    }

    /// On line footholds, or with the square-up switched off, the stop stands in the
    /// double support after the swing under way.
    #[test]
    fn a_stop_on_lines_stands_where_the_feet_are() {
        let no_square_up = WalkingSettings {
            square_up_on_stop: false,
            ..WalkingSettings::default()
        };
        for (kind, settings) in [
            (FootholdKind::Line, WalkingSettings::default()),
            (FootholdKind::Full, no_square_up),
        ] {
            let (swings, w) = walk_and_stop(kind, settings, |out, _| {
                out.phase == (Phase::Swing { step: 1 })
            });
            assert_eq!(swings, 0, "{kind:?}");
            assert_feet_at(&w, 0.3, 0.6);
        }
    }

    #[test]
    fn stop_request_ends_at_double_support() {
        let feet = standing_feet();
        let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
        w.start_plan(
            vec![step(Side::Left, 0.3, 0.12), step(Side::Right, 0.6, -0.12)],
            0.0,
        );
        w.request_stop();
        let out = w.step(0.001, &feet, None);
        assert_eq!(out.phase, Phase::ToStanding);
        assert!(out.swing.is_none());
    }

    /// A stop during a swing lets the foot land, squares the trailing foot up beside it,
    /// and brings the ICP to rest between the feet, its reference without a jump.
    #[test]
    fn a_stop_in_swing_returns_the_icp_continuously_and_comes_to_rest() {
        let mut feet = standing_feet();
        let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
        let plan: Vec<Footstep> = (0..6)
            .map(|i| {
                let side = if i % 2 == 0 { Side::Left } else { Side::Right };
                let y = if i % 2 == 0 { 0.12 } else { -0.12 };
                step(side, 0.3 * (i + 1) as f64, y)
            })
            .collect();
        assert!(w.start_plan(plan, 0.0));
        let dt = 1e-3;
        let mut t = 0.0;
        let mut last_icp = None::<Vector2<f64>>;
        let mut stopped = false;
        let mut largest_jump: f64 = 0.0;
        let mut swing_start = None;
        let mut swings_after_stop = 0;
        while t < 8.0 {
            t += dt;
            let out = w.step(t, &feet, None);
            if stopped && swing_start.is_none() && matches!(out.phase, Phase::Swing { .. }) {
                swings_after_stop += 1;
            }
            if let Some(elapsed) = follow_swing(&mut feet, &out, &mut swing_start, t) {
                // Stop in the middle of the second swing.
                if !stopped && out.phase == (Phase::Swing { step: 1 }) && elapsed > 0.3 {
                    w.request_stop();
                    stopped = true;
                }
            }
            if out.touchdown.is_some() {
                swing_start = None;
            }
            if let (Some(prev), true) = (last_icp, stopped) {
                largest_jump = largest_jump.max((out.icp.icp - prev).norm());
            }
            last_icp = Some(out.icp.icp);
        }
        assert!(stopped && w.is_standing());
        // Two steps taken, the right foot at 0.6; then one square-up step brings the left
        // foot beside it, `square_up_width` across.
        assert_eq!(swings_after_stop, 1);
        let [l, r] = w.planted().map(|p| p.translation.vector);
        assert!(
            (l.x - 0.6).abs() < 1e-9 && (r.x - 0.6).abs() < 1e-9,
            "{l:?} {r:?}"
        );
        assert!((l.y - r.y - WalkingSettings::default().square_up_width).abs() < 1e-9);
        // At 1 kHz a continuous reference moves well under a millimetre a tick.
        assert!(largest_jump < 1e-3, "ICP reference jumped {largest_jump} m");
        let end = w.step(t + dt, &feet, None);
        let rest = midpoint(w.planted(), w.footholds(), None);
        assert!((end.icp.icp - rest).norm() < 1e-6);
        assert!(end.icp.icp_velocity.norm() < 1e-9);
    }

    /// Standing feet and a walk of two steps, the first (left, 0.3 m) to be explored.
    fn walking_onto_an_explored_step() -> (Walking, [FootSense; 2]) {
        let feet = standing_feet();
        let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
        let mut first = step(Side::Left, 0.3, 0.12);
        first.explore = true;
        w.start_plan(vec![first, step(Side::Right, 0.3, -0.12)], 0.0);
        (w, feet)
    }

    /// A step that asks for exploration: after its touchdown the weight holds part way
    /// onto the new foot until the explorer says it is done, and only then shifts.
    #[test]
    fn an_exploring_touchdown_holds_until_exploration_ends() {
        let (mut w, mut feet) = walking_onto_an_explored_step();
        let (dt, mut t) = (1e-3, 0.0);
        let mut swing_start = None;
        let mut landed = None;
        let mut explore_end = 2.0;
        let mut held_icp = vec![];
        let mut second_swing = None;
        while t < 6.0 && second_swing.is_none() {
            t += dt;
            // the explorer runs for 1.5 s after the touchdown
            feet[0].exploring = landed.is_some_and(|t0| t < t0 + 1.5);
            let out = w.step(t, &feet, None);
            follow_swing(&mut feet, &out, &mut swing_start, t);
            if out.touchdown.is_some() {
                landed = Some(t);
                explore_end = t + 1.5;
                swing_start = None;
            }
            match out.phase {
                Phase::Explore { step } => {
                    assert_eq!(step, 1);
                    // the step after the hold is a second away: not in the safe area
                    assert!(
                        out.next_foothold.is_empty(),
                        "a next foothold while exploring"
                    );
                    // the reference comes to rest within 1.2 s of the touchdown
                    if t > explore_end - 0.3 {
                        held_icp.push(out.icp.icp);
                    }
                }
                Phase::Swing { step: 1 } => {
                    assert!(
                        !out.next_foothold.is_empty(),
                        "no next foothold in the swing"
                    );
                    second_swing = Some(t)
                }
                _ => {}
            }
        }
        let landed = landed.expect("the first step landed");
        let second = second_swing.expect("the second step started");
        // the hold lasts as long as the exploration, then the usual weight shift
        let shift = second - landed;
        assert!(
            (shift - (1.5 + 0.25)).abs() < 0.01,
            "second swing {shift:.3} s after landing"
        );
        // the ICP reference rests half way between the feet's CMPs while exploring
        let (a, b) = (held_icp[0], *held_icp.last().unwrap());
        assert!(
            (a - b).norm() < 1e-3,
            "the held ICP moved from {a:?} to {b:?}"
        );
        let rest = midpoint(w.planted(), w.footholds(), None);
        assert!((b - rest).norm() < 0.01, "held at {b:?}, not near {rest:?}");
    }

    /// The hold of an exploring touchdown starts where the swing's ICP reference was: at
    /// the touchdown the reference moves well under a millimetre, as in any other tick.
    #[test]
    fn an_exploring_touchdown_keeps_the_icp_reference_continuous() {
        let (mut w, mut feet) = walking_onto_an_explored_step();
        let (dt, mut t) = (1e-3, 0.0);
        let mut swing_start = None;
        let mut last_icp = Vector2::zeros();
        let mut jump = None;
        while jump.is_none() && t < 4.0 {
            t += dt;
            let out = w.step(t, &feet, None);
            follow_swing(&mut feet, &out, &mut swing_start, t);
            if out.touchdown.is_some() {
                assert!(
                    matches!(out.phase, Phase::Explore { step: 1 }),
                    "{:?}",
                    out.phase
                );
                jump = Some((out.icp.icp - last_icp).norm());
            }
            last_icp = out.icp.icp;
        }
        let jump = jump.expect("the first step landed");
        assert!(
            jump < 1e-3,
            "ICP reference jumped {jump} m at the touchdown"
        );
    }

    /// A landing with the ICP outside both feet (pushed) walks on without exploring;
    /// the same landing with the ICP between the feet explores.
    #[test]
    fn a_landing_with_the_icp_outside_the_feet_walks_on_unexplored() {
        let landing_phase = |icp: Vector2<f64>| {
            let (mut w, mut feet) = walking_onto_an_explored_step();
            let (dt, mut t) = (1e-3, 0.0);
            let mut swing_start = None;
            while t < 4.0 {
                t += dt;
                let out = w.step(t, &feet, Some(icp));
                follow_swing(&mut feet, &out, &mut swing_start, t);
                if let Some(landed) = out.touchdown {
                    return (landed.explore, out.phase);
                }
            }
            panic!("no landing");
        };
        let (explore, phase) = landing_phase(Vector2::new(0.15, 0.0));
        assert!(
            explore && matches!(phase, Phase::Explore { step: 1 }),
            "{phase:?}"
        );
        let (explore, phase) = landing_phase(Vector2::new(0.15, 0.5));
        assert!(
            !explore && matches!(phase, Phase::Transfer { step: 1 }),
            "{phase:?}"
        );
    }

    /// Walks three line steps; at the first touchdown exploration finds `found` (sole
    /// frame) under the left foot. Returns the walk once a step is inserted or 3 s on.
    fn walk_onto_found_line(found: ConvexPolygon) -> Walking {
        let mut feet = standing_feet();
        let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
        let on_line = |side, x, y| Footstep {
            foothold: sole().chord(&Vector2::zeros(), &Vector2::new(1.0, 0.0)),
            foothold_kind: FootholdKind::Line,
            explore: true,
            ..step(side, x, y)
        };
        let plan = vec![
            on_line(Side::Left, 0.2, 0.12),
            on_line(Side::Right, 0.4, -0.12),
            on_line(Side::Left, 0.6, 0.12),
        ];
        w.start_plan(plan, 0.0);
        let (dt, mut t) = (1e-3, 0.0);
        let mut swing_start = None;
        let mut landed = false;
        while t < 3.0 && w.steps().len() == 3 {
            t += dt;
            let out = w.step(t, &feet, None);
            follow_swing(&mut feet, &out, &mut swing_start, t);
            if out.touchdown.is_some() {
                landed = true;
                swing_start = None;
                w.set_foothold(Side::Left, found, FootholdKind::Line);
            }
        }
        assert!(landed, "the first step never landed");
        w
    }

    /// The left foot lands on a line that exploration finds 2 cm to the right of its
    /// ankle: the walk inserts a step of the same foot, 2 cm to the right, onto the same
    /// line, and the later left step onto that edge moves with it; the right's does not.
    #[test]
    fn a_line_found_off_the_ankle_is_stepped_onto_again() {
        let line = sole().chord(&Vector2::new(0.0, -0.02), &Vector2::new(1.0, 0.0));
        let w = walk_onto_found_line(line);
        let steps = w.steps();
        assert_eq!(steps.len(), 4, "no step was inserted");
        let restep = &steps[1];
        assert_eq!(restep.side, Side::Left);
        let moved = restep.sole_pose.translation.vector - w.planted()[0].translation.vector;
        assert!(
            (moved - Vector3::new(0.0, -0.02, 0.0)).norm() < 1e-9,
            "moved {moved}"
        );
        assert!(restep.explore && restep.foothold_kind == FootholdKind::Line);
        assert!(restep.foothold.vertices().iter().all(|v| v.y.abs() < 1e-9));
        // the next left step onto the same edge moves with it; the right step does not
        assert!((steps[3].sole_pose.translation.y - (0.12 - 0.02)).abs() < 1e-9);
        assert!((steps[2].sole_pose.translation.y + 0.12).abs() < 1e-9);
        assert_eq!(w.phase(), Phase::Transfer { step: 1 });
    }

    /// A line under the ankle's side that ends 3 cm ahead of it (the stone ends there)
    /// is walked on as it is: only the distance across a line asks for a re-step.
    #[test]
    fn a_line_ending_ahead_of_the_ankle_is_not_stepped_onto_again() {
        let whole = sole().chord(&Vector2::new(0.0, 0.004), &Vector2::new(1.0, 0.0));
        let v = whole.vertices();
        let (back, front) = if v[0].x < v[1].x {
            (v[0], v[1])
        } else {
            (v[1], v[0])
        };
        let ahead = Vector2::new(0.03, back.y);
        let line = ConvexPolygon::hull(&[ahead, front]);
        assert!(line.closest_point(&Vector2::zeros()).norm() > 0.02);
        let w = walk_onto_found_line(line);
        assert_eq!(w.steps().len(), 3, "a step was inserted");
        // the walk went on to the right foot's step and beyond
        assert!(
            matches!(w.phase(), Phase::Swing { step } | Phase::Transfer { step } if step >= 1),
            "{:?}",
            w.phase()
        );
    }

    /// A stance found to be a line where the plan expected the full sole swings the next
    /// foot in `found_hinge_swing_time`; one the plan knew to be a line keeps the plan's
    /// swing time (the planner timed it), and so does a full stance.
    #[test]
    fn a_swing_off_a_line_the_plan_did_not_know_of_is_fast() {
        let line = sole().chord(&Vector2::zeros(), &Vector2::new(1.0, 0.0));
        let next_swing_time = |planned: FootholdKind, found: FootholdKind| {
            let mut feet = standing_feet();
            let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
            // explored, as the controller finds what a foothold is while exploring it
            let first = Footstep {
                foothold_kind: planned,
                explore: true,
                ..step(Side::Left, 0.2, 0.12)
            };
            w.start_plan(vec![first, step(Side::Right, 0.4, -0.12)], 0.0);
            let (dt, mut t) = (1e-3, 0.0);
            let mut swing_start = None;
            while t < 3.0 && w.phase() != (Phase::Transfer { step: 1 }) {
                t += dt;
                let out = w.step(t, &feet, None);
                follow_swing(&mut feet, &out, &mut swing_start, t);
                if out.touchdown.is_some() {
                    swing_start = None;
                    let hold = if found == FootholdKind::Line {
                        line
                    } else {
                        sole()
                    };
                    w.set_foothold(Side::Left, hold, found);
                }
            }
            assert_eq!(w.phase(), Phase::Transfer { step: 1 });
            w.steps()[1].swing_time
        };
        let fast = WalkingSettings::default().found_hinge_swing_time;
        let found_line = next_swing_time(FootholdKind::Full, FootholdKind::Line);
        assert!((found_line - fast).abs() < 1e-12, "{found_line}");
        let known_line = next_swing_time(FootholdKind::Line, FootholdKind::Line);
        assert!((known_line - 0.6).abs() < 1e-12, "{known_line}");
        let full = next_swing_time(FootholdKind::Full, FootholdKind::Full);
        assert!((full - 0.6).abs() < 1e-12, "{full}");
    }

    /// Standing feet and a walk committed to two steps, the left foot first onto a post.
    fn two_step_walk() -> ([FootSense; 2], Walking) {
        let feet = standing_feet();
        let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
        let onto_a_post = Footstep {
            foothold_kind: FootholdKind::Point,
            ..step(Side::Left, 0.3, 0.12)
        };
        w.start_plan(vec![onto_a_post, step(Side::Right, 0.6, -0.12)], 0.0);
        (feet, w)
    }

    /// A foot that bounces off its target just after touchdown is not planted: the step
    /// swings on, over its target and down onto it, and lands again.
    #[test]
    fn a_foot_that_bounces_off_its_landing_swings_on_to_its_target() {
        let (mut feet, mut w) = two_step_walk();
        let (dt, mut t) = (1e-3, 0.0);
        let mut swing_start = None;
        let mut touchdowns = vec![];
        let mut resumed_at = None;
        while t < 3.0 && touchdowns.len() < 2 {
            t += dt;
            let out = w.step(t, &feet, None);
            if let (Some((Side::Left, sample)), Some(t0)) = (out.swing, touchdowns.first()) {
                // swinging again after the bounce: at the target, going down
                let target = Vector3::new(0.3, 0.12, 0.0);
                resumed_at.get_or_insert(t);
                assert!((sample.position.xy() - target.xy()).norm() < 1e-9);
                assert!(sample.velocity.z <= 0.0 && sample.position.z <= 1e-12);
                // the foot comes down 0.1 s after it bounced
                feet[0].sole_pose.translation.vector = sample.position;
                feet[0].fz = if t - t0 > 0.12 { 900.0 } else { 0.0 };
                continue;
            }
            follow_swing(&mut feet, &out, &mut swing_start, t);
            if out.touchdown.is_some() {
                touchdowns.push(t);
                swing_start = None;
            }
            if touchdowns.len() == 1 && t - touchdowns[0] > 0.005 {
                // bounced 5 mm up, 2 cm behind the target
                feet[0].fz = 5.0;
                feet[0].sole_pose = pose(0.28, 0.12);
                feet[0].sole_pose.translation.z = 0.005;
            }
        }
        let resumed = resumed_at.expect("the step swung on after the bounce");
        assert!(
            resumed - touchdowns[0] < 0.05,
            "resumed after {} s",
            resumed - touchdowns[0]
        );
        assert_eq!(touchdowns.len(), 2, "landed again");
        assert_eq!(w.phase(), Phase::Transfer { step: 1 });
        // planted where it landed the second time: on the target
        assert!((w.planted()[0].translation.vector.xy() - Vector2::new(0.3, 0.12)).norm() < 1e-6);
    }

    /// A foot that stays down after its touchdown is planted as before, lightly loaded
    /// or with its load flickering off and on (as on a post), as long as it does not rise.
    #[test]
    fn a_foot_that_stays_down_is_not_taken_for_a_bounce() {
        let (mut feet, mut w) = two_step_walk();
        let (dt, mut t) = (1e-3, 0.0);
        let mut swing_start = None;
        let mut landed: Option<f64> = None;
        while t < 2.0 {
            t += dt;
            let out = w.step(t, &feet, None);
            if landed.is_some() && out.swing.is_some_and(|(s, _)| s == Side::Left) {
                panic!("swinging again at {t}");
            }
            if let Some(t0) = landed {
                // unloaded 40 ms of every 60, at the height it landed
                let ms = ((t - t0) * 1e3).round() as i64;
                feet[0].fz = if ms % 60 < 40 { 0.0 } else { 300.0 };
                continue;
            }
            follow_swing(&mut feet, &out, &mut swing_start, t);
            if out.touchdown.is_some() {
                landed = Some(t);
            }
        }
        assert!(landed.is_some());
    }

    /// The time the right foot lifts off, after the left "lands" where it stands on a
    /// `stance` foothold, with the measured ICP `icp_error(t)` [m] beside the reference.
    fn lift_off_time(stance: FootholdKind, icp_error: impl Fn(f64) -> f64) -> f64 {
        let mut feet = standing_feet();
        let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
        let mut first = step(Side::Left, 0.0, 0.12);
        first.foothold_kind = stance;
        w.start_plan(vec![first, step(Side::Right, 0.2, -0.12)], 0.0);
        let (dt, mut t) = (1e-3, 0.0);
        let mut swing_start = None;
        while t < 5.0 {
            t += dt;
            let reference = w.icp_plan.evaluate(w.plan_time(t)).icp;
            let icp = reference + Vector2::new(0.0, icp_error(t));
            let out = w.step(t, &feet, Some(icp));
            follow_swing(&mut feet, &out, &mut swing_start, t);
            if out.touchdown.is_some() {
                swing_start = None;
            }
            if let Phase::Swing { step: 1 } = out.phase {
                return t;
            }
        }
        panic!("the right foot never lifted off");
    }

    /// Lifting a foot off a line stance waits, with the reference held still, until the
    /// ICP is within the settle tolerance, at most `max_settle_time`.
    #[test]
    fn a_line_stance_waits_for_the_icp_before_lifting_off() {
        let settings = WalkingSettings::default();
        // 2 cm off: past the line stance's settle tolerance, within a full stance's
        let off = 0.5 * (settings.settle_tolerance + settings.lift_off_icp_tolerance);
        let on_track = lift_off_time(FootholdKind::Line, |_| 0.0);
        let off_track = lift_off_time(FootholdKind::Line, |_| off);
        assert!(
            (off_track - on_track - settings.max_settle_time).abs() < 0.01,
            "lift-off {on_track:.3} s on track, {off_track:.3} s {off} m off"
        );
    }

    /// An ICP running away from the held reference ends the wait off a line stance once
    /// it is `settle_divergence` past the nearest it came; off a full stance, where the
    /// CMP can bring it back, the wait goes on.
    #[test]
    fn a_line_stance_lifts_off_when_the_icp_runs_away() {
        let settings = WalkingSettings::default();
        let on_track = lift_off_time(FootholdKind::Line, |_| 0.0);
        let rate = 0.1; // m/s, from the end of the nominal weight shift
        let running = |base: f64| move |t: f64| base + rate * (t - on_track).max(0.0);
        let line = lift_off_time(FootholdKind::Line, running(0.02));
        let expected = on_track + settings.settle_divergence / rate;
        assert!(
            (line - expected).abs() < 0.01,
            "off a line lifted at {line:.3} s, expected {expected:.3} s"
        );
        // beyond a full stance's tolerance from late in the weight shift: waits the whole
        // settle time
        let on_track = lift_off_time(FootholdKind::Full, |_| 0.0);
        let late = |t: f64| {
            if t < on_track - 0.1 {
                0.0
            } else {
                0.04 + rate * (t - on_track).max(0.0)
            }
        };
        let full = lift_off_time(FootholdKind::Full, late);
        let expected = on_track + settings.max_settle_time;
        assert!(
            (full - expected).abs() < 0.01,
            "off a full stance lifted at {full:.3} s, expected {expected:.3} s"
        );
    }
}
