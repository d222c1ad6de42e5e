//! Frame arithmetic the tools need for drawing: quaternions of
//! `bot_core.position_3d_t`, sole-frame polygons into world, top views of
//! terrain boxes.

use lcmtypes::bot_core::position_3d_t;

/// Rotate `v` by the unit quaternion (w, x, y, z).
pub fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [w, x, y, z] = q;
    // v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    let u = [x, y, z];
    let c1 = cross(u, v);
    let c2 = cross(u, c1);
    [
        v[0] + 2.0 * (w * c1[0] + c2[0]),
        v[1] + 2.0 * (w * c1[1] + c2[1]),
        v[2] + 2.0 * (w * c1[2] + c2[2]),
    ]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The quaternion of a pose as (w, x, y, z), normalised (identity if zero).
pub fn quat(p: &position_3d_t) -> [f64; 4] {
    let r = &p.rotation;
    let n = (r.w * r.w + r.x * r.x + r.y * r.y + r.z * r.z).sqrt();
    if n < 1e-12 || !n.is_finite() {
        [1.0, 0.0, 0.0, 0.0]
    } else {
        [r.w / n, r.x / n, r.y / n, r.z / n]
    }
}

pub fn translation(p: &position_3d_t) -> [f64; 3] {
    [p.translation.x, p.translation.y, p.translation.z]
}

/// Yaw (rotation about world z) of a pose [rad].
pub fn yaw(p: &position_3d_t) -> f64 {
    let [w, x, y, z] = quat(p);
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// A point of the pose's local frame, in world.
pub fn to_world(p: &position_3d_t, local: [f64; 3]) -> [f64; 3] {
    let r = rotate(quat(p), local);
    let t = translation(p);
    [t[0] + r[0], t[1] + r[1], t[2] + r[2]]
}

/// A sole-frame polygon (x, y on the sole plane) in world x, y.
pub fn sole_polygon_world(sole: &position_3d_t, vertices: &[[f64; 2]]) -> Vec<(f64, f64)> {
    vertices
        .iter()
        .map(|v| {
            let w = to_world(sole, [v[0], v[1], 0.0]);
            (w[0], w[1])
        })
        .collect()
}

/// Sole outline in the sole frame (DESIGN §3: x from -0.0905 to 0.1725 in
/// the ankle frame, width 0.134; the sole frame shares the ankle's x, y).
pub const SOLE_OUTLINE: [[f64; 2]; 4] = [
    [-0.0905, -0.067],
    [0.1725, -0.067],
    [0.1725, 0.067],
    [-0.0905, 0.067],
];

/// Top view (convex hull in x, y) of a box with `pose` and full `size`.
pub fn box_top_view(pose: &position_3d_t, size: [f64; 3]) -> Vec<(f64, f64)> {
    let mut pts = Vec::with_capacity(8);
    for sx in [-0.5, 0.5] {
        for sy in [-0.5, 0.5] {
            for sz in [-0.5, 0.5] {
                let w = to_world(pose, [sx * size[0], sy * size[1], sz * size[2]]);
                pts.push((w[0], w[1]));
            }
        }
    }
    convex_hull(pts)
}

/// Top of a box: the highest z of its corners.
pub fn box_top_z(pose: &position_3d_t, size: [f64; 3]) -> f64 {
    let mut top = f64::NEG_INFINITY;
    for sx in [-0.5, 0.5] {
        for sy in [-0.5, 0.5] {
            for sz in [-0.5, 0.5] {
                top = top.max(to_world(pose, [sx * size[0], sy * size[1], sz * size[2]])[2]);
            }
        }
    }
    top
}

/// Convex hull, counter-clockwise (Andrew's monotone chain).
pub fn convex_hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.retain(|p| p.0.is_finite() && p.1.is_finite());
    pts.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let turn = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(pts.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Area of a simple polygon (positive when counter-clockwise).
pub fn polygon_area(p: &[(f64, f64)]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f64>()
        * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcmtypes::bot_core::{quaternion_t, vector_3d_t};

    fn pose(x: f64, y: f64, z: f64, yaw: f64) -> position_3d_t {
        position_3d_t {
            translation: vector_3d_t { x, y, z },
            rotation: quaternion_t {
                w: (yaw / 2.0).cos(),
                x: 0.0,
                y: 0.0,
                z: (yaw / 2.0).sin(),
            },
        }
    }

    #[test]
    fn yaw_and_world_points() {
        let p = pose(1.0, 2.0, 0.5, std::f64::consts::FRAC_PI_2);
        assert!((yaw(&p) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let w = to_world(&p, [1.0, 0.0, 0.0]);
        assert!(
            (w[0] - 1.0).abs() < 1e-12 && (w[1] - 3.0).abs() < 1e-12 && (w[2] - 0.5).abs() < 1e-12
        );
    }

    #[test]
    fn hull_and_area_of_a_box_top_view() {
        let p = pose(0.0, 0.0, 0.0, 0.3);
        let hull = box_top_view(&p, [0.4, 0.2, 0.15]);
        assert_eq!(hull.len(), 4);
        assert!(
            (polygon_area(&hull) - 0.08).abs() < 1e-12,
            "ccw, area 0.4 x 0.2"
        );
        assert!((box_top_z(&p, [0.4, 0.2, 0.15]) - 0.075).abs() < 1e-12);
    }
}
