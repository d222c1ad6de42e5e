//! The true contact polygon: the convex hull of contact points in the sole
//! plane (DESIGN §6), counter-clockwise, with 1 or 2 vertices for a point or
//! a line contact.

/// Points closer than this [m] count as one vertex.
const MERGE_TOLERANCE: f64 = 1e-6;

/// Convex hull of `points` (x, y), written into `hull` (cleared first).
/// Andrew's monotone chain; collinear points are dropped, so a line
/// contact gives its two end points. `points` is sorted in place.
pub fn convex_hull(points: &mut [[f64; 2]], hull: &mut Vec<[f64; 2]>) {
    hull.clear();
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: &[f64; 2], a: &[f64; 2], b: &[f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let near = |a: &[f64; 2], b: &[f64; 2]| {
        (a[0] - b[0]).abs() <= MERGE_TOLERANCE && (a[1] - b[1]).abs() <= MERGE_TOLERANCE
    };
    let push = |hull: &mut Vec<[f64; 2]>, start: usize, p: &[f64; 2]| {
        if hull.len() > start && near(&hull[hull.len() - 1], p) {
            return;
        }
        while hull.len() >= start + 2
            && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 1e-12
        {
            hull.pop();
        }
        hull.push(*p);
    };
    // Lower chain, then upper chain; each chain's last point starts the other.
    for p in points.iter() {
        push(hull, 0, p);
    }
    hull.pop();
    let start = hull.len();
    for p in points.iter().rev() {
        push(hull, start, p);
    }
    hull.pop();
    // Degenerate cases: all points merged into one, or a segment.
    if hull.is_empty() {
        if let Some(p) = points.first() {
            hull.push(*p);
        }
    } else if hull.len() == 2 && near(&hull[0], &hull[1]) {
        hull.pop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_with_inner_point_is_ccw() {
        let mut pts = vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.5, 0.5], [0.0, 1.0]];
        let mut hull = Vec::new();
        convex_hull(&mut pts, &mut hull);
        assert_eq!(hull, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
    }

    #[test]
    fn collinear_points_give_the_end_points() {
        let mut pts = vec![[0.0, 0.1], [0.2, 0.1], [0.1, 0.1], [0.05, 0.1]];
        let mut hull = Vec::new();
        convex_hull(&mut pts, &mut hull);
        assert_eq!(hull, vec![[0.0, 0.1], [0.2, 0.1]]);
    }

    #[test]
    fn coincident_points_give_one_vertex() {
        let mut pts = vec![[0.3, 0.1], [0.3, 0.1 + 1e-8]];
        let mut hull = Vec::new();
        convex_hull(&mut pts, &mut hull);
        assert_eq!(hull.len(), 1);
        let mut none: Vec<[f64; 2]> = vec![];
        convex_hull(&mut none, &mut hull);
        assert!(hull.is_empty());
    }
}
