//! The expected foothold of a sole pose: the sole snapped onto the terrain
//! and its support region judged for the planner (accepted or why not, a
//! quality in 0..1 and how far its centre is from the sole's).

use scenario::polygon::{self, Point2};
use scenario::{
    highest_near, support_region, FootholdKind, SolePose2, SoleShape, SupportRegion,
    SupportScratch, TerrainGeometry,
};

use crate::parameters::PlannerParameters;

/// A judged support region.
#[derive(Debug, Clone)]
pub struct Expectation {
    pub region: SupportRegion,
    /// The region in world xy (for double-support checks).
    pub polygon_world: Vec<Point2>,
    /// 1 for the full sole, down to 0.1 for a point.
    pub quality: f64,
    /// Distance of the region's centre from the sole frame origin's
    /// foot centre [m] (lines: the distance of the line from it).
    pub centre_offset: f64,
    /// Why the foothold is not acceptable, if it is not.
    pub rejection: Option<String>,
    /// Where the sole was moved to put its ankle over a line or point (the pose asked
    /// for when `None`).
    pub snapped: Option<SolePose2>,
}

impl Expectation {
    /// How far a line foothold falls short of a full line (0.2 m), 0..1; 0 for other kinds.
    pub fn line_shortfall(&self) -> f64 {
        match self.region.kind {
            FootholdKind::Line => (1.0 - self.region.length / FULL_LINE_LENGTH).clamp(0.0, 1.0),
            _ => 0.0,
        }
    }
}

/// A line this long counts as a full one (its quality is 0.2 from here on).
const FULL_LINE_LENGTH: f64 = 0.2;

/// The centre of the sole's contact polygon: where a foothold is best centred.
pub fn sole_centre(sole: &SoleShape) -> Point2 {
    polygon::centroid(&sole.contact_sole)
}

/// Snaps the sole at (x, y, yaw) onto the terrain and judges the foothold. On a line or
/// a point the sole also slides, in its plane, to put the ankle (the sole origin) over
/// the line or point: the controller's ankle cannot carry the weight off to the side of a
/// hinge. Such a foothold still farther than `max_hinge_ankle_offset` from the ankle is
/// refused.
pub fn expect_foothold(
    terrain: &TerrainGeometry,
    sole: &SoleShape,
    pose: &SolePose2,
    params: &PlannerParameters,
    scratch: &mut SupportScratch,
) -> Expectation {
    let region = support_region(terrain, sole, pose, &params.support, scratch);
    let mut e = judge(region, sole, pose, params);
    if let Some(h) = hinge_from_ankle(&e.region) {
        if h[0].hypot(h[1]) > HINGE_SNAP_TOLERANCE {
            let moved_to = pose.to_world(h);
            let moved = SolePose2::new(moved_to[0], moved_to[1], pose.yaw);
            let region = support_region(terrain, sole, &moved, &params.support, scratch);
            let m = judge(region, sole, &moved, params);
            let better = |m: &Expectation| {
                hinge_from_ankle(&m.region).is_some_and(|g| g[0].hypot(g[1]) < h[0].hypot(h[1]))
            };
            if m.rejection.is_none() && m.region.kind == e.region.kind && better(&m) {
                e = Expectation {
                    snapped: Some(moved),
                    ..m
                };
            }
        }
    }
    if e.rejection.is_none() {
        if let Some(gap) = line_end_gap(&e.region) {
            if gap > params.max_line_end_gap {
                e.rejection = Some(format!(
                    "the line ends {:.1} cm short of the ankle, beyond max_line_end_gap {:.1} cm",
                    gap * 100.0,
                    params.max_line_end_gap * 100.0
                ));
            }
        }
    }
    if e.rejection.is_none() && params.obstacle_clearance > 0.0 {
        let at = e.snapped.unwrap_or(*pose);
        let near = highest_near(terrain, sole, &at, params.obstacle_clearance, scratch);
        if let Some((z, object)) = near {
            let rise = z - e.region.sole_z;
            if rise > OBSTACLE_RISE_TOLERANCE {
                e.rejection = Some(format!(
                    "object {object} rises {:.1} cm above the sole within obstacle_clearance \
                     {:.1} cm of the foot",
                    rise * 100.0,
                    params.obstacle_clearance * 100.0
                ));
            }
        }
    }
    if e.rejection.is_none() {
        if let Some(h) = hinge_from_ankle(&e.region) {
            let off = h[0].hypot(h[1]);
            if off > params.max_hinge_ankle_offset {
                e.rejection = Some(format!(
                    "the {} foothold is {:.1} cm from the ankle, beyond max_hinge_ankle_offset {:.1} cm",
                    if e.region.kind == FootholdKind::Line { "line" } else { "point" },
                    off * 100.0,
                    params.max_hinge_ankle_offset * 100.0
                ));
            }
        }
    }
    e
}

/// How far terrain near the foot may rise above the sole plane (`obstacle_clearance`) [m]:
/// a swing's first few millimetres of lift clear it.
pub const OBSTACLE_RISE_TOLERANCE: f64 = 0.005;

/// A slide of the sole shorter than this is not worth a second look [m].
const HINGE_SNAP_TOLERANCE: f64 = 0.002;

/// For a line or point foothold, its point nearest the ankle (the sole origin), in the
/// sole frame; `None` for other kinds.
fn hinge_from_ankle(region: &SupportRegion) -> Option<Point2> {
    match region.kind {
        FootholdKind::Line => {
            let [a, b] = region.line_sole?;
            Some(beside_the_ankle(a, b).0)
        }
        FootholdKind::Point if !region.polygon_sole.is_empty() => {
            Some(polygon::centroid(&region.polygon_sole))
        }
        _ => None,
    }
}

/// How far along a line foothold its nearer end stops short of the point beside the
/// ankle; negative when the line passes beside the ankle, by how far it reaches past
/// that point on its shorter side. `None` for other kinds.
fn line_end_gap(region: &SupportRegion) -> Option<f64> {
    if region.kind != FootholdKind::Line {
        return None;
    }
    let [a, b] = region.line_sole?;
    let length = (b[0] - a[0]).hypot(b[1] - a[1]);
    if length < 1e-9 {
        return Some(a[0].hypot(a[1]));
    }
    let (foot, on_segment) = beside_the_ankle(a, b);
    let short = (foot[0] - on_segment[0]).hypot(foot[1] - on_segment[1]);
    if short > 0.0 {
        return Some(short);
    }
    let from = |p: Point2| (p[0] - foot[0]).hypot(p[1] - foot[1]);
    Some(-from(a).min(from(b)))
}

/// Where the ankle (the sole origin) projects onto the line through `a` and `b`, and the
/// point of the segment `a`-`b` nearest it (the same point when it projects between).
pub(crate) fn beside_the_ankle(a: Point2, b: Point2) -> (Point2, Point2) {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    if l2 < 1e-18 {
        return (a, a);
    }
    let t = -(a[0] * d[0] + a[1] * d[1]) / l2;
    let at = |t: f64| [a[0] + t * d[0], a[1] + t * d[1]];
    (at(t), at(t.clamp(0.0, 1.0)))
}

/// Judges an already computed region.
pub fn judge(
    region: SupportRegion,
    sole: &SoleShape,
    pose: &SolePose2,
    params: &PlannerParameters,
) -> Expectation {
    let mut e = judge_region(region, sole, pose, params);
    if e.rejection.is_none() {
        e.rejection = unreliable_piece(&e.region, params);
    }
    e
}

/// A placement is refused when any box touches the sole only by a corner
/// or sliver the sole's outline cuts off (a few centimetres of placement
/// error change it completely), or when the highest box touches it in a way
/// that carries no load (a slope at the rim). Posts wholly under the sole
/// and edges across it are fine.
fn unreliable_piece(region: &SupportRegion, params: &PlannerParameters) -> Option<String> {
    for piece in &region.pieces {
        if let Some(why) = piece.dropped {
            if piece.at_top {
                return Some(format!("the sole rests on {why} (object {})", piece.object));
            }
            continue;
        }
        let line_like =
            piece.width <= params.support.line_width_max && piece.length >= params.min_line_length;
        if piece.cut_by_sole && piece.area < params.min_foothold_area && !line_like {
            return Some(format!(
                "the sole's rim catches a {:.1} cm^2 corner of object {}",
                piece.area * 1e4,
                piece.object
            ));
        }
    }
    None
}

fn judge_region(
    region: SupportRegion,
    sole: &SoleShape,
    pose: &SolePose2,
    params: &PlannerParameters,
) -> Expectation {
    let polygon_world: Vec<Point2> = region
        .foothold_vertices()
        .iter()
        .map(|&p| pose.to_world(p))
        .collect();
    let c = sole_centre(sole);
    let (quality, centre_offset, rejection) = match region.kind {
        FootholdKind::Empty | FootholdKind::Unknown => (
            0.0,
            0.0,
            Some("no terrain under the sole (a gap)".to_string()),
        ),
        FootholdKind::Full => (1.0, dist(polygon::centroid(&region.polygon_sole), c), None),
        FootholdKind::Partial => {
            let q = (region.area / sole.contact_area()).clamp(0.0, 1.0);
            let off = dist(polygon::centroid(&region.polygon_sole), c);
            let rej = if region.area < params.min_foothold_area {
                Some(format!(
                    "partial foothold of {:.1} cm^2 is below min_foothold_area {:.1} cm^2",
                    region.area * 1e4,
                    params.min_foothold_area * 1e4
                ))
            } else if !polygon::contains(
                &region.polygon_sole,
                [0.0, 0.0],
                -params.min_partial_ankle_margin,
            ) {
                Some(format!(
                    "partial foothold has the ankle less than min_partial_ankle_margin {:.1} cm \
                     inside it",
                    params.min_partial_ankle_margin * 100.0
                ))
            } else {
                None
            };
            (0.2 + 0.8 * q, off, rej)
        }
        FootholdKind::Line => {
            let off = match region.line_sole {
                Some([a, b]) => point_line_distance(c, a, b),
                None => 0.0,
            };
            let rej = (region.length < params.min_line_length).then(|| {
                format!(
                    "line foothold of {:.1} cm is shorter than min_line_length {:.1} cm",
                    region.length * 100.0,
                    params.min_line_length * 100.0
                )
            });
            (0.2 * (region.length / FULL_LINE_LENGTH).min(1.0), off, rej)
        }
        FootholdKind::Point => {
            let off = dist(polygon::centroid(&region.polygon_sole), c);
            let rej = (!params.allow_points).then(|| "point footholds are not allowed".to_string());
            (0.05, off, rej)
        }
    };
    Expectation {
        region,
        polygon_world,
        quality,
        centre_offset,
        rejection,
        snapped: None,
    }
}

fn dist(a: Point2, b: Point2) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Distance from `p` to the infinite line through a and b.
fn point_line_distance(p: Point2, a: Point2, b: Point2) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len = d[0].hypot(d[1]);
    if len < 1e-12 {
        return dist(p, a);
    }
    ((p[0] - a[0]) * d[1] - (p[1] - a[1]) * d[0]).abs() / len
}

/// Whether two footholds together span a support the robot can regain
/// balance over (paper §V: "as long as the combination of left and right
/// footholds provides a sufficiently large support area"). Gives the
/// reason when they do not.
pub fn double_support_ok(
    a_world: &[Point2],
    b_world: &[Point2],
    params: &PlannerParameters,
) -> Result<(), String> {
    let mut pts = a_world.to_vec();
    pts.extend_from_slice(b_world);
    let hull = polygon::convex_hull(&pts);
    let area = polygon::area(&hull);
    let width = polygon::min_width(&hull);
    if area < params.min_double_support_area {
        return Err(format!(
            "the two footholds span {:.0} cm^2, below min_double_support_area {:.0} cm^2",
            area * 1e4,
            params.min_double_support_area * 1e4
        ));
    }
    if width < params.min_double_support_width {
        return Err(format!(
            "the two footholds span only {:.1} cm across, below min_double_support_width {:.1} cm",
            width * 100.0,
            params.min_double_support_width * 100.0
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    use scenario::{ObjectKind, TerrainObject};

    fn block(center: [f64; 3], size: [f64; 3]) -> TerrainObject {
        TerrainObject {
            name: "block".to_string(),
            kind: ObjectKind::Box,
            center,
            rpy: [0.0; 3],
            size,
        }
    }

    /// A flat platform (top at z = 0) with a block 1.6 cm higher whose back face stands
    /// `gap` ahead of the toe (the footprint ends at sole x = 0.1725), as on `random-lines`
    /// seed 11.
    fn expect_before_block(gap: f64, rise: f64) -> Expectation {
        let toe = 0.1725;
        let terrain = TerrainGeometry::new(&[
            block([0.0, 0.0, -0.25], [1.0, 1.0, 0.5]),
            block([toe + gap + 0.1, 0.0, rise - 0.1], [0.2, 0.2, 0.2]),
        ]);
        let pose = SolePose2::new(0.0, 0.0, 0.0);
        let params = PlannerParameters::default();
        let mut scratch = SupportScratch::default();
        expect_foothold(&terrain, &SoleShape::atlas(), &pose, &params, &mut scratch)
    }

    #[test]
    fn a_higher_object_within_the_obstacle_clearance_refuses_the_foothold() {
        let clearance = PlannerParameters::default().obstacle_clearance;
        let near = expect_before_block(0.008, 0.016);
        assert_eq!(near.region.kind, FootholdKind::Full);
        let why = near
            .rejection
            .expect("a block 8 mm ahead of the toe is refused");
        assert!(why.contains("obstacle_clearance"), "{why}");
        // beyond the clearance, or no higher than the tolerance: accepted
        let far = expect_before_block(clearance + 0.005, 0.016);
        assert!(far.rejection.is_none(), "{:?}", far.rejection);
        let low = expect_before_block(0.008, OBSTACLE_RISE_TOLERANCE - 0.001);
        assert!(low.rejection.is_none(), "{:?}", low.rejection);
    }

    fn line(a: Point2, b: Point2) -> SupportRegion {
        let mut r = support_region_of_nothing();
        r.kind = FootholdKind::Line;
        r.line_sole = Some([a, b]);
        r
    }

    fn support_region_of_nothing() -> SupportRegion {
        SupportRegion {
            sole_z: 0.0,
            ..SupportRegion::empty()
        }
    }

    /// The gap is signed: positive where a line ends short of the point beside the ankle
    /// (the sole origin), negative by how far it reaches past that point on its shorter
    /// side, whichever way the line runs.
    #[test]
    fn a_line_end_gap_is_signed_by_whether_the_line_passes_beside_the_ankle() {
        let gap = |a, b| line_end_gap(&line(a, b)).unwrap();
        // all ahead of the ankle, from 2 cm on (seed 30 of `random-lines` rolled off one)
        assert!((gap([0.02, 0.0], [0.13, 0.0]) - 0.02).abs() < 1e-12);
        assert!((gap([0.13, 0.0], [0.02, 0.0]) - 0.02).abs() < 1e-12);
        // 3 cm behind to 10 cm ahead, 5 mm to the side: it reaches 3 cm past
        assert!((gap([-0.03, 0.005], [0.10, 0.005]) + 0.03).abs() < 1e-12);
        // oblique: the ankle projects 2 cm behind the end nearer it
        let d = [0.8, 0.6];
        let a = [0.02 * d[0], 0.02 * d[1]];
        let b = [0.12 * d[0], 0.12 * d[1]];
        assert!((gap(a, b) - 0.02).abs() < 1e-12);
        assert!(line_end_gap(&support_region_of_nothing()).is_none());
    }
}
