//! Planar convex polygons: hull, clipping, area and principal extents.
//!
//! Footholds and support regions are convex polygons in a plane (the sole
//! plane or the world xy plane), counter-clockwise, as `foothold_t` stores
//! them.

/// A point in a plane [m].
pub type Point2 = [f64; 2];

/// Points closer than this are merged [m].
const MERGE_EPS: f64 = 1e-9;

/// Signed area (positive when counter-clockwise) [m^2].
pub fn signed_area(poly: &[Point2]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    let mut a = 0.0;
    for i in 0..n {
        let p = poly[i];
        let q = poly[(i + 1) % n];
        a += p[0] * q[1] - q[0] * p[1];
    }
    0.5 * a
}

/// Area of a polygon [m^2].
pub fn area(poly: &[Point2]) -> f64 {
    signed_area(poly).abs()
}

fn cross(o: Point2, a: Point2, b: Point2) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Convex hull, counter-clockwise, without repeated or collinear points
/// (Andrew's monotone chain). Degenerate inputs give 1 or 2 points.
pub fn convex_hull(points: &[Point2]) -> Vec<Point2> {
    let mut pts: Vec<Point2> = points
        .iter()
        .copied()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup_by(|a, b| (a[0] - b[0]).abs() < MERGE_EPS && (a[1] - b[1]).abs() < MERGE_EPS);
    if pts.len() <= 2 {
        return pts;
    }
    let mut hull: Vec<Point2> = Vec::with_capacity(2 * pts.len());
    // Lower hull, then upper hull; the upper pass never pops into the lower.
    for &p in &pts {
        while hull.len() >= 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 1e-15 {
            hull.pop();
        }
        hull.push(p);
    }
    let lower_len = hull.len() + 1;
    for &p in pts.iter().rev().skip(1) {
        while hull.len() >= lower_len
            && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 1e-15
        {
            hull.pop();
        }
        hull.push(p);
    }
    hull.pop();
    if hull.len() < 2 {
        // All points coincide after numerical noise.
        return pts[..1].to_vec();
    }
    hull
}

/// Keeps the part of `poly` where `a x + b y <= c` (one Sutherland-Hodgman pass).
pub fn clip_half_plane(poly: &[Point2], a: f64, b: f64, c: f64) -> Vec<Point2> {
    let n = poly.len();
    let mut out = Vec::with_capacity(n + 2);
    if n == 0 {
        return out;
    }
    let side = |p: Point2| a * p[0] + b * p[1] - c;
    for i in 0..n {
        let p = poly[i];
        let q = poly[(i + 1) % n];
        let sp = side(p);
        let sq = side(q);
        if sp <= 0.0 {
            out.push(p);
        }
        if (sp < 0.0 && sq > 0.0) || (sp > 0.0 && sq < 0.0) {
            let t = sp / (sp - sq);
            out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
        }
        if n == 1 {
            break;
        }
    }
    out
}

/// Intersection of `subject` (any convex polygon, segment or point) with the
/// convex, counter-clockwise polygon `clip` (at least 3 vertices).
pub fn clip_convex(subject: &[Point2], clip: &[Point2]) -> Vec<Point2> {
    let mut out = subject.to_vec();
    let n = clip.len();
    for i in 0..n {
        if out.is_empty() {
            break;
        }
        let p = clip[i];
        let q = clip[(i + 1) % n];
        // Inside is left of p->q: cross(q-p, x-p) >= 0  <=>  a x + b y <= c.
        let a = q[1] - p[1];
        let b = -(q[0] - p[0]);
        let c = a * p[0] + b * p[1];
        out = clip_half_plane(&out, a, b, c);
    }
    out
}

/// Whether `p` lies in the convex counter-clockwise polygon (boundary included, within `eps`).
pub fn contains(poly: &[Point2], p: Point2, eps: f64) -> bool {
    let n = poly.len();
    if n < 3 {
        return false;
    }
    (0..n).all(|i| {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2))
            .sqrt()
            .max(1e-12);
        cross(a, b, p) / len >= -eps
    })
}

/// Vertex average (for small polygons this is close enough to the centroid and
/// stays defined for segments and points).
pub fn vertex_mean(poly: &[Point2]) -> Point2 {
    if poly.is_empty() {
        return [f64::NAN, f64::NAN];
    }
    let n = poly.len() as f64;
    let (sx, sy) = poly
        .iter()
        .fold((0.0, 0.0), |(sx, sy), p| (sx + p[0], sy + p[1]));
    [sx / n, sy / n]
}

/// Area centroid; falls back to the vertex mean for degenerate polygons.
pub fn centroid(poly: &[Point2]) -> Point2 {
    let a = signed_area(poly);
    if a.abs() < 1e-12 {
        return vertex_mean(poly);
    }
    let n = poly.len();
    let (mut cx, mut cy) = (0.0, 0.0);
    for i in 0..n {
        let p = poly[i];
        let q = poly[(i + 1) % n];
        let w = p[0] * q[1] - q[0] * p[1];
        cx += (p[0] + q[0]) * w;
        cy += (p[1] + q[1]) * w;
    }
    [cx / (6.0 * a), cy / (6.0 * a)]
}

/// The extents of a point set along its principal axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrincipalExtents {
    /// Unit direction of the long axis.
    pub axis: Point2,
    /// Extent along `axis` [m].
    pub length: f64,
    /// Extent across `axis` [m].
    pub width: f64,
    /// Vertex mean the axes pass through.
    pub center: Point2,
    /// Smallest and largest projection on `axis`, relative to `center` [m].
    pub along: (f64, f64),
    /// Smallest and largest projection across `axis`, relative to `center` [m].
    pub across: (f64, f64),
}

/// Principal extents by PCA of the vertices (total least squares, so a line
/// along any direction is found, including along the foot's y).
pub fn principal_extents(poly: &[Point2]) -> PrincipalExtents {
    let c = vertex_mean(poly);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in poly {
        let dx = p[0] - c[0];
        let dy = p[1] - c[1];
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let axis = [theta.cos(), theta.sin()];
    let normal = [-axis[1], axis[0]];
    let mut along = (f64::INFINITY, f64::NEG_INFINITY);
    let mut across = (f64::INFINITY, f64::NEG_INFINITY);
    for p in poly {
        let d = [p[0] - c[0], p[1] - c[1]];
        let u = d[0] * axis[0] + d[1] * axis[1];
        let v = d[0] * normal[0] + d[1] * normal[1];
        along = (along.0.min(u), along.1.max(u));
        across = (across.0.min(v), across.1.max(v));
    }
    if poly.is_empty() {
        along = (0.0, 0.0);
        across = (0.0, 0.0);
    }
    PrincipalExtents {
        axis,
        length: along.1 - along.0,
        width: across.1 - across.0,
        center: c,
        along,
        across,
    }
}

/// Smallest width of a convex polygon over all directions (rotating edges).
pub fn min_width(poly: &[Point2]) -> f64 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        if len < 1e-12 {
            continue;
        }
        let far = poly
            .iter()
            .map(|&p| cross(a, b, p).abs() / len)
            .fold(0.0, f64::max);
        best = best.min(far);
    }
    if best.is_finite() {
        best
    } else {
        0.0
    }
}

/// A convex counter-clockwise polygon with every edge moved outward by `d`
/// (vertices where the moved neighbouring edges meet).
pub fn grow_convex(poly: &[Point2], d: f64) -> Vec<Point2> {
    let n = poly.len();
    if n < 3 {
        return poly.to_vec();
    }
    // Outward normal of edge i (from vertex i to i+1) of a CCW polygon.
    let normal = |i: usize| {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy).max(1e-12);
        [dy / len, -dx / len]
    };
    (0..n)
        .map(|i| {
            let n0 = normal((i + n - 1) % n);
            let n1 = normal(i);
            let m = [n0[0] + n1[0], n0[1] + n1[1]];
            let k = 1.0 + n0[0] * n1[0] + n0[1] * n1[1];
            let p = poly[i];
            if k < 1e-9 {
                return [p[0] + d * n1[0], p[1] + d * n1[1]];
            }
            [p[0] + d * m[0] / k, p[1] + d * m[1] / k]
        })
        .collect()
}

/// Whether two convex counter-clockwise polygons overlap (touching counts),
/// by the separating axis test over both polygons' edges.
pub fn convex_overlap(a: &[Point2], b: &[Point2]) -> bool {
    fn separated(a: &[Point2], b: &[Point2]) -> bool {
        let n = a.len();
        (0..n).any(|i| {
            let p = a[i];
            let q = a[(i + 1) % n];
            // b entirely right of the CCW edge p->q separates.
            b.iter().all(|&r| cross(p, q, r) < -1e-12)
        })
    }
    if a.len() < 3 || b.len() < 3 {
        return false;
    }
    !separated(a, b) && !separated(b, a)
}

/// An axis-aligned rectangle, counter-clockwise.
pub fn rectangle(x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Vec<Point2> {
    vec![
        [x_min, y_min],
        [x_max, y_min],
        [x_max, y_max],
        [x_min, y_max],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_square_with_inner_points_is_the_square() {
        let pts = [
            [0.0, 0.0],
            [1.0, 0.0],
            [0.5, 0.5],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.0],
        ];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        assert!((signed_area(&h) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn clipping_two_squares_gives_their_overlap() {
        let a = rectangle(0.0, 2.0, 0.0, 2.0);
        let b = rectangle(1.0, 3.0, 1.5, 4.0);
        let c = clip_convex(&a, &b);
        assert!((area(&c) - 0.5).abs() < 1e-12);
        let none = clip_convex(&a, &rectangle(5.0, 6.0, 5.0, 6.0));
        assert!(none.is_empty());
    }

    #[test]
    fn growing_a_square_adds_the_offset_on_every_side() {
        let g = grow_convex(&rectangle(0.0, 1.0, 0.0, 2.0), 0.1);
        assert!((area(&g) - 1.2 * 2.2).abs() < 1e-12);
    }

    #[test]
    fn thin_strip_has_small_width_and_long_axis() {
        let s = [[0.0, 0.0], [0.2, 0.2], [0.2, 0.201], [0.0, 0.001]];
        let e = principal_extents(&s);
        assert!((e.length - 0.2 * 2f64.sqrt()).abs() < 1e-3);
        assert!(e.width < 1e-3);
        assert!(min_width(&convex_hull(&s)) < 1e-3);
    }
}
