//! Convex polygons in a plane (support polygons, footholds), with fixed capacity so
//! per-tick use never allocates.

use nalgebra::Vector2;

/// Enough for any foothold (4 points) and the double-support hull of two of them.
pub const MAX_VERTICES: usize = 16;

/// A convex polygon, counter-clockwise. 1 vertex is a point, 2 a segment (a line foothold).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvexPolygon {
    vertices: [Vector2<f64>; MAX_VERTICES],
    len: usize,
}

impl Default for ConvexPolygon {
    fn default() -> Self {
        Self {
            vertices: [Vector2::zeros(); MAX_VERTICES],
            len: 0,
        }
    }
}

/// The grid hull vertices are put on [m]: far below any foothold's detail, far above
/// a transform's rounding error.
const HULL_GRID: f64 = 1e-9;

fn cross(o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

impl ConvexPolygon {
    /// The convex hull of `points` (Andrew's monotone chain). Non-finite points are
    /// ignored; more than `MAX_VERTICES` hull vertices are impossible for our inputs
    /// (at most 2 x 4 + a few), and extra ones are dropped.
    pub fn hull(points: &[Vector2<f64>]) -> Self {
        let mut pts = [Vector2::zeros(); 2 * MAX_VERTICES];
        let mut n = 0;
        for p in points.iter().filter(|p| p.x.is_finite() && p.y.is_finite()) {
            if n == pts.len() {
                break;
            }
            pts[n] = *p;
            n += 1;
        }
        let pts = &mut pts[..n];
        // On a grid, so points a rounding error apart in x (one transformed edge's
        // corners) sort by y: sorted by their noise, a vertical edge's corners were
        // taken out of order, and the hull of two side-by-side boxes lost up to half its
        // area.
        for p in pts.iter_mut() {
            *p = p.map(|c| (c / HULL_GRID).round() * HULL_GRID);
        }
        pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        let mut hull = [Vector2::zeros(); 4 * MAX_VERTICES + 1];
        let mut k = 0;
        for p in pts.iter() {
            while k >= 2 && cross(&hull[k - 2], &hull[k - 1], p) <= 1e-15 {
                k -= 1;
            }
            hull[k] = *p;
            k += 1;
        }
        let lower = k + 1;
        for p in pts.iter().rev().skip(1) {
            while k >= lower && cross(&hull[k - 2], &hull[k - 1], p) <= 1e-15 {
                k -= 1;
            }
            hull[k] = *p;
            k += 1;
        }
        // The last point repeats the first (when there are at least two points).
        let count = if n > 1 { k - 1 } else { n };
        let mut poly = Self::default();
        for v in hull.iter().take(count.min(MAX_VERTICES)) {
            poly.vertices[poly.len] = *v;
            poly.len += 1;
        }
        // Collapse coincident points so a point stays a point.
        if poly.len == 2 && (poly.vertices[0] - poly.vertices[1]).norm() < 1e-12 {
            poly.len = 1;
        }
        poly
    }

    pub fn vertices(&self) -> &[Vector2<f64>] {
        &self.vertices[..self.len]
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn area(&self) -> f64 {
        let v = self.vertices();
        if v.len() < 3 {
            return 0.0;
        }
        (0..v.len())
            .map(|i| {
                let a = v[i];
                let b = v[(i + 1) % v.len()];
                a.x * b.y - b.x * a.y
            })
            .sum::<f64>()
            / 2.0
    }

    /// Area centroid; the mean of the vertices for points and segments.
    pub fn centroid(&self) -> Vector2<f64> {
        let v = self.vertices();
        let area = self.area();
        if v.len() < 3 || area < 1e-12 {
            if v.is_empty() {
                return Vector2::zeros();
            }
            return v.iter().sum::<Vector2<f64>>() / v.len() as f64;
        }
        let mut c = Vector2::zeros();
        for i in 0..v.len() {
            let a = v[i];
            let b = v[(i + 1) % v.len()];
            c += (a + b) * (a.x * b.y - b.x * a.y);
        }
        c / (6.0 * area)
    }

    /// Signed distance of `p` to the boundary: negative inside, positive outside.
    pub fn signed_distance(&self, p: &Vector2<f64>) -> f64 {
        let closest = self.closest_point(p);
        let d = (p - closest).norm();
        if self.len >= 3 && self.contains(p) {
            // Inside: distance to the nearest edge, negative.
            let v = self.vertices();
            -(0..v.len())
                .map(|i| distance_to_segment(p, &v[i], &v[(i + 1) % v.len()]))
                .fold(f64::INFINITY, f64::min)
        } else {
            d
        }
    }

    /// Whether `a` and `b` both lie within `tolerance` of one and the same edge.
    pub fn on_one_edge(&self, a: &Vector2<f64>, b: &Vector2<f64>, tolerance: f64) -> bool {
        let v = self.vertices();
        v.len() >= 2
            && (0..v.len()).any(|i| {
                let (p, q) = (&v[i], &v[(i + 1) % v.len()]);
                distance_to_segment(a, p, q) <= tolerance
                    && distance_to_segment(b, p, q) <= tolerance
            })
    }

    /// Whether `p` lies inside or on the polygon (polygons of 3+ vertices only).
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        let v = self.vertices();
        v.len() >= 3 && (0..v.len()).all(|i| cross(&v[i], &v[(i + 1) % v.len()], p) >= -1e-12)
    }

    /// The point of the polygon nearest to `p` (`p` itself when inside).
    pub fn closest_point(&self, p: &Vector2<f64>) -> Vector2<f64> {
        let v = self.vertices();
        match v.len() {
            0 => *p,
            1 => v[0],
            _ if self.contains(p) => *p,
            n => {
                let edges = if n == 2 { 1 } else { n };
                (0..edges)
                    .map(|i| closest_on_segment(p, &v[i], &v[(i + 1) % n]))
                    .min_by(|a, b| (a - p).norm().total_cmp(&(b - p).norm()))
                    .unwrap_or(*p)
            }
        }
    }

    /// Keep the part on the left of the directed line through `a` towards `a + dir`
    /// (Sutherland-Hodgman against one half-plane).
    pub fn clip_left_of(&self, a: &Vector2<f64>, dir: &Vector2<f64>) -> Self {
        let side = |p: &Vector2<f64>| dir.x * (p.y - a.y) - dir.y * (p.x - a.x);
        let v = self.vertices();
        let mut out = Self::default();
        let mut push = |p: Vector2<f64>| {
            if out.len < MAX_VERTICES {
                out.vertices[out.len] = p;
                out.len += 1;
            }
        };
        for i in 0..v.len() {
            let p = v[i];
            let q = v[(i + 1) % v.len()];
            let (sp, sq) = (side(&p), side(&q));
            if sp >= 0.0 {
                push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) && v.len() > 1 {
                let t = sp / (sp - sq);
                push(p + (q - p) * t);
            }
        }
        Self::hull(out.vertices())
    }

    /// The part within the axis-aligned box |x| ≤ hx, |y| ≤ hy (empty if none).
    pub fn clipped_to_box(&self, hx: f64, hy: f64) -> Self {
        let mut p = *self;
        for (a, d) in [
            (Vector2::new(hx, 0.0), Vector2::new(0.0, 1.0)),
            (Vector2::new(-hx, 0.0), Vector2::new(0.0, -1.0)),
            (Vector2::new(0.0, hy), Vector2::new(-1.0, 0.0)),
            (Vector2::new(0.0, -hy), Vector2::new(1.0, 0.0)),
        ] {
            p = p.clip_left_of(&a, &d);
        }
        p
    }

    /// The chord of the line through `point` along `direction` that lies inside this
    /// polygon: a segment, or empty when the line misses it.
    pub fn chord(&self, point: &Vector2<f64>, direction: &Vector2<f64>) -> Self {
        let Some(d) = direction.try_normalize(1e-12) else {
            return Self::default();
        };
        // a segment longer than any foot, cut at each edge
        let far = d * 10.0;
        Self::hull(&[point - far, point + far]).clipped_to(self)
    }

    /// The part inside `other`: clipped at each of its (counter-clockwise) edges.
    pub fn clipped_to(&self, other: &Self) -> Self {
        let v = other.vertices();
        let mut cut = *self;
        for i in 0..v.len() {
            cut = cut.clip_left_of(&v[i], &(v[(i + 1) % v.len()] - v[i]));
        }
        cut
    }

    /// The part of the polygon whose projection onto `direction`, measured from `point`,
    /// lies within [lo, hi]: the strip between two lines across `direction`.
    pub fn clipped_along(
        &self,
        point: &Vector2<f64>,
        direction: &Vector2<f64>,
        lo: f64,
        hi: f64,
    ) -> Self {
        let Some(d) = direction.try_normalize(1e-12) else {
            return *self;
        };
        // left of (d.y, -d.x) is +d, left of (-d.y, d.x) is -d
        self.clip_left_of(&(point + d * lo), &Vector2::new(d.y, -d.x))
            .clip_left_of(&(point + d * hi), &Vector2::new(-d.y, d.x))
    }

    /// The polygon moved inwards by `margin` [m]; shrinks towards the centroid and never
    /// inverts (a polygon thinner than 2·margin collapses to its centroid).
    pub fn shrunk(&self, margin: f64) -> Self {
        let v = self.vertices();
        if v.len() < 3 || margin <= 0.0 {
            return *self;
        }
        let mut out = *self;
        for i in 0..v.len() {
            let a = v[i];
            let b = v[(i + 1) % v.len()];
            let dir = b - a;
            let len = dir.norm();
            if len < 1e-12 {
                continue;
            }
            let inward = Vector2::new(-dir.y, dir.x) / len;
            out = out.clip_left_of(&(a + inward * margin), &dir);
            if out.is_empty() {
                let mut c = Self::default();
                c.vertices[0] = self.centroid();
                c.len = 1;
                return c;
            }
        }
        out
    }
}

fn closest_on_segment(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> Vector2<f64> {
    let ab = b - a;
    let l2 = ab.norm_squared();
    if l2 < 1e-24 {
        return *a;
    }
    let t = ((p - a).dot(&ab) / l2).clamp(0.0, 1.0);
    a + ab * t
}

fn distance_to_segment(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    (p - closest_on_segment(p, a, b)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    fn square() -> ConvexPolygon {
        ConvexPolygon::hull(&[
            v(0.0, 0.0),
            v(1.0, 0.0),
            v(1.0, 1.0),
            v(0.0, 1.0),
            v(0.5, 0.5),
        ])
    }

    #[test]
    fn a_chord_is_the_line_inside_the_polygon() {
        let c = square().chord(&v(0.5, 0.25), &v(2.0, 0.0));
        assert_eq!(c.len(), 2);
        let mut xs: Vec<f64> = c.vertices().iter().map(|p| p.x).collect();
        xs.sort_by(f64::total_cmp);
        assert!((xs[0] - 0.0).abs() < 1e-12 && (xs[1] - 1.0).abs() < 1e-12);
        assert!(c.vertices().iter().all(|p| (p.y - 0.25).abs() < 1e-12));
        assert!(square().chord(&v(0.5, 2.0), &v(1.0, 0.0)).is_empty());
    }

    #[test]
    fn clipping_along_a_direction_keeps_the_strip_between_its_bounds() {
        let c = square().chord(&v(0.5, 0.25), &v(1.0, 0.0));
        let part = c.clipped_along(&v(0.5, 0.25), &v(-2.0, 0.0), -0.1, 0.3);
        let mut xs: Vec<f64> = part.vertices().iter().map(|p| p.x).collect();
        xs.sort_by(f64::total_cmp);
        assert_eq!(xs.len(), 2);
        // along -x from x = 0.5: from 0.6 back to 0.2
        assert!(
            (xs[0] - 0.2).abs() < 1e-12 && (xs[1] - 0.6).abs() < 1e-12,
            "{xs:?}"
        );
        let diagonal = square().clipped_along(&v(0.0, 0.0), &v(1.0, 1.0), 0.0, 0.5_f64.sqrt());
        // the half of the square below x + y = 1
        assert!((diagonal.area() - 0.5).abs() < 1e-12);
        assert!(c
            .clipped_along(&v(0.5, 0.25), &v(1.0, 0.0), 0.6, 0.9)
            .is_empty());
    }

    #[test]
    fn hull_drops_interior_points_and_is_ccw() {
        let s = square();
        assert_eq!(s.len(), 4);
        assert!((s.area() - 1.0).abs() < 1e-12);
        assert!((s.centroid() - v(0.5, 0.5)).norm() < 1e-12);
    }

    #[test]
    fn collinear_points_give_a_segment() {
        let l = ConvexPolygon::hull(&[v(0.0, 0.0), v(0.1, 0.1), v(0.2, 0.2)]);
        assert_eq!(l.len(), 2);
        assert_eq!(l.area(), 0.0);
        assert!((l.closest_point(&v(0.2, 0.0)) - v(0.1, 0.1)).norm() < 1e-12);
    }

    /// Two ankle boxes side by side, their corners a rounding error off (as after a
    /// transform): the hull is the rectangle around both. Until session 30 the corners
    /// of one vertical edge sorted by that error, and up to 156 cm² of 243 were lost.
    #[test]
    fn the_hull_of_corners_a_rounding_error_apart_keeps_every_corner() {
        let mut seed: u64 = 7;
        let mut noise = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 1e-17
        };
        let corners = [
            (-0.0437, -0.0669),
            (0.0214, -0.0669),
            (0.0214, 0.0669),
            (-0.0437, 0.0669),
        ];
        let mut worst: f64 = 0.0;
        for _ in 0..2000 {
            let mut points = Vec::new();
            for centre_y in [0.12, -0.12] {
                for (x, y) in corners {
                    points.push(v(x + noise(), centre_y + y + noise()));
                }
            }
            let hull = ConvexPolygon::hull(&points);
            worst = worst.max((hull.area() - 0.0651 * 0.3738).abs());
            assert_eq!(hull.len(), 4, "{:?}", hull.vertices());
        }
        assert!(worst < 1e-12, "area off by {worst}");
    }

    #[test]
    fn distance_and_projection() {
        let s = square();
        assert!((s.signed_distance(&v(0.5, 0.25)) + 0.25).abs() < 1e-12);
        assert!((s.signed_distance(&v(2.0, 0.5)) - 1.0).abs() < 1e-12);
        assert!((s.closest_point(&v(2.0, 2.0)) - v(1.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn clip_and_shrink() {
        let s = square();
        // keep x <= 0.5 (left of the upward line at x = 0.5)
        let half = s.clip_left_of(&v(0.5, 0.0), &v(0.0, 1.0));
        assert!((half.area() - 0.5).abs() < 1e-12);
        let inner = s.shrunk(0.1);
        assert!((inner.area() - 0.64).abs() < 1e-12);
        assert_eq!(s.shrunk(0.6).len(), 1);
    }
}
