//! The expected foothold in the sole frame the foot really landed in. The plan gives it
//! in the planned sole frame, but the terrain stays put while the foot lands a few
//! millimetres, and on a step down a few centimetres, off its target. Moved into the
//! landed frame and clipped to the sole, an edge the plan knew stays where it is in the
//! world.

use crate::polygon::{ConvexPolygon, MAX_VERTICES};
use nalgebra::{Isometry3, Rotation2, Vector2, Vector3};

/// An edge of an expected partial foothold this close to the sole's outline is the sole's
/// edge, not the terrain's [m].
const ON_SOLE_EDGE: f64 = 1e-4;

/// The planned-to-landed map of sole-plane points: only the sole-plane part of the
/// landing error counts (x, y and yaw in the planned frame), since a foot rolling onto
/// its line at touchdown has not moved the line. None for a landed frame turned on edge.
fn planned_to_landed(
    planned: &Isometry3<f64>,
    landed: &Isometry3<f64>,
) -> Option<impl Fn(&Vector2<f64>) -> Vector2<f64>> {
    let delta = planned.inverse() * landed;
    let heading = delta.rotation * Vector3::x();
    if !(heading.x.is_finite() && heading.y.is_finite()) || heading.xy().norm() < 1e-9 {
        return None;
    }
    let to_landed = Rotation2::new(-heading.y.atan2(heading.x));
    let offset = delta.translation.vector.xy();
    Some(move |p: &Vector2<f64>| to_landed * (p - offset))
}

/// `expected` (planned sole frame) in the `landed` sole frame, clipped to `sole`. When
/// nothing of the expectation is left on the sole, the plan's foothold is kept as it was.
pub fn expected_at_landing(
    expected: &ConvexPolygon,
    planned: &Isometry3<f64>,
    landed: &Isometry3<f64>,
    sole: &ConvexPolygon,
) -> ConvexPolygon {
    let Some(to_landed) = planned_to_landed(planned, landed) else {
        return *expected;
    };
    let mut moved = [Vector2::zeros(); MAX_VERTICES];
    let v = expected.vertices();
    for (m, p) in moved.iter_mut().zip(v) {
        *m = to_landed(p);
    }
    let clipped = ConvexPolygon::hull(&moved[..v.len()]).clipped_to(sole);
    // An empty clip, or a line cut down to a point, keeps the plan's foothold.
    if clipped.len() < expected.len().min(2) {
        return *expected;
    }
    clipped
}

/// An expected partial foothold (`sole` cut by the terrain, in the planned sole frame)
/// in the `landed` sole frame: `sole` cut by the terrain's edges alone, moved. The
/// sole's own edges stay the sole's: moved with the terrain, the heel of a foot landed
/// 1.3 mm short came 1.3 mm inside the heel, and clipped to the QP's sole (narrower at
/// the toe) `point`'s first step lost 9 of its 122 cm2.
pub fn partial_at_landing(
    expected: &ConvexPolygon,
    planned: &Isometry3<f64>,
    landed: &Isometry3<f64>,
    sole: &ConvexPolygon,
) -> ConvexPolygon {
    let v = expected.vertices();
    let Some(to_landed) = planned_to_landed(planned, landed).filter(|_| v.len() >= 3) else {
        return *expected;
    };
    let mut cut = *sole;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        if sole.on_one_edge(&a, &b, ON_SOLE_EDGE) {
            continue;
        }
        let (a, b) = (to_landed(&a), to_landed(&b));
        // counter-clockwise: the foothold is on each edge's left
        cut = cut.clip_left_of(&a, &(b - a));
    }
    if cut.len() < 3 {
        return *expected;
    }
    cut
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foothold::test_sole;
    use nalgebra::{Translation3, UnitQuaternion};

    fn pose(x: f64, y: f64, roll: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, 0.05),
            UnitQuaternion::from_euler_angles(roll, 0.0, yaw),
        )
    }

    fn world(p: &Isometry3<f64>, v: &Vector2<f64>) -> Vector2<f64> {
        (p * nalgebra::Point3::new(v.x, v.y, 0.0)).coords.xy()
    }

    /// A platform edge 2.5 cm behind the planned ankle, the foot landing 2.4 cm short
    /// (seed 8's last stone): in the landed frame the edge is 1 mm behind the ankle, and
    /// every vertex is where the plan put it in the world, or on the sole's edge.
    #[test]
    fn a_short_landing_moves_the_edge_towards_the_heel_and_keeps_it_in_the_world() {
        let planned = pose(3.025, -0.15, 0.0, 0.0);
        let landed = pose(3.001, -0.15, 0.0, 0.0);
        let expected = test_sole().clip_left_of(&Vector2::new(-0.025, 0.0), &-Vector2::y());
        let f = expected_at_landing(&expected, &planned, &landed, &test_sole());
        let min_x = f
            .vertices()
            .iter()
            .map(|v| v.x)
            .fold(f64::INFINITY, f64::min);
        assert!((min_x - -0.001).abs() < 1e-9, "{min_x}");
        let edge_world = 3.0;
        for v in f.vertices() {
            let w = world(&landed, v);
            assert!(w.x >= edge_world - 1e-9, "{w:?} is off the platform");
        }
        assert!(f.area() < expected.area());
    }

    /// A line along the sole, the foot landing 1.2 cm to its left, 0.05 rad turned and
    /// rolled 5° onto it: the line is the same world segment, 1.2 cm to the right.
    #[test]
    fn a_line_stays_the_same_world_segment() {
        let planned = pose(1.0, 0.2, 0.0, 0.3);
        let yaw = 0.3 + 0.05;
        let shift = Vector2::new(-(0.3f64).sin(), 0.3f64.cos()) * 0.012;
        let landed = pose(1.0 + shift.x, 0.2 + shift.y, 5f64.to_radians(), yaw);
        let line = ConvexPolygon::hull(&[Vector2::new(-0.06, 0.0), Vector2::new(0.1, 0.0)]);
        let f = expected_at_landing(&line, &planned, &landed, &test_sole());
        assert_eq!(f.len(), 2);
        let (a, b) = (
            world(&planned, &line.vertices()[0]),
            world(&planned, &line.vertices()[1]),
        );
        let dir = (b - a).normalize();
        for v in f.vertices() {
            let w = world(
                &pose(landed.translation.x, landed.translation.y, 0.0, yaw),
                v,
            );
            let across = (w - a).perp(&dir);
            assert!(across.abs() < 1e-9, "{w:?} is {across} m off the line");
        }
        let mean_y = f.vertices().iter().map(|v| v.y).sum::<f64>() / 2.0;
        assert!((mean_y - -0.012).abs() < 2e-3, "{mean_y}");
    }

    /// A post the foot landed beside entirely: nothing of it is under the sole, so the
    /// plan's foothold stays (the post fit finds the real one).
    #[test]
    fn an_expectation_left_off_the_sole_is_kept() {
        let post = ConvexPolygon::hull(&[
            Vector2::new(-0.01, -0.01),
            Vector2::new(0.01, -0.01),
            Vector2::new(0.01, 0.01),
            Vector2::new(-0.01, 0.01),
        ]);
        let planned = pose(0.0, 0.0, 0.0, 0.0);
        let landed = pose(0.0, 0.2, 0.0, 0.0);
        assert_eq!(
            expected_at_landing(&post, &planned, &landed, &test_sole()),
            post
        );
        let on_target = expected_at_landing(&post, &planned, &planned, &test_sole());
        for (a, b) in on_target.vertices().iter().zip(post.vertices()) {
            assert!((a - b).norm() < 1e-12);
        }
    }

    /// `point`'s first step: the pit's edge under the planned ankle, the foot landed
    /// 1.3 mm short. The edge moves 1.3 mm towards the toe; the heel and the sides stay
    /// the sole's own.
    #[test]
    fn a_partial_keeps_the_soles_own_edges_and_moves_the_terrains() {
        let planned = pose(0.35, 0.125, 0.0, 0.0);
        let landed = pose(0.3487, 0.125, 0.0, 0.0);
        let plan_sole = crate::sole::main_box_sole();
        let expected = plan_sole.clip_left_of(&Vector2::new(0.0, 0.0), &Vector2::y());
        let f = partial_at_landing(&expected, &planned, &landed, &plan_sole);
        let (lo, hi) = f
            .vertices()
            .iter()
            .fold((1.0f64, -1.0f64), |(lo, hi), v| (lo.min(v.x), hi.max(v.x)));
        assert!((lo - -0.0905).abs() < 1e-9, "heel at {lo}");
        assert!((hi - 0.0013).abs() < 1e-9, "edge at {hi}");
        assert!((f.area() - 0.0918 * 0.133887).abs() < 1e-9, "{}", f.area());
        for v in f.vertices() {
            assert!(world(&landed, v).x <= 0.35 + 1e-9, "{v:?} is over the pit");
        }
    }

    /// `random-lines`' end platform under the front of a foot turned 0.2 rad, its edge
    /// yawed across the sole, the foot landed 1.2 cm short: the foothold keeps the toe
    /// end's corners, and its other two are on the platform's edge.
    #[test]
    fn a_partial_keeps_the_soles_corners_where_the_terrain_goes_on() {
        let planned = pose(3.025, -0.025, 0.0, 0.2);
        let landed = pose(
            3.025 - 0.012 * 0.2f64.cos(),
            -0.025 - 0.012 * 0.2f64.sin(),
            0.0,
            0.21,
        );
        let plan_sole = crate::sole::main_box_sole();
        // the platform starts at world x = 3.0
        let (a, b) = (Vector2::new(3.0, 0.0), Vector2::new(3.0, 1.0));
        let to_sole = |w: Vector2<f64>| {
            let p = planned.inverse() * nalgebra::Point3::new(w.x, w.y, 0.05);
            Vector2::new(p.x, p.y)
        };
        let (sa, sb) = (to_sole(a), to_sole(b));
        let expected = plan_sole.clip_left_of(&sa, &(sa - sb));
        let f = partial_at_landing(&expected, &planned, &landed, &plan_sole);
        for toe in [
            Vector2::new(0.1365, 0.066_943_5),
            Vector2::new(0.1365, -0.066_943_5),
        ] {
            assert!(
                f.vertices().iter().any(|v| (v - toe).norm() < 1e-9),
                "{toe:?}"
            );
        }
        for v in f.vertices() {
            assert!(
                world(&landed, v).x >= 3.0 - 1e-9,
                "{v:?} is off the platform"
            );
        }
        let on_edge = f
            .vertices()
            .iter()
            .filter(|v| (world(&landed, v).x - 3.0).abs() < 1e-9)
            .count();
        assert_eq!(on_edge, 2, "{:?}", f.vertices());
        // landed short: less of the sole is on the platform
        assert!(f.area() < expected.area());
    }
}
