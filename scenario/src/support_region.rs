//! The support region of a flat sole placed on the terrain: the sole
//! polygon intersected with the terrain surface within a height tolerance,
//! in the sole frame (DESIGN §7, "expected foothold").
//!
//! The sole is kept flat (the paper keeps the foot flat on sharp surfaces
//! rather than conforming it), so a pose is (x, y, yaw) and a height.

use crate::polygon::{self, Point2};
use crate::terrain::TerrainGeometry;

/// What a support region looks like (matches `foothold_t.KIND_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FootholdKind {
    Full,
    Partial,
    Line,
    Point,
    Unknown,
    /// Nothing under the sole.
    Empty,
}

impl FootholdKind {
    /// The `foothold_t.KIND_*` code (Empty has none and maps to UNKNOWN).
    pub fn code(self) -> i8 {
        match self {
            FootholdKind::Full => 0,
            FootholdKind::Partial => 1,
            FootholdKind::Line => 2,
            FootholdKind::Point => 3,
            FootholdKind::Unknown | FootholdKind::Empty => 4,
        }
    }

    pub fn from_code(code: i8) -> Option<Self> {
        match code {
            0 => Some(FootholdKind::Full),
            1 => Some(FootholdKind::Partial),
            2 => Some(FootholdKind::Line),
            3 => Some(FootholdKind::Point),
            4 => Some(FootholdKind::Unknown),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            FootholdKind::Full => "full",
            FootholdKind::Partial => "partial",
            FootholdKind::Line => "line",
            FootholdKind::Point => "point",
            FootholdKind::Unknown => "unknown",
            FootholdKind::Empty => "empty",
        }
    }
}

/// The foot's outline in the sole frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SoleShape {
    /// The polygon that carries load (Atlas: the main collision box bottom).
    pub contact_sole: Vec<Point2>,
    /// Everything under the foot that must clear the terrain (main and toe box).
    pub footprint_sole: Vec<Point2>,
}

impl SoleShape {
    /// Atlas' foot (DESIGN §3): main box x -0.0905..0.1365, y ±0.0669; the toe
    /// box (x to 0.1725, y ±0.04) sits 0.02 mm higher and carries nothing, so
    /// it counts for clearance only.
    pub fn atlas() -> Self {
        let contact = polygon::rectangle(-0.0905, 0.1365, -0.066_943_5, 0.066_943_5);
        let mut pts = contact.clone();
        pts.extend(polygon::rectangle(0.0725, 0.1725, -0.04, 0.04));
        SoleShape {
            contact_sole: contact,
            footprint_sole: polygon::convex_hull(&pts),
        }
    }

    pub fn contact_area(&self) -> f64 {
        polygon::area(&self.contact_sole)
    }
}

/// How far outside the foot the terrain is probed for a slope [m].
const SLOPE_PROBE: f64 = 0.005;

/// How a support region is computed and classified.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupportSettings {
    /// Terrain within this distance below the sole counts as support [m].
    pub height_tolerance: f64,
    /// A region no wider than this is a line [m].
    pub line_width_max: f64,
    /// A region no longer than this is a point [m].
    pub point_size_max: f64,
    /// A region covering this fraction of the sole is full.
    pub full_fraction: f64,
    /// Support on a face steeper than this, at the sole's rim, is ignored:
    /// it would slip (atan of mu = 0.8 is 38.7 deg) [rad].
    pub max_slope: f64,
    /// Supported pieces narrower than this are ignored [m].
    pub min_piece_width: f64,
    /// Supported pieces shorter than this are ignored [m].
    pub min_piece_length: f64,
}

impl Default for SupportSettings {
    fn default() -> Self {
        SupportSettings {
            height_tolerance: 0.002,
            line_width_max: 0.01,
            point_size_max: 0.03,
            full_fraction: 0.98,
            max_slope: 30f64.to_radians(),
            min_piece_width: 0.001,
            min_piece_length: 0.005,
        }
    }
}

/// A flat sole pose in world: position of the sole frame origin and yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolePose2 {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

impl SolePose2 {
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        SolePose2 { x, y, yaw }
    }

    pub fn to_world(&self, p: Point2) -> Point2 {
        let (s, c) = self.yaw.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }

    pub fn to_sole(&self, p: Point2) -> Point2 {
        let (s, c) = self.yaw.sin_cos();
        let dx = p[0] - self.x;
        let dy = p[1] - self.y;
        [c * dx + s * dy, -s * dx + c * dy]
    }
}

/// The support a flat sole gets at a pose.
#[derive(Debug, Clone, PartialEq)]
pub struct SupportRegion {
    /// Height of the sole plane in world [m] (NaN when empty).
    pub sole_z: f64,
    pub kind: FootholdKind,
    /// Convex hull of all supported parts of the contact polygon, in the sole
    /// frame, counter-clockwise (for a line a thin strip, for a point a tiny polygon).
    pub polygon_sole: Vec<Point2>,
    /// For a line: its two end points in the sole frame.
    pub line_sole: Option<[Point2; 2]>,
    /// Area of `polygon_sole` [m^2].
    pub area: f64,
    /// Principal length and width of the region [m].
    pub length: f64,
    pub width: f64,
    /// Indices of the boxes that support the sole.
    pub objects: Vec<usize>,
    /// Every box touching the sole within the tolerance, kept or dropped.
    pub pieces: Vec<SupportPiece>,
}

/// One box's contribution to a support region.
#[derive(Debug, Clone, PartialEq)]
pub struct SupportPiece {
    pub object: usize,
    /// Area, principal length and smallest width of its part under the sole.
    pub area: f64,
    pub length: f64,
    pub width: f64,
    /// Whether the sole's outline cuts the box's supporting top (the box
    /// goes on beyond the sole), as opposed to a top wholly under the sole.
    pub cut_by_sole: bool,
    /// Whether this box is the highest under the foot (sets the sole height).
    pub at_top: bool,
    /// Why it does not count as support, if it does not.
    pub dropped: Option<&'static str>,
}

impl SupportRegion {
    /// No support at all (a gap): the sole height is NaN.
    pub fn empty() -> Self {
        SupportRegion {
            sole_z: f64::NAN,
            kind: FootholdKind::Empty,
            polygon_sole: Vec::new(),
            line_sole: None,
            area: 0.0,
            length: 0.0,
            width: 0.0,
            objects: Vec::new(),
            pieces: Vec::new(),
        }
    }

    /// The foothold polygon as the plan reports it: a line as its two end
    /// points, everything else as the region polygon.
    pub fn foothold_vertices(&self) -> Vec<Point2> {
        match (self.kind, self.line_sole) {
            (FootholdKind::Line, Some(l)) => l.to_vec(),
            _ => self.polygon_sole.clone(),
        }
    }
}

/// Reusable buffers for support queries (the planner calls this in its inner loop).
#[derive(Debug, Default, Clone)]
pub struct SupportScratch {
    candidates: Vec<usize>,
    points: Vec<Point2>,
}

/// The world polygon of a sole-frame polygon at a pose.
pub fn sole_to_world(pose: &SolePose2, poly_sole: &[Point2]) -> Vec<Point2> {
    poly_sole.iter().map(|&p| pose.to_world(p)).collect()
}

/// The support region of the flat sole at `pose`, snapped down onto the
/// terrain: the sole plane sits at the highest terrain point under the
/// footprint, so nothing penetrates the foot.
pub fn support_region(
    terrain: &TerrainGeometry,
    sole: &SoleShape,
    pose: &SolePose2,
    settings: &SupportSettings,
    scratch: &mut SupportScratch,
) -> SupportRegion {
    let footprint = sole_to_world(pose, &sole.footprint_sole);
    match terrain.max_height_under(&footprint, &mut scratch.candidates) {
        Some((z, _)) => support_region_at(terrain, sole, pose, z, settings, scratch),
        None => SupportRegion::empty(),
    }
}

/// The highest terrain within `clearance` of the sole's footprint at `pose` (the footprint
/// grown by that much), with the object it belongs to; `None` over a gap. What rises above
/// the sole plane there is what a swing lifting off, or a landing a little off its target,
/// meets.
pub fn highest_near(
    terrain: &TerrainGeometry,
    sole: &SoleShape,
    pose: &SolePose2,
    clearance: f64,
    scratch: &mut SupportScratch,
) -> Option<(f64, usize)> {
    let footprint = sole_to_world(pose, &sole.footprint_sole);
    let grown = polygon::grow_convex(&footprint, clearance);
    terrain.max_height_under(&grown, &mut scratch.candidates)
}

/// The support region of the flat sole at `pose` with its plane at height `sole_z`.
pub fn support_region_at(
    terrain: &TerrainGeometry,
    sole: &SoleShape,
    pose: &SolePose2,
    sole_z: f64,
    settings: &SupportSettings,
    scratch: &mut SupportScratch,
) -> SupportRegion {
    let contact_world = sole_to_world(pose, &sole.contact_sole);
    let footprint_world = sole_to_world(pose, &sole.footprint_sole);
    let grown_world = polygon::grow_convex(&footprint_world, SLOPE_PROBE);
    let (min, max) = crate::terrain::bounds(&contact_world);
    terrain.candidates(min, max, &mut scratch.candidates);
    scratch.points.clear();
    let mut objects = Vec::new();
    let mut pieces = Vec::new();
    let z_low = sole_z - settings.height_tolerance;
    for &i in &scratch.candidates {
        let b = &terrain.boxes[i];
        if b.top() < z_low {
            continue;
        }
        let above = b.projection_above(z_low);
        if above.is_empty() {
            continue;
        }
        let piece = if above.len() >= 3 {
            polygon::clip_convex(&above, &contact_world)
        } else {
            above
                .iter()
                .copied()
                .filter(|&p| polygon::contains(&contact_world, p, 1e-9))
                .collect()
        };
        let inside = b
            .max_height_in(&footprint_world)
            .unwrap_or(f64::NEG_INFINITY);
        let at_top = inside >= sole_z - 1e-6;
        if piece.is_empty() {
            if at_top {
                pieces.push(SupportPiece {
                    object: i,
                    area: 0.0,
                    length: 0.0,
                    width: 0.0,
                    cut_by_sole: true,
                    at_top,
                    dropped: Some("touches only outside the load-carrying sole"),
                });
            }
            continue;
        }
        let piece_hull = polygon::convex_hull(&piece);
        let ext = polygon::principal_extents(&piece_hull);
        let width = if piece_hull.len() >= 3 {
            polygon::min_width(&piece_hull)
        } else {
            0.0
        };
        let cut_by_sole = above
            .iter()
            .any(|&p| !polygon::contains(&contact_world, p, 1e-9));
        // Slivers along the sole's rim carry nothing reliable; a sole rim
        // resting on a face steeper than max_slope slips (the box keeps
        // rising just outside the foot).
        let dropped = if width < settings.min_piece_width {
            Some("a sliver narrower than min_piece_width")
        } else if ext.length < settings.min_piece_length {
            Some("a sliver shorter than min_piece_length")
        } else {
            let outside = b.max_height_in(&grown_world).unwrap_or(inside);
            (outside - inside > SLOPE_PROBE * settings.max_slope.tan())
                .then_some("a face steeper than max_slope")
        };
        pieces.push(SupportPiece {
            object: i,
            area: polygon::area(&piece_hull),
            length: ext.length,
            width,
            cut_by_sole,
            at_top,
            dropped,
        });
        if dropped.is_none() {
            objects.push(i);
            scratch
                .points
                .extend(piece.iter().map(|&p| pose.to_sole(p)));
        }
    }
    if scratch.points.is_empty() {
        return SupportRegion {
            sole_z,
            pieces,
            ..SupportRegion::empty()
        };
    }
    let hull = polygon::convex_hull(&scratch.points);
    let area = polygon::area(&hull);
    let ext = polygon::principal_extents(&hull);
    let width = if hull.len() >= 3 {
        polygon::min_width(&hull)
    } else {
        0.0
    };
    let kind = if ext.length <= settings.point_size_max {
        FootholdKind::Point
    } else if width <= settings.line_width_max {
        FootholdKind::Line
    } else if area >= settings.full_fraction * sole.contact_area() {
        FootholdKind::Full
    } else {
        FootholdKind::Partial
    };
    let line_sole = (kind == FootholdKind::Line).then(|| {
        // The centre line of the strip along its long axis.
        let mid = 0.5 * (ext.across.0 + ext.across.1);
        let n = [-ext.axis[1], ext.axis[0]];
        let at = |u: f64| {
            [
                ext.center[0] + u * ext.axis[0] + mid * n[0],
                ext.center[1] + u * ext.axis[1] + mid * n[1],
            ]
        };
        let ends = [at(ext.along.0), at(ext.along.1)];
        // Where the edge leaves the sole, the strip's end is cut on a slant: keep the
        // centre line inside the sole instead of running on to the strip's far corner.
        let mut sole_ccw = sole.contact_sole.clone();
        if polygon::signed_area(&sole_ccw) < 0.0 {
            sole_ccw.reverse();
        }
        let inside = polygon::clip_convex(&ends, &sole_ccw);
        let along =
            |p: &Point2| (p[0] - ends[0][0]) * ext.axis[0] + (p[1] - ends[0][1]) * ext.axis[1];
        let first = inside.iter().min_by(|p, q| along(p).total_cmp(&along(q)));
        let last = inside.iter().max_by(|p, q| along(p).total_cmp(&along(q)));
        match (first, last) {
            (Some(a), Some(b)) if along(b) - along(a) > 1e-9 => [*a, *b],
            _ => ends,
        }
    });
    SupportRegion {
        sole_z,
        kind,
        polygon_sole: hull,
        line_sole,
        area,
        length: ext.length,
        width,
        objects,
        pieces,
    }
}

/// How much of a support region survives when the height tolerance shrinks
/// to half versus grows to double (0..1). A flat top gives 1; a region that
/// only exists because of the tolerance (a slope) gives little. Lines
/// compare length, areas compare area.
pub fn support_confidence(
    terrain: &TerrainGeometry,
    sole: &SoleShape,
    pose: &SolePose2,
    region: &SupportRegion,
    settings: &SupportSettings,
    scratch: &mut SupportScratch,
) -> f64 {
    if region.kind == FootholdKind::Empty {
        return 0.0;
    }
    let mut s = *settings;
    s.height_tolerance = 0.5 * settings.height_tolerance;
    let small = support_region_at(terrain, sole, pose, region.sole_z, &s, scratch);
    s.height_tolerance = 2.0 * settings.height_tolerance;
    let large = support_region_at(terrain, sole, pose, region.sole_z, &s, scratch);
    let measure = |r: &SupportRegion| match region.kind {
        FootholdKind::Line => r.length,
        FootholdKind::Point => 1.0,
        _ => r.area,
    };
    if large.kind == FootholdKind::Empty || measure(&large) <= 0.0 {
        return 0.0;
    }
    // A point that turns into a line or area with more tolerance is unstable.
    if region.kind == FootholdKind::Point && large.kind != FootholdKind::Point {
        return 0.5;
    }
    (measure(&small) / measure(&large)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::{ObjectKind, TerrainObject};

    fn ground() -> TerrainObject {
        TerrainObject {
            name: "ground".into(),
            kind: ObjectKind::Ground,
            center: [0.0, 0.0, -0.5],
            rpy: [0.0; 3],
            size: [20.0, 20.0, 1.0],
        }
    }

    #[test]
    fn flat_ground_gives_the_full_sole() {
        let t = TerrainGeometry::new(&[ground()]);
        let sole = SoleShape::atlas();
        let mut sc = SupportScratch::default();
        let r = support_region(
            &t,
            &sole,
            &SolePose2::new(1.0, 2.0, 0.7),
            &SupportSettings::default(),
            &mut sc,
        );
        assert_eq!(r.kind, FootholdKind::Full);
        assert!(r.sole_z.abs() < 1e-12);
        assert!((r.area - sole.contact_area()).abs() < 1e-9);
    }

    #[test]
    fn nothing_under_the_sole_is_empty() {
        let t = TerrainGeometry::new(&[]);
        let mut sc = SupportScratch::default();
        let r = support_region(
            &t,
            &SoleShape::atlas(),
            &SolePose2::new(0.0, 0.0, 0.0),
            &SupportSettings::default(),
            &mut sc,
        );
        assert_eq!(r.kind, FootholdKind::Empty);
    }
}
