//! The expected foothold in the sole frame the foot really landed in. The plan gives it
//! in the planned sole frame, but the terrain stays put while the foot lands a few
//! millimetres, and on a step down a few centimetres, off its target. Moved into the
//! landed frame and clipped to the sole, an edge the plan knew stays where it is in the
//! world.

use crate::polygon::{ConvexPolygon, MAX_VERTICES};
use nalgebra::{Isometry3, Rotation2, Vector2, Vector3};

/// `expected` (planned sole frame) in the `landed` sole frame, clipped to `sole`. Only the
/// sole-plane part of the landing error counts (x, y and yaw in the planned frame): a
/// foot rolling onto its line at touchdown has not moved the line. When nothing of the
/// expectation is left on the sole, the plan's foothold is kept as it was.
pub fn expected_at_landing(
    expected: &ConvexPolygon,
    planned: &Isometry3<f64>,
    landed: &Isometry3<f64>,
    sole: &ConvexPolygon,
) -> ConvexPolygon {
    let delta = planned.inverse() * landed;
    let heading = delta.rotation * Vector3::x();
    if !(heading.x.is_finite() && heading.y.is_finite()) || heading.xy().norm() < 1e-9 {
        return *expected;
    }
    let to_landed = Rotation2::new(-heading.y.atan2(heading.x));
    let offset = delta.translation.vector.xy();
    let mut moved = [Vector2::zeros(); MAX_VERTICES];
    let v = expected.vertices();
    for (m, p) in moved.iter_mut().zip(v) {
        *m = to_landed * (p - offset);
    }
    let clipped = ConvexPolygon::hull(&moved[..v.len()]).clipped_to(sole);
    // An empty clip, or a line cut down to a point, keeps the plan's foothold.
    if clipped.len() < expected.len().min(2) {
        return *expected;
    }
    clipped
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
}
