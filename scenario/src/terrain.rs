//! Terrain objects as they appear in scenario files, and their geometry as
//! convex boxes in world.
//!
//! Every terrain primitive (the ground, cinder blocks, posts, generic boxes)
//! is a box with a pose, as `terrain_object_t` carries it, so the sim, the map
//! and the planner all see the same shapes.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::polygon::Point2;

/// What a terrain box stands for (matches `terrain_object_t.KIND_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectKind {
    /// The floor.
    Ground,
    /// A cinder block (often tilted so an edge gives a line contact).
    Block,
    /// A post with a small top (a point foothold).
    Post,
    /// Any other box (platforms, covers).
    Box,
}

impl ObjectKind {
    /// The `terrain_object_t.KIND_*` code.
    pub fn code(self) -> i8 {
        match self {
            ObjectKind::Ground => 0,
            ObjectKind::Block => 1,
            ObjectKind::Post => 2,
            ObjectKind::Box => 3,
        }
    }

    /// From a `terrain_object_t.KIND_*` code.
    pub fn from_code(code: i8) -> Option<Self> {
        match code {
            0 => Some(ObjectKind::Ground),
            1 => Some(ObjectKind::Block),
            2 => Some(ObjectKind::Post),
            3 => Some(ObjectKind::Box),
            _ => None,
        }
    }
}

/// A terrain box as written in a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainObject {
    /// Unique name; map errors refer to objects by it.
    pub name: String,
    pub kind: ObjectKind,
    /// Box centre in world [m].
    pub center: [f64; 3],
    /// Orientation as roll, pitch, yaw about the world axes, applied in that
    /// order (R = Rz(yaw) Ry(pitch) Rx(roll)) [rad].
    #[serde(default)]
    pub rpy: [f64; 3],
    /// Full extents along the box axes [m].
    pub size: [f64; 3],
}

impl TerrainObject {
    /// The box pose in world.
    pub fn pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.center[0], self.center[1], self.center[2]),
            UnitQuaternion::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2]),
        )
    }

    /// Builds an object from a pose.
    pub fn from_pose(name: &str, kind: ObjectKind, pose: &Isometry3<f64>, size: [f64; 3]) -> Self {
        let (r, p, y) = pose.rotation.euler_angles();
        let t = pose.translation.vector;
        TerrainObject {
            name: name.to_string(),
            kind,
            center: [t.x, t.y, t.z],
            rpy: [r, p, y],
            size,
        }
    }
}

/// A box in world with its vertices and bounds precomputed.
#[derive(Debug, Clone)]
pub struct TerrainBox {
    pub pose: Isometry3<f64>,
    pub half_extents: Vector3<f64>,
    /// Vertices in world; vertex `i` has local sign `(i&1, i&2, i&4)` as (-, +).
    pub vertices: [Point3<f64>; 8],
    pub aabb_min: Vector3<f64>,
    pub aabb_max: Vector3<f64>,
    /// Whether the box's z axis is vertical (a flat top): queries take a
    /// short cut.
    pub upright: bool,
    /// For an upright box: its xy outline, counter-clockwise.
    pub outline_xy: [Point2; 4],
}

/// The 12 edges of a box as vertex-index pairs.
pub const BOX_EDGES: [(usize, usize); 12] = [
    (0, 1),
    (2, 3),
    (4, 5),
    (6, 7),
    (0, 2),
    (1, 3),
    (4, 6),
    (5, 7),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

/// The 6 faces of a box as vertex-index loops.
pub const BOX_FACES: [[usize; 4]; 6] = [
    [0, 2, 6, 4], // -x
    [1, 5, 7, 3], // +x
    [0, 4, 5, 1], // -y
    [2, 3, 7, 6], // +y
    [0, 1, 3, 2], // -z
    [4, 6, 7, 5], // +z
];

impl TerrainBox {
    pub fn new(pose: Isometry3<f64>, size: [f64; 3]) -> Self {
        let half = Vector3::new(size[0], size[1], size[2]) * 0.5;
        let vertices: [Point3<f64>; 8] = std::array::from_fn(|i| {
            let sx = if i & 1 == 0 { -1.0 } else { 1.0 };
            let sy = if i & 2 == 0 { -1.0 } else { 1.0 };
            let sz = if i & 4 == 0 { -1.0 } else { 1.0 };
            pose * Point3::new(sx * half.x, sy * half.y, sz * half.z)
        });
        let mut aabb_min = Vector3::repeat(f64::INFINITY);
        let mut aabb_max = Vector3::repeat(f64::NEG_INFINITY);
        for v in &vertices {
            aabb_min = aabb_min.inf(&v.coords);
            aabb_max = aabb_max.sup(&v.coords);
        }
        let z_axis = pose.rotation * Vector3::z();
        let upright = z_axis.z.abs() > 1.0 - 1e-12;
        // Bottom or top face loop, ordered counter-clockwise in xy.
        let mut outline_xy = [0, 1, 3, 2].map(|i| [vertices[i].x, vertices[i].y]);
        if crate::polygon::signed_area(&outline_xy) < 0.0 {
            outline_xy.reverse();
        }
        TerrainBox {
            pose,
            half_extents: half,
            vertices,
            aabb_min,
            aabb_max,
            upright,
            outline_xy,
        }
    }

    /// Height of the box's top surface above the world point (x, y), if the
    /// vertical line through it meets the box (slab test in the box frame).
    pub fn top_height_at(&self, x: f64, y: f64) -> Option<f64> {
        if x < self.aabb_min.x || x > self.aabb_max.x || y < self.aabb_min.y || y > self.aabb_max.y
        {
            return None;
        }
        let inv = self.pose.inverse();
        let o = inv * Point3::new(x, y, 0.0);
        let d = inv.rotation * Vector3::z();
        let mut t_min = f64::NEG_INFINITY;
        let mut t_max = f64::INFINITY;
        for i in 0..3 {
            let h = self.half_extents[i];
            if d[i].abs() < 1e-12 {
                if o[i].abs() > h {
                    return None;
                }
                continue;
            }
            let t1 = (-h - o[i]) / d[i];
            let t2 = (h - o[i]) / d[i];
            t_min = t_min.max(t1.min(t2));
            t_max = t_max.min(t1.max(t2));
        }
        (t_min <= t_max).then_some(t_max)
    }

    /// Whether a world point lies inside the box (within `eps`).
    pub fn contains(&self, p: &Point3<f64>, eps: f64) -> bool {
        let l = self.pose.inverse_transform_point(p);
        (0..3).all(|i| l[i].abs() <= self.half_extents[i] + eps)
    }

    /// The highest point of the box inside the vertical prism over the convex
    /// counter-clockwise world polygon `footprint`. Every vertex of
    /// box ∩ prism lies on a box face, so clipping the six faces by the
    /// prism's sides and taking the highest vertex is exact.
    pub fn max_height_in(&self, footprint: &[Point2]) -> Option<f64> {
        if self.upright {
            return crate::polygon::convex_overlap(footprint, &self.outline_xy)
                .then_some(self.aabb_max.z);
        }
        let (lo, hi) = bounds(footprint);
        if hi[0] < self.aabb_min.x
            || lo[0] > self.aabb_max.x
            || hi[1] < self.aabb_min.y
            || lo[1] > self.aabb_max.y
        {
            return None;
        }
        let mut best: Option<f64> = None;
        let n = footprint.len();
        let mut buf_a = [Point3::origin(); CLIP_CAP];
        let mut buf_b = [Point3::origin(); CLIP_CAP];
        for face in &BOX_FACES {
            // A face wholly below the best height found cannot raise it.
            let face_top = face
                .iter()
                .map(|&i| self.vertices[i].z)
                .fold(f64::NEG_INFINITY, f64::max);
            if best.is_some_and(|b| face_top <= b) {
                continue;
            }
            let mut len = 4;
            for (k, &i) in face.iter().enumerate() {
                buf_a[k] = self.vertices[i];
            }
            for i in 0..n {
                let p = footprint[i];
                let q = footprint[(i + 1) % n];
                let a = q[1] - p[1];
                let b = -(q[0] - p[0]);
                let c = a * p[0] + b * p[1];
                len = clip_3d_by_vertical_plane(&buf_a[..len], a, b, c, &mut buf_b);
                std::mem::swap(&mut buf_a, &mut buf_b);
                if len == 0 {
                    break;
                }
            }
            for v in &buf_a[..len] {
                best = Some(best.map_or(v.z, |b: f64| b.max(v.z)));
            }
        }
        best
    }

    /// The projection on the xy plane of the part of the box at or above
    /// height `z` (a convex polygon, counter-clockwise; empty if none).
    pub fn projection_above(&self, z: f64) -> Vec<Point2> {
        if self.upright {
            return if z <= self.aabb_max.z {
                self.outline_xy.to_vec()
            } else {
                Vec::new()
            };
        }
        let mut pts: Vec<Point2> = Vec::with_capacity(20);
        for v in &self.vertices {
            if v.z >= z {
                pts.push([v.x, v.y]);
            }
        }
        for &(i, j) in &BOX_EDGES {
            let a = self.vertices[i];
            let b = self.vertices[j];
            if (a.z - z) * (b.z - z) < 0.0 {
                let t = (z - a.z) / (b.z - a.z);
                pts.push([a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)]);
            }
        }
        crate::polygon::convex_hull(&pts)
    }

    /// Highest point of the whole box [m].
    pub fn top(&self) -> f64 {
        self.aabb_max.z
    }
}

/// Room for a box face clipped by a footprint's sides.
const CLIP_CAP: usize = 24;

/// Writes into `out` the part of a planar 3D polygon where `a x + b y <= c`;
/// returns its vertex count.
fn clip_3d_by_vertical_plane(
    poly: &[Point3<f64>],
    a: f64,
    b: f64,
    c: f64,
    out: &mut [Point3<f64>; CLIP_CAP],
) -> usize {
    let n = poly.len();
    let mut len = 0;
    let side = |p: &Point3<f64>| a * p.x + b * p.y - c;
    for i in 0..n {
        let p = poly[i];
        let q = poly[(i + 1) % n];
        let sp = side(&p);
        let sq = side(&q);
        if sp <= 0.0 && len < CLIP_CAP {
            out[len] = p;
            len += 1;
        }
        if ((sp < 0.0 && sq > 0.0) || (sp > 0.0 && sq < 0.0)) && len < CLIP_CAP {
            let t = sp / (sp - sq);
            out[len] = p + (q - p) * t;
            len += 1;
        }
    }
    len
}

/// Size of a broad-phase grid cell [m], grown for terrains wider than
/// `MAX_CELLS_PER_AXIS` cells so the grid stays small.
const CELL: f64 = 0.25;
const MAX_CELLS_PER_AXIS: f64 = 256.0;
/// Boxes whose footprint covers more cells than this are checked always.
const MAX_CELLS_PER_BOX: usize = 64;

/// The terrain as convex boxes, with a uniform grid for fast lookups by
/// footprint. Built once, queried many times (the planner's model).
#[derive(Debug, Clone)]
pub struct TerrainGeometry {
    pub boxes: Vec<TerrainBox>,
    /// Indices of boxes too large for the grid (the ground).
    large: Vec<usize>,
    origin: [f64; 2],
    dims: [usize; 2],
    cell: f64,
    cells: Vec<Vec<usize>>,
}

impl TerrainGeometry {
    pub fn new(objects: &[TerrainObject]) -> Self {
        let boxes: Vec<TerrainBox> = objects
            .iter()
            .map(|o| TerrainBox::new(o.pose(), o.size))
            .collect();
        Self::from_boxes(boxes)
    }

    pub fn from_boxes(boxes: Vec<TerrainBox>) -> Self {
        let mut large = Vec::new();
        let mut small = Vec::new();
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for (i, b) in boxes.iter().enumerate() {
            let cx = (((b.aabb_max.x - b.aabb_min.x) / CELL).ceil() as usize).saturating_add(1);
            let cy = (((b.aabb_max.y - b.aabb_min.y) / CELL).ceil() as usize).saturating_add(1);
            if cx.saturating_mul(cy) > MAX_CELLS_PER_BOX {
                large.push(i);
            } else {
                small.push(i);
                lo = [lo[0].min(b.aabb_min.x), lo[1].min(b.aabb_min.y)];
                hi = [hi[0].max(b.aabb_max.x), hi[1].max(b.aabb_max.y)];
            }
        }
        if small.is_empty() {
            lo = [0.0, 0.0];
            hi = [0.0, 0.0];
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let cell = if extent.is_finite() {
            CELL.max(extent / MAX_CELLS_PER_AXIS)
        } else {
            f64::MAX
        };
        let dims = [
            (((hi[0] - lo[0]) / cell).floor() as usize).clamp(0, MAX_CELLS_PER_AXIS as usize) + 1,
            (((hi[1] - lo[1]) / cell).floor() as usize).clamp(0, MAX_CELLS_PER_AXIS as usize) + 1,
        ];
        let mut cells = vec![Vec::new(); dims[0] * dims[1]];
        for &i in &small {
            let b = &boxes[i];
            let (x0, y0) = cell_of(lo, dims, cell, b.aabb_min.x, b.aabb_min.y);
            let (x1, y1) = cell_of(lo, dims, cell, b.aabb_max.x, b.aabb_max.y);
            for cx in x0..=x1 {
                for cy in y0..=y1 {
                    cells[cx * dims[1] + cy].push(i);
                }
            }
        }
        TerrainGeometry {
            boxes,
            large,
            origin: lo,
            dims,
            cell,
            cells,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// Indices of the boxes whose bounds may overlap the world rectangle,
    /// appended to `out` (cleared first), without duplicates.
    pub fn candidates(&self, min: Point2, max: Point2, out: &mut Vec<usize>) {
        out.clear();
        out.extend_from_slice(&self.large);
        let lo = self.origin;
        let hi = [
            lo[0] + self.dims[0] as f64 * self.cell,
            lo[1] + self.dims[1] as f64 * self.cell,
        ];
        if max[0] < lo[0] || max[1] < lo[1] || min[0] > hi[0] || min[1] > hi[1] {
            return;
        }
        let (x0, y0) = cell_of(lo, self.dims, self.cell, min[0], min[1]);
        let (x1, y1) = cell_of(lo, self.dims, self.cell, max[0], max[1]);
        let first_small = out.len();
        for cx in x0..=x1 {
            for cy in y0..=y1 {
                for &i in &self.cells[cx * self.dims[1] + cy] {
                    let b = &self.boxes[i];
                    if b.aabb_max.x < min[0]
                        || b.aabb_min.x > max[0]
                        || b.aabb_max.y < min[1]
                        || b.aabb_min.y > max[1]
                    {
                        continue;
                    }
                    if !out[first_small..].contains(&i) {
                        out.push(i);
                    }
                }
            }
        }
    }

    /// Height of the terrain surface under the world point (x, y): the
    /// highest top over all boxes, with the index of that box.
    pub fn height_at(&self, x: f64, y: f64) -> Option<(f64, usize)> {
        let mut cand = Vec::new();
        self.candidates([x, y], [x, y], &mut cand);
        let mut best: Option<(f64, usize)> = None;
        for &i in &cand {
            if let Some(z) = self.boxes[i].top_height_at(x, y) {
                if best.is_none_or(|(bz, _)| z > bz) {
                    best = Some((z, i));
                }
            }
        }
        best
    }

    /// The highest terrain point under a convex, counter-clockwise world
    /// footprint, with the index of its box.
    pub fn max_height_under(
        &self,
        footprint: &[Point2],
        scratch: &mut Vec<usize>,
    ) -> Option<(f64, usize)> {
        let (min, max) = bounds(footprint);
        self.candidates(min, max, scratch);
        let mut best: Option<(f64, usize)> = None;
        for &i in scratch.iter() {
            let b = &self.boxes[i];
            if let Some((bz, _)) = best {
                if b.top() <= bz {
                    continue;
                }
            }
            if let Some(z) = b.max_height_in(footprint) {
                if best.is_none_or(|(bz, _)| z > bz) {
                    best = Some((z, i));
                }
            }
        }
        best
    }
}

fn cell_of(lo: [f64; 2], dims: [usize; 2], cell: f64, x: f64, y: f64) -> (usize, usize) {
    let cx = ((x - lo[0]) / cell)
        .floor()
        .clamp(0.0, (dims[0] - 1) as f64) as usize;
    let cy = ((y - lo[1]) / cell)
        .floor()
        .clamp(0.0, (dims[1] - 1) as f64) as usize;
    (cx, cy)
}

/// Bounding rectangle of a point set.
pub fn bounds(points: &[Point2]) -> (Point2, Point2) {
    let mut min = [f64::INFINITY; 2];
    let mut max = [f64::NEG_INFINITY; 2];
    for p in points {
        min = [min[0].min(p[0]), min[1].min(p[1])];
        max = [max[0].max(p[0]), max[1].max(p[1])];
    }
    (min, max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polygon::rectangle;

    #[test]
    fn tilted_block_top_is_its_edge() {
        // 0.2 x 0.2 cross-section rolled 45 deg: the top edge is at sqrt(2)*0.1.
        let o = TerrainObject {
            name: "b".into(),
            kind: ObjectKind::Block,
            center: [0.0, 0.0, 0.0],
            rpy: [std::f64::consts::FRAC_PI_4, 0.0, 0.0],
            size: [0.4, 0.2, 0.2],
        };
        let b = TerrainBox::new(o.pose(), o.size);
        let h = 0.1 * 2f64.sqrt();
        assert!((b.top_height_at(0.0, 0.0).unwrap() - h).abs() < 1e-12);
        // 45 deg faces: 1 cm to the side the surface is 1 cm lower.
        assert!((b.top_height_at(0.1, 0.01).unwrap() - (h - 0.01)).abs() < 1e-12);
        assert!(b.top_height_at(0.3, 0.0).is_none());
        let foot = rectangle(-0.05, 0.05, 0.02, 0.1);
        assert!((b.max_height_in(&foot).unwrap() - (h - 0.02)).abs() < 1e-12);
    }
}
