//! Checking a committed footstep plan before walking it (DESIGN §2, issue 6): its age,
//! that it starts from where the feet are, and that every step is within reach of the
//! foot it steps from. A rejected plan gets a reason the operator can read.

use super::footstep::{Footstep, Side};
use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanCheckSettings {
    /// Plans older than this (by their utime against the robot's) are stale [s]. Above
    /// the planner's 12 s budget: beside another session on two cores a plan onto
    /// `random-lines` took 9.4 s and was refused at 5 s. A plan that is old but still
    /// starts from where the feet are is safe to walk; the start check refuses the rest.
    pub max_age: f64,
    /// The plan's start feet may differ from the current feet by this much [m]...
    pub start_position_tolerance: f64,
    /// ...and this much in yaw [rad].
    pub start_yaw_tolerance: f64,
    /// Reach from the stance foot to the next step, horizontally [m].
    pub max_step_reach: f64,
    /// Minimum lateral distance between the feet [m], to avoid leg collisions.
    pub min_step_width: f64,
    pub max_step_height: f64,
    pub max_step_yaw: f64,
    pub min_swing_time: f64,
    pub max_swing_time: f64,
    pub max_swing_height: f64,
    pub max_steps: usize,
}

impl Default for PlanCheckSettings {
    fn default() -> Self {
        Self {
            max_age: 20.0,
            start_position_tolerance: 0.05,
            start_yaw_tolerance: 10f64.to_radians(),
            max_step_reach: 0.6,
            min_step_width: 0.12,
            max_step_height: 0.3,
            max_step_yaw: 0.8,
            min_swing_time: 0.3,
            max_swing_time: 3.0,
            max_swing_height: 0.3,
            max_steps: 200,
        }
    }
}

/// Why a plan was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanRejection {
    #[error("plan is {age:.2} s old (limit {limit:.2} s)")]
    Stale { age: f64, limit: f64 },
    #[error("plan is from the future by {0:.2} s")]
    FromTheFuture(f64),
    #[error("plan has no steps")]
    Empty,
    #[error("plan has {0} steps (limit {1})")]
    TooLong(usize, usize),
    #[error("plan status says it is not walkable: {0}")]
    BadStatus(String),
    #[error("plan starts with the {side:?} foot {distance:.3} m / {yaw:.1} deg from where it is")]
    StartMismatch { side: Side, distance: f64, yaw: f64 },
    #[error("step {index}: {reason}")]
    Step { index: usize, reason: String },
    #[error("the controller is busy ({0}); stop first")]
    Busy(&'static str),
}

fn yaw_of(p: &Isometry3<f64>) -> f64 {
    p.rotation.euler_angles().2
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
        - std::f64::consts::PI;
    d.abs()
}

/// Check `steps` against where the feet are now. `age` is robot time minus plan time [s].
pub fn check_plan(
    settings: &PlanCheckSettings,
    age: f64,
    plan_start: &[Isometry3<f64>; 2],
    current_feet: &[Isometry3<f64>; 2],
    steps: &[Footstep],
) -> Result<(), PlanRejection> {
    if !age.is_finite() || age > settings.max_age {
        return Err(PlanRejection::Stale {
            age,
            limit: settings.max_age,
        });
    }
    if age < -settings.max_age {
        return Err(PlanRejection::FromTheFuture(-age));
    }
    if steps.is_empty() {
        return Err(PlanRejection::Empty);
    }
    if steps.len() > settings.max_steps {
        return Err(PlanRejection::TooLong(steps.len(), settings.max_steps));
    }
    for side in [Side::Left, Side::Right] {
        let (a, b) = (&plan_start[side.index()], &current_feet[side.index()]);
        let distance = (a.translation.vector - b.translation.vector).norm();
        let yaw = angle_diff(yaw_of(a), yaw_of(b));
        if !(distance <= settings.start_position_tolerance && yaw <= settings.start_yaw_tolerance) {
            return Err(PlanRejection::StartMismatch {
                side,
                distance,
                yaw: yaw.to_degrees(),
            });
        }
    }
    let mut feet = *current_feet;
    let mut last_side: Option<Side> = None;
    for (index, s) in steps.iter().enumerate() {
        let fail = |reason: String| Err(PlanRejection::Step { index, reason });
        let p = s.sole_pose.translation.vector;
        let finite = p.iter().all(|v| v.is_finite())
            && s.sole_pose.rotation.coords.iter().all(|v| v.is_finite())
            && [s.swing_time, s.transfer_time, s.swing_height]
                .iter()
                .all(|v| v.is_finite());
        if !finite {
            return fail("non-finite pose or timing".into());
        }
        if last_side == Some(s.side) {
            return fail(format!("{:?} foot steps twice in a row", s.side));
        }
        if !(settings.min_swing_time..=settings.max_swing_time).contains(&s.swing_time) {
            return fail(format!(
                "swing time {:.2} s outside [{}, {}] s",
                s.swing_time, settings.min_swing_time, settings.max_swing_time
            ));
        }
        if !(s.transfer_time > 0.0 && s.transfer_time <= settings.max_swing_time) {
            return fail(format!(
                "transfer time {:.2} s is not positive and bounded",
                s.transfer_time
            ));
        }
        if !(0.0..=settings.max_swing_height).contains(&s.swing_height) {
            return fail(format!(
                "swing height {:.2} m outside [0, {}] m",
                s.swing_height, settings.max_swing_height
            ));
        }
        // The step lands relative to the stance foot (the other one).
        let stance = feet[s.side.other().index()];
        let rel = stance.inverse() * s.sole_pose;
        let d: Vector3<f64> = rel.translation.vector;
        if d.xy().norm() > settings.max_step_reach {
            return fail(format!(
                "{:.2} m from the stance foot (reach {:.2} m)",
                d.xy().norm(),
                settings.max_step_reach
            ));
        }
        let lateral = if s.side == Side::Left { d.y } else { -d.y };
        if lateral < settings.min_step_width {
            return fail(format!(
                "only {:.2} m beside the stance foot (min {:.2} m): legs would cross",
                lateral, settings.min_step_width
            ));
        }
        if d.z.abs() > settings.max_step_height {
            return fail(format!(
                "{:.2} m up or down (limit {:.2} m)",
                d.z, settings.max_step_height
            ));
        }
        if angle_diff(yaw_of(&rel), 0.0) > settings.max_step_yaw {
            return fail(format!(
                "turns {:.0} deg against the stance foot (limit {:.0})",
                yaw_of(&rel).to_degrees(),
                settings.max_step_yaw.to_degrees()
            ));
        }
        feet[s.side.index()] = s.sole_pose;
        last_side = Some(s.side);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::footstep::FootholdKind;
    use super::*;
    use crate::polygon::ConvexPolygon;
    use nalgebra::{Translation3, UnitQuaternion, Vector2};

    fn pose(x: f64, y: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        )
    }

    fn step(side: Side, x: f64, y: f64) -> Footstep {
        Footstep {
            side,
            sole_pose: pose(x, y, 0.0),
            swing_time: 0.6,
            transfer_time: 0.25,
            swing_height: 0.1,
            foothold: ConvexPolygon::hull(&[Vector2::new(0.0, 0.0)]),
            foothold_kind: FootholdKind::Full,
            explore: false,
        }
    }

    fn feet() -> [Isometry3<f64>; 2] {
        [pose(0.0, 0.12, 0.0), pose(0.0, -0.12, 0.0)]
    }

    #[test]
    fn a_good_plan_passes() {
        let steps = [
            step(Side::Left, 0.3, 0.12),
            step(Side::Right, 0.6, -0.12),
            step(Side::Left, 0.6, 0.12),
        ];
        assert_eq!(
            check_plan(&PlanCheckSettings::default(), 0.1, &feet(), &feet(), &steps),
            Ok(())
        );
    }

    #[test]
    fn stale_foreign_and_unreachable_plans_are_refused_with_reasons() {
        let s = PlanCheckSettings::default();
        let steps = [step(Side::Left, 0.3, 0.12)];
        assert!(matches!(
            check_plan(&s, 30.0, &feet(), &feet(), &steps),
            Err(PlanRejection::Stale { .. })
        ));
        let elsewhere = [pose(2.0, 0.12, 0.0), pose(2.0, -0.12, 0.0)];
        let e = check_plan(&s, 0.1, &elsewhere, &feet(), &steps).unwrap_err();
        assert!(
            matches!(
                e,
                PlanRejection::StartMismatch {
                    side: Side::Left,
                    ..
                }
            ),
            "{e}"
        );
        let far = [step(Side::Left, 1.5, 0.12)];
        let e = check_plan(&s, 0.1, &feet(), &feet(), &far).unwrap_err();
        assert!(e.to_string().contains("step 0"), "{e}");
        let crossing = [step(Side::Left, 0.2, -0.2)];
        assert!(check_plan(&s, 0.1, &feet(), &feet(), &crossing)
            .unwrap_err()
            .to_string()
            .contains("cross"));
        let twice = [step(Side::Left, 0.3, 0.12), step(Side::Left, 0.5, 0.12)];
        assert!(check_plan(&s, 0.1, &feet(), &feet(), &twice)
            .unwrap_err()
            .to_string()
            .contains("twice"));
        let mut nan = step(Side::Left, 0.3, 0.12);
        nan.swing_time = f64::NAN;
        assert!(check_plan(&s, 0.1, &feet(), &feet(), &[nan]).is_err());
        assert_eq!(
            check_plan(&s, 0.1, &feet(), &feet(), &[]),
            Err(PlanRejection::Empty)
        );
    }
}
