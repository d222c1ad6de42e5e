//! A foothold as the QP sees it: a constant 4 contact points (paper §III).
//!
//! Polygons with more corners are reduced by repeatedly dropping the vertex whose removal
//! loses the least area; a point is spread into a small square and a line into a thin
//! strip, so the four points stay distinct and the QP keeps its size.

use crate::polygon::ConvexPolygon;
use nalgebra::Vector2;

pub const CONTACT_POINTS_PER_FOOT: usize = 4;

/// Half-width of the square a point foothold becomes [m] (1 cm square).
pub const POINT_HALF_WIDTH: f64 = 0.005;

/// Half-width of the strip a line foothold becomes [m]. A ridge carries no moment about
/// itself, but the QP takes whatever the strip's width lets it: with 5 mm (up to 9 N m
/// under the whole weight) the stance foot on `random-lines` rolled more than 5° about
/// its line in 51 of 87 swings traced, with 0.3 mm in 9 of 91.
pub const LINE_STRIP_HALF_WIDTH: f64 = 0.0003;

/// Reduce `foothold` to exactly 4 points (sole frame).
pub fn contact_points(foothold: &ConvexPolygon) -> [Vector2<f64>; CONTACT_POINTS_PER_FOOT] {
    let v = foothold.vertices();
    match v.len() {
        0 => [Vector2::zeros(); 4],
        1 => {
            let c = v[0];
            let h = POINT_HALF_WIDTH;
            [
                c + Vector2::new(h, h),
                c + Vector2::new(-h, h),
                c + Vector2::new(-h, -h),
                c + Vector2::new(h, -h),
            ]
        }
        2 => {
            let (a, b) = (v[0], v[1]);
            let d = (b - a)
                .try_normalize(1e-12)
                .unwrap_or_else(|| Vector2::new(1.0, 0.0));
            let n = Vector2::new(-d.y, d.x) * LINE_STRIP_HALF_WIDTH;
            [a + n, a - n, b - n, b + n]
        }
        _ => {
            let mut pts = [Vector2::zeros(); crate::polygon::MAX_VERTICES];
            pts[..v.len()].copy_from_slice(v);
            let mut n = v.len();
            while n > CONTACT_POINTS_PER_FOOT {
                // area of the triangle each vertex spans with its neighbours
                let (drop, _) = (0..n)
                    .map(|i| {
                        let (p, c, q) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]);
                        (i, ((c - p).perp(&(q - p))).abs() / 2.0)
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .expect("n > 4 vertices");
                for j in drop..n - 1 {
                    pts[j] = pts[j + 1];
                }
                n -= 1;
            }
            if n == 3 {
                // a triangle: add the midpoint of one edge as the fourth point
                let mid = (pts[0] + pts[1]) / 2.0;
                [pts[0], mid, pts[1], pts[2]]
            } else {
                [pts[0], pts[1], pts[2], pts[3]]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hexagon_reduces_to_the_largest_quadrilateral_by_greedy_area() {
        let hex: Vec<_> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 3.0;
                Vector2::new(a.cos(), a.sin())
            })
            .collect();
        let pts = contact_points(&ConvexPolygon::hull(&hex));
        let quad = ConvexPolygon::hull(&pts);
        assert_eq!(quad.len(), 4);
        // losing two triangles of the hexagon (each sqrt(3)/4) from 3 sqrt(3)/2
        assert!((quad.area() - (3f64.sqrt() * 1.5 - 3f64.sqrt() / 2.0)).abs() < 1e-9);
    }

    #[test]
    fn a_line_becomes_a_strip_of_four_distinct_points_along_it() {
        let line = ConvexPolygon::hull(&[Vector2::new(-0.05, 0.0), Vector2::new(0.15, 0.0)]);
        let pts = contact_points(&line);
        let strip = ConvexPolygon::hull(&pts);
        assert_eq!(strip.len(), 4);
        assert!((strip.area() - 0.2 * 2.0 * LINE_STRIP_HALF_WIDTH).abs() < 1e-12);
        assert!(pts
            .iter()
            .all(|p| p.y.abs() <= LINE_STRIP_HALF_WIDTH + 1e-12));
    }

    #[test]
    fn a_point_becomes_a_one_centimetre_square() {
        let point = ConvexPolygon::hull(&[Vector2::new(0.02, -0.01)]);
        let square = ConvexPolygon::hull(&contact_points(&point));
        assert!((square.area() - 0.01 * 0.01).abs() < 1e-12);
        assert!((square.centroid() - Vector2::new(0.02, -0.01)).norm() < 1e-12);
    }
}
