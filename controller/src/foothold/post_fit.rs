//! Where an expected point foothold (a post) is: the expected shape, moved the least
//! that puts every firmly measured CoP on it. The plan knows how big a post is but not,
//! to the millimetre, where the foot met it; the CoP can only have been on the post.
//! The CoPs alone (their hull) cover a fraction of it: exploration asks for the post's
//! corners, but the QP's ρ regularisation, which spreads the force evenly over the
//! contact points, keeps the CoP within a few millimetres of the middle.

use crate::polygon::{ConvexPolygon, MAX_VERTICES};
use nalgebra::Vector2;

/// Below this a constraint counts as met [m].
const TOLERANCE: f64 = 1e-9;

/// `shape` translated by the shortest `t` that makes it contain every vertex of `cops`,
/// clipped to `sole`; `None` when no translation does (the CoPs spread wider than the
/// shape: it is not what is there) or either polygon is empty.
pub fn post_over_cops(
    shape: &ConvexPolygon,
    cops: &ConvexPolygon,
    sole: &ConvexPolygon,
) -> Option<ConvexPolygon> {
    let v = shape.vertices();
    if v.len() < 3 || cops.is_empty() {
        return None;
    }
    // Edge i (outward normal n, through a) holds every CoP p when n·(p − a − t) ≤ 0,
    // i.e. n·t ≥ c = max_p n·(p − a). The shortest t meeting them all has at most two
    // of them active in the plane: try none, each one, and each pair.
    let mut normals = [Vector2::zeros(); MAX_VERTICES];
    let mut bounds = [0.0; MAX_VERTICES];
    for i in 0..v.len() {
        let edge = v[(i + 1) % v.len()] - v[i];
        let n = Vector2::new(edge.y, -edge.x).try_normalize(1e-12)?;
        normals[i] = n;
        bounds[i] = cops
            .vertices()
            .iter()
            .map(|p| n.dot(&(p - v[i])))
            .fold(f64::NEG_INFINITY, f64::max);
    }
    let (normals, bounds) = (&normals[..v.len()], &bounds[..v.len()]);
    let feasible = |t: &Vector2<f64>| {
        normals
            .iter()
            .zip(bounds)
            .all(|(n, c)| n.dot(t) >= c - TOLERANCE)
    };
    let mut best: Option<Vector2<f64>> = None;
    let mut consider = |t: Vector2<f64>| {
        if feasible(&t) && best.is_none_or(|b| t.norm() < b.norm()) {
            best = Some(t);
        }
    };
    consider(Vector2::zeros());
    for (n, c) in normals.iter().zip(bounds) {
        consider(n * *c);
    }
    for i in 0..normals.len() {
        for j in i + 1..normals.len() {
            let (a, b) = (normals[i], normals[j]);
            let det = a.x * b.y - a.y * b.x;
            if det.abs() < 1e-9 {
                continue;
            }
            let (ci, cj) = (bounds[i], bounds[j]);
            consider(Vector2::new(ci * b.y - cj * a.y, a.x * cj - b.x * ci) / det);
        }
    }
    let t = best?;
    let mut moved = [Vector2::zeros(); MAX_VERTICES];
    for (m, p) in moved.iter_mut().zip(v) {
        *m = p + t;
    }
    let post = ConvexPolygon::hull(&moved[..v.len()]).clipped_to(sole);
    (!post.is_empty()).then_some(post)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foothold::{test_sole, test_square as square};

    /// The largest distance from a vertex of `a` to the nearest vertex of `b`.
    fn max_vertex_gap(a: &ConvexPolygon, b: &ConvexPolygon) -> f64 {
        a.vertices()
            .iter()
            .map(|p| {
                b.vertices()
                    .iter()
                    .map(|q| (p - q).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn cops_inside_the_expected_post_leave_it_where_it_is() {
        let post = square(0.0, 0.0, 0.01);
        let cops = square(0.002, -0.003, 0.003);
        let got = post_over_cops(&post, &cops, &test_sole()).unwrap();
        assert!(max_vertex_gap(&got, &post) < 1e-12);
    }

    #[test]
    fn cops_beside_the_expected_post_pull_it_just_far_enough() {
        // the CoP went over 1.4 x 1.4 cm around (3.1, 0.4) cm, the post expected at 0
        let cops = square(0.031, 0.004, 0.007);
        let got = post_over_cops(&square(0.0, 0.0, 0.01), &cops, &test_sole()).unwrap();
        // moved the least: its front and left edges touch the CoPs' hull
        let expected = square(0.028, 0.001, 0.01);
        assert!(max_vertex_gap(&got, &expected) < 1e-9, "{got:?}");
        for p in cops.vertices() {
            assert!(got.contains(p));
        }
    }

    #[test]
    fn a_yawed_post_moves_along_its_own_edges() {
        let (s, c) = 0.6f64.sin_cos();
        let rot = |x: f64, y: f64| Vector2::new(c * x - s * y, s * x + c * y);
        let post = ConvexPolygon::hull(&[
            rot(-0.01, -0.01),
            rot(0.01, -0.01),
            rot(0.01, 0.01),
            rot(-0.01, 0.01),
        ]);
        // one CoP 5 mm beyond the post's +x edge, along its normal
        let cops = ConvexPolygon::hull(&[rot(0.015, 0.0)]);
        let got = post_over_cops(&post, &cops, &test_sole()).unwrap();
        let shift = got.centroid() - post.centroid();
        assert!((shift - rot(0.005, 0.0)).norm() < 1e-9, "shift {shift}");
    }

    #[test]
    fn cops_wider_than_the_post_are_not_a_post() {
        let post = square(0.0, 0.0, 0.01);
        assert!(post_over_cops(&post, &square(0.0, 0.0, 0.012), &test_sole()).is_none());
        assert!(post_over_cops(&post, &ConvexPolygon::default(), &test_sole()).is_none());
    }

    #[test]
    fn a_post_at_the_toe_is_clipped_to_the_sole() {
        let toe = test_sole()
            .vertices()
            .iter()
            .map(|p| p.x)
            .fold(0.0, f64::max);
        let cops = ConvexPolygon::hull(&[Vector2::new(toe - 0.002, 0.0)]);
        let got = post_over_cops(&square(toe, 0.0, 0.01), &cops, &test_sole()).unwrap();
        assert!(got.vertices().iter().all(|p| p.x <= toe + 1e-12));
        assert!((got.area() - 0.02 * 0.01).abs() < 1e-9);
    }
}
