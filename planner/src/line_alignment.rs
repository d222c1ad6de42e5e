//! Turning a planned sole to run along its line foothold.
//!
//! A line across the sole passes the ankle (the sole origin) at one point only: wherever
//! else the CoP moves along it, the weight acts beside the ankle, and this model's ankle
//! roll (45 N m) carries it only 2.5 cm off. On `random-lines` stance feet planned up to
//! 0.45 rad across their stone saturated the ankle roll and rolled off the edge late in
//! the next swing. Turned to run along the line, the sole carries the CoP along it with
//! the ankle pitch, as on `lines`.
//!
//! The turn is made on the found path, step by step, each within the reach of the feet
//! before and after it. Turning the candidates inside the search instead sent the
//! lattice steps from a turned stance off the stones: 5 of 8 seeds ran out of the
//! search's time budget (6 s then; 0.3 to 2 s without the turn).

use scenario::{FootholdKind, SolePose2, SoleShape, SupportScratch, TerrainGeometry};

use crate::foothold_expectation::{beside_the_ankle, expect_foothold, Expectation};
use crate::footstep_search::PathStep;
use crate::parameters::PlannerParameters;
use crate::step_reach::step_fits;
use crate::types::{wrap_angle, FootPose};

/// A line more than this across the sole is not turned to: the turn would be most of a
/// right angle, and a line under the toe or heel is a different foothold [rad].
pub const MAX_ALIGNING_TURN: f64 = 0.8;
/// A sole within this of its line's direction stays as it is [rad].
pub const ALIGNED_TOLERANCE: f64 = 0.02;
/// An ankle this close to its line stays where it is [m].
pub const ON_LINE_TOLERANCE: f64 = 0.002;
/// Shares of the turn tried, in order, until one fits.
const TURN_SHARES: [f64; 3] = [1.0, 0.66, 0.33];

/// The sole pose with its ankle on the line foothold `e` (judged at `pose`, or at the
/// pose it snapped to), at the line's point nearest it, and turned `share` of the way to
/// run along the line while its yaw stays within each `(yaw, max_turn)` of `limits`.
/// `None` when `e` is not a line, the sole is already on it and along it (or cannot turn
/// towards it), or the line is across the sole.
pub fn aligned_to_line(
    e: &Expectation,
    pose: &SolePose2,
    limits: &[(f64, f64)],
    share: f64,
) -> Option<SolePose2> {
    if e.region.kind != FootholdKind::Line {
        return None;
    }
    let [a, b] = e.region.line_sole?;
    let base = e.snapped.unwrap_or(*pose);
    // The line's direction nearest the sole's x axis.
    let mut across = (b[1] - a[1]).atan2(b[0] - a[0]);
    if across > std::f64::consts::FRAC_PI_2 {
        across -= std::f64::consts::PI;
    } else if across <= -std::f64::consts::FRAC_PI_2 {
        across += std::f64::consts::PI;
    }
    if across.abs() > MAX_ALIGNING_TURN {
        return None;
    }
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for &(yaw, max_turn) in limits {
        let d = wrap_angle(yaw - base.yaw);
        lo = lo.max(d - max_turn);
        hi = hi.min(d + max_turn);
    }
    if lo > hi {
        return None;
    }
    let turn = share * across.clamp(lo, hi);
    // The line's point nearest the ankle, on the line itself: the search lets a line end
    // up to `max_line_end_gap` short of the ankle, and the ankle slides onto it here.
    let hinge = beside_the_ankle(a, b).1;
    if turn.abs() < ALIGNED_TOLERANCE && hinge[0].hypot(hinge[1]) < ON_LINE_TOLERANCE {
        return None;
    }
    let hinge = base.to_world(hinge);
    Some(SolePose2::new(hinge[0], hinge[1], base.yaw + turn))
}

/// Turns every line step of `path` (from the feet `start`, [left, right]) along its line
/// as far as the steps before and after it still fit.
pub fn align_path_to_lines(
    path: &mut [PathStep],
    start: [FootPose; 2],
    start_exp: &[Expectation; 2],
    terrain: &TerrainGeometry,
    sole: &SoleShape,
    p: &PlannerParameters,
    scratch: &mut SupportScratch,
) {
    let mut feet = start;
    let mut feet_exp = start_exp.clone();
    for i in 0..path.len() {
        let s = path[i].side.index();
        if let Some(turned) = turned_step(path, i, &feet, &feet_exp, terrain, sole, p, scratch) {
            path[i] = turned;
        }
        feet[s] = path[i].pose;
        feet_exp[s] = path[i].expectation.clone();
    }
}

/// Step `i` turned along its line, if some share of the turn fits.
#[allow(clippy::too_many_arguments)]
fn turned_step(
    path: &[PathStep],
    i: usize,
    feet: &[FootPose; 2],
    feet_exp: &[Expectation; 2],
    terrain: &TerrainGeometry,
    sole: &SoleShape,
    p: &PlannerParameters,
    scratch: &mut SupportScratch,
) -> Option<PathStep> {
    let step = &path[i];
    let (s, o) = (step.side.index(), step.side.other().index());
    let (stance, stance_exp) = (&feet[o], &feet_exp[o]);
    let (lifted, lifted_exp) = (&feet[s], &feet_exp[s]);
    let (next, after) = (path.get(i + 1), path.get(i + 2));
    let max_turn = p.max_step_yaw - 1e-6;
    // Within reach of the stance foot and of the next step (the stance again at the end).
    let next_yaw = next.map_or(stance.yaw, |n| n.pose.yaw);
    let limits = [(stance.yaw, max_turn), (next_yaw, max_turn)];
    for share in TURN_SHARES {
        let Some(along) = aligned_to_line(&step.expectation, &step.pose.plane(), &limits, share)
        else {
            continue;
        };
        let e = expect_foothold(terrain, sole, &along, p, scratch);
        if e.rejection.is_some() || e.region.kind != FootholdKind::Line {
            continue;
        }
        let at = e.snapped.unwrap_or(along);
        let pose = FootPose::new(at.x, at.y, e.region.sole_z, at.yaw);
        let fits = step_fits(
            stance, stance_exp, lifted, lifted_exp, step.side, &pose, &e, p,
        )
        .is_ok()
            && next.is_none_or(|n| {
                step_fits(
                    &pose,
                    &e,
                    stance,
                    stance_exp,
                    n.side,
                    &n.pose,
                    &n.expectation,
                    p,
                )
                .is_ok()
            })
            && match (next, after) {
                (Some(n), Some(a)) => step_fits(
                    &n.pose,
                    &n.expectation,
                    &pose,
                    &e,
                    a.side,
                    &a.pose,
                    &a.expectation,
                    p,
                )
                .is_ok(),
                _ => true,
            };
        if fits {
            return Some(PathStep {
                side: step.side,
                pose,
                expectation: e,
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use scenario::Scenario;

    /// One 45° block with its edge at the origin, yawed `yaw`, and the sole's judged
    /// expectation at yaw 0 over the edge's middle.
    fn edge_under_sole(yaw: f64) -> (TerrainGeometry, Expectation) {
        let s = Scenario::builder("edge")
            .ground(-0.5)
            .line_block("b", [0.0, 0.0, 0.06], yaw, 1.0)
            .build()
            .unwrap();
        let t = s.geometry();
        let sole = SoleShape::atlas();
        let p = PlannerParameters::default();
        let e = expect_foothold(
            &t,
            &sole,
            &SolePose2::new(0.0, 0.0, 0.0),
            &p,
            &mut SupportScratch::default(),
        );
        assert_eq!(e.region.kind, FootholdKind::Line, "{:?}", e.rejection);
        (t, e)
    }

    #[test]
    fn a_sole_across_a_line_turns_to_run_along_it() {
        let (t, e) = edge_under_sole(0.3);
        let pose = SolePose2::new(0.0, 0.0, 0.0);
        let along = aligned_to_line(&e, &pose, &[(0.0, 0.45)], 1.0).expect("a turn");
        assert!((along.yaw - 0.3).abs() < 1e-3, "yaw {}", along.yaw);
        // Judged again there, the line runs along the sole's x axis through the ankle.
        let p = PlannerParameters::default();
        let sole = SoleShape::atlas();
        let turned = expect_foothold(&t, &sole, &along, &p, &mut SupportScratch::default());
        let [a, b] = turned.region.line_sole.expect("still a line");
        assert!(((b[1] - a[1]) / (b[0] - a[0])).abs() < 1e-3, "{a:?} {b:?}");
        assert!(a[1].abs() < 0.002 && b[1].abs() < 0.002, "{a:?} {b:?}");
        // Within 0.02 rad nothing turns.
        assert!(aligned_to_line(&turned, &along, &[(0.3, 0.45)], 1.0).is_none());
    }

    #[test]
    fn the_turn_stays_within_reach_of_the_other_feet() {
        let (_, e) = edge_under_sole(0.3);
        let pose = SolePose2::new(0.0, 0.0, 0.0);
        let along = aligned_to_line(&e, &pose, &[(0.0, 0.1), (-0.2, 0.45)], 1.0).unwrap();
        assert!((along.yaw - 0.1).abs() < 1e-6, "yaw {}", along.yaw);
        let half = aligned_to_line(&e, &pose, &[(0.0, 0.45)], 0.5).unwrap();
        assert!((half.yaw - 0.15).abs() < 1e-3, "yaw {}", half.yaw);
        // Feet that leave no common yaw leave the sole as it is.
        assert!(aligned_to_line(&e, &pose, &[(0.5, 0.1), (-0.5, 0.1)], 1.0).is_none());
    }

    #[test]
    fn a_line_across_the_sole_is_left_alone() {
        let (_, e) = edge_under_sole(1.2);
        let pose = SolePose2::new(0.0, 0.0, 0.0);
        assert!(aligned_to_line(&e, &pose, &[(0.0, 2.0)], 1.0).is_none());
    }
}
