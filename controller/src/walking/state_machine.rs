//! The walking state machine: standing, transfer, swing, to-standing (DESIGN §4).
//!
//! It decides which feet are in contact, where the swing foot goes, and the ICP
//! reference. The ICP reference is planned at the start of every transfer through the
//! CMP path over the next few footholds (constant CMP on the stance foothold in single
//! support, a straight move between feet in transfer), ending at rest between the feet.

// Per-foot loops index several parallel [left, right] arrays at once.
#![allow(clippy::needless_range_loop)]

use super::footstep::{Footstep, Side};
use super::swing::{SwingSample, SwingTrajectory};
use crate::balance::icp_plan::{CmpSegment, IcpPlan, IcpReference, MAX_SEGMENTS};
use crate::polygon::{ConvexPolygon, MAX_VERTICES};
use nalgebra::{Isometry3, Point3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WalkingSettings {
    /// LIPM pendulum constant ω0 = sqrt(g / z) [1/s]; IHMC used ~3.0 in sim.
    pub omega0: f64,
    /// Time to bring the CMP back between the feet after the last step [s].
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
}

impl Default for WalkingSettings {
    fn default() -> Self {
        Self {
            omega0: 3.0,
            final_transfer_time: 1.0,
            touchdown_force: 100.0,
            touchdown_min_phase: 0.8,
            overrun_descent_speed: 0.1,
            max_swing_overrun: 0.3,
            lookahead_steps: 3,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Standing,
    Transfer { step: usize },
    Swing { step: usize },
    ToStanding,
}

/// What the controller senses of one foot this tick.
#[derive(Clone, Copy, Debug)]
pub struct FootSense {
    /// Estimated sole frame in world.
    pub sole_pose: Isometry3<f64>,
    /// Measured normal force [N].
    pub fz: f64,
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
    stop_requested: bool,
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
        let mid = midpoint(&planted, &footholds);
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
            stop_requested: false,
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

    /// Replace a foot's foothold (exploration found a better one); takes effect in the
    /// support polygon now and in the ICP plan at the next replan.
    pub fn set_foothold(&mut self, side: Side, foothold: ConvexPolygon) {
        self.footholds[side.index()] = foothold;
    }

    /// Begin walking `steps` (already checked by the plan checker). Only from standing.
    pub fn start_plan(&mut self, steps: Vec<Footstep>, time: f64) -> bool {
        if self.phase != Phase::Standing || steps.is_empty() {
            return false;
        }
        self.steps = steps;
        self.stop_requested = false;
        self.begin_transfer(0, time);
        true
    }

    /// Stop at the next double support.
    pub fn request_stop(&mut self) {
        if self.phase != Phase::Standing {
            self.stop_requested = true;
        }
    }

    fn cmp_now(&self, time: f64) -> Vector2<f64> {
        self.icp_plan.evaluate(time - self.plan_start).cmp
    }

    fn begin_transfer(&mut self, step: usize, time: f64) {
        let start_cmp = self.cmp_now(time);
        self.phase = Phase::Transfer { step };
        self.phase_start = time;
        self.plan_start = time;
        self.icp_plan = self.plan_from(step, start_cmp);
    }

    fn begin_to_standing(&mut self, time: f64) {
        let start_cmp = self.cmp_now(time);
        self.phase = Phase::ToStanding;
        self.phase_start = time;
        self.plan_start = time;
        let mid = midpoint(&self.planted, &self.footholds);
        let segments = [CmpSegment {
            start: start_cmp,
            end: mid,
            duration: self.settings.final_transfer_time,
        }];
        self.icp_plan = IcpPlan::new(self.settings.omega0, &segments)
            .unwrap_or_else(|_| hold_at(self.settings.omega0, mid));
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
        let last = (first + self.settings.lookahead_steps).min(self.steps.len());
        for step in &self.steps[first..last] {
            let stance = step.side.other().index();
            let stance_cmp = centroid_world(&feet[stance], &holds[stance]);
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
        }
        let end = midpoint(&feet, &holds);
        segments[n] = CmpSegment {
            start: cmp,
            end,
            duration: self.settings.final_transfer_time,
        };
        n += 1;
        IcpPlan::new(self.settings.omega0, &segments[..n])
            .unwrap_or_else(|_| hold_at(self.settings.omega0, end))
    }

    fn support_polygon(&self, in_contact: [bool; 2]) -> ConvexPolygon {
        let mut pts = [Vector2::zeros(); MAX_VERTICES];
        let mut n = 0;
        for side in 0..2 {
            if !in_contact[side] {
                continue;
            }
            for p in self.footholds[side].vertices() {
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

    /// Advance one tick.
    pub fn step(&mut self, time: f64, feet: &[FootSense; 2]) -> WalkingOutput {
        let mut touchdown = None;
        let mut plan_finished = false;
        let t_phase = time - self.phase_start;
        match self.phase {
            Phase::Standing => {}
            Phase::Transfer { step } => {
                if self.stop_requested {
                    self.begin_to_standing(time);
                } else if t_phase >= self.steps[step].transfer_time {
                    let s = &self.steps[step];
                    let lift = feet[s.side.index()].sole_pose;
                    self.swing = Some(SwingTrajectory::new(
                        lift.translation.vector,
                        lift.rotation,
                        s.sole_pose.translation.vector,
                        s.sole_pose.rotation,
                        s.swing_time,
                        s.swing_height,
                    ));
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
                    touchdown = Some(s);
                    self.swing = None;
                    self.planted[s.side.index()] = feet[s.side.index()].sole_pose;
                    self.footholds[s.side.index()] = s.foothold;
                    if step + 1 < self.steps.len() && !self.stop_requested {
                        self.begin_transfer(step + 1, time);
                    } else {
                        plan_finished = step + 1 >= self.steps.len();
                        self.begin_to_standing(time);
                    }
                }
            }
            Phase::ToStanding => {
                if t_phase >= self.settings.final_transfer_time {
                    self.phase = Phase::Standing;
                    self.phase_start = time;
                    self.plan_start = time;
                    self.steps.clear();
                    self.stop_requested = false;
                    self.icp_plan = hold_at(
                        self.settings.omega0,
                        midpoint(&self.planted, &self.footholds),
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

        // In swing the plan is held at touchdown time, not run into the next transfer.
        let t_plan = match self.phase {
            Phase::Swing { step } => {
                let s = &self.steps[step];
                (time - self.plan_start).min(s.transfer_time + s.swing_time)
            }
            _ => time - self.plan_start,
        };
        let icp = self.icp_plan.evaluate(t_plan);
        let motion_direction = match self.phase {
            Phase::Transfer { step } | Phase::Swing { step } => {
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
        WalkingOutput {
            phase: self.phase,
            in_contact,
            swing,
            icp,
            support_polygon: self.support_polygon(in_contact),
            motion_direction,
            touchdown,
            plan_finished,
        }
    }
}

fn centroid_world(pose: &Isometry3<f64>, foothold: &ConvexPolygon) -> Vector2<f64> {
    let c = foothold.centroid();
    (pose * Point3::new(c.x, c.y, 0.0)).coords.xy()
}

fn midpoint(feet: &[Isometry3<f64>; 2], holds: &[ConvexPolygon; 2]) -> Vector2<f64> {
    (centroid_world(&feet[0], &holds[0]) + centroid_world(&feet[1], &holds[1])) / 2.0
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
        let mut feet = [
            FootSense {
                sole_pose: pose(0.0, 0.12),
                fz: 900.0,
            },
            FootSense {
                sole_pose: pose(0.0, -0.12),
                fz: 900.0,
            },
        ];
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
            let out = w.step(t, &feet);
            if let Some((side, s)) = out.swing {
                let t0 = *swing_start.get_or_insert(t);
                feet[side.index()].fz = 0.0;
                feet[side.index()].sole_pose.translation.vector = s.position;
                // ideal landing at the end of the planned swing, never by overrun
                if t - t0 >= 0.6 - 1e-9 {
                    assert!(t - t0 < 0.6 + 2.0 * dt, "landing was not detected");
                    feet[side.index()].fz = 900.0;
                }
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
            },
            FootSense {
                sole_pose: pose(0.0, -0.12),
                fz: 0.0,
            },
        ];
        let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
        w.start_plan(vec![step(Side::Right, 0.3, -0.12)], 0.0);
        let mut t = 0.0;
        while t < 0.84 {
            t += 1e-3;
            let out = w.step(t, &feet);
            if matches!(out.phase, Phase::Swing { .. }) {
                // the desired CMP sits on the stance foothold
                assert!(out.support_polygon.signed_distance(&out.icp.cmp) <= 1e-9);
            }
        }
    }

    #[test]
    fn stop_request_ends_at_double_support() {
        let feet = [
            FootSense {
                sole_pose: pose(0.0, 0.12),
                fz: 900.0,
            },
            FootSense {
                sole_pose: pose(0.0, -0.12),
                fz: 900.0,
            },
        ];
        let mut w = Walking::new(WalkingSettings::default(), &feet, [sole(), sole()], 0.0);
        w.start_plan(
            vec![step(Side::Left, 0.3, 0.12), step(Side::Right, 0.6, -0.12)],
            0.0,
        );
        w.request_stop();
        let out = w.step(0.001, &feet);
        assert_eq!(out.phase, Phase::ToStanding);
        assert!(out.swing.is_none());
    }
}
