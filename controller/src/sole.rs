//! The outlines of Atlas's sole the controller works with (sole frame, DESIGN §3).

use crate::polygon::ConvexPolygon;
use model::atlas::{CONTACT_POINTS_SOLE, FOOT_BOXES};
use nalgebra::Vector2;

/// The QP's full foot: the hull of the four contact points (IHMC's, narrower at the toe).
pub fn full_sole() -> ConvexPolygon {
    ConvexPolygon::hull(&CONTACT_POINTS_SOLE.map(|p| Vector2::new(p[0], p[1])))
}

/// The bottom of one collision box as a rectangle in the sole plane.
fn box_bottom(index: usize) -> [Vector2<f64>; 4] {
    let (size, centre) = FOOT_BOXES[index];
    let (hx, hy) = (size[0] / 2.0, size[1] / 2.0);
    let (cx, cy) = (centre[0], centre[1]);
    [
        Vector2::new(cx - hx, cy - hy),
        Vector2::new(cx + hx, cy - hy),
        Vector2::new(cx + hx, cy + hy),
        Vector2::new(cx - hx, cy + hy),
    ]
}

/// The sole the planner intersects with the terrain, and what a partial foothold is cut
/// from: the main box's bottom. The toe box sits 0.02 mm higher and bears only once the
/// foot pitches.
pub fn main_box_sole() -> ConvexPolygon {
    ConvexPolygon::hull(&box_bottom(0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// DESIGN §3: the main box runs from x -0.0905 to 0.1365, the QP's contact points to
    /// the toe at 0.1725.
    #[test]
    fn the_outlines_span_the_collision_boxes() {
        let extent = |p: &ConvexPolygon| {
            p.vertices()
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v.x), hi.max(v.x))
                })
        };
        let (lo, hi) = extent(&main_box_sole());
        assert!((lo - -0.0905).abs() < 1e-9 && (hi - 0.1365).abs() < 1e-9);
        assert!((main_box_sole().area() - 0.227 * 0.133887).abs() < 1e-12);
        let (lo, hi) = extent(&full_sole());
        assert!((lo - -0.0905).abs() < 1e-9 && (hi - 0.1725).abs() < 1e-9);
    }
}
