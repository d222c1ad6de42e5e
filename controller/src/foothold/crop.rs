//! Cropping a foothold at a verified line of rotation (paper §III; DESIGN §4 steps 3-4).
//!
//! A detected rotation is trusted only when (a) the desired CoP lies at least a margin
//! past the line, on the side that will be cut, (b) the CoP error points within an
//! angle of the line's normal towards that side, or reaches far across the line
//! whatever it does along it, (c) when the caller gives the sole's
//! turn (the estimator does on expected lines), that side has dropped since the
//! measurement began (the foot turned down towards it, not just rocked while it
//! settled), and (d) the CoP occupancy grid has fewer than a few occupied cells on that
//! side: never cut where the CoP has been.

use super::cop_grid::CopGrid;
use super::foot_drop::SoleTurn;
use super::line_of_rotation::LineOfRotation;
use crate::polygon::ConvexPolygon;
use nalgebra::Vector2;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CropSettings {
    /// Desired CoP distance past the line [m] (~5 mm).
    pub min_desired_cop_distance: f64,
    /// Allowed angle between the CoP error and the line normal [rad] (~30°).
    pub max_error_angle: f64,
    /// ... unless the error reaches this far across the line towards the cut side [m]:
    /// on a ridge the CoP lags far along the line too, and at a sole corner
    /// (`lines-unknown`) the error pointed 50° off the normal with 6.5 cm across it.
    pub min_error_across: f64,
    /// The cut side must have dropped this much since the measurement began (the sole
    /// point `foot_drop_reach` from the line, world z) [m] (IHMC's 1 cm at 15 cm, about
    /// 4°): on `random-lines` a toe 3.5 mm above its line turned down onto it, and a
    /// crop at its first 1.5° cut the line to the stone's end corner.
    pub min_foot_drop: f64,
    pub foot_drop_reach: f64,
    /// Crop only while fewer occupied cells than this lie on the cut side (~2).
    pub max_occupied_cells: usize,
    /// Crops allowed per support phase (~6).
    pub max_crops: u32,
    /// The foothold never shrinks below this area [m²] unless it is a line already.
    pub min_area: f64,
    /// A line foothold moves onto a verified line of rotation within this angle of it
    /// [rad] (~20°).
    pub max_line_shift_angle: f64,
    /// ... and only when that line passes at least this far from the middle of the line
    /// foothold [m]: nearer, the foot is rolling about the line it stands on, as a foot on
    /// an edge does (~8 mm; the map errors it corrects are centimetres).
    pub min_line_shift: f64,
    /// A cut of a polygon foothold must keep at least this width across the line [m];
    /// thinner, the foot rolled about an edge of the foothold (~5 mm).
    pub min_kept_width: f64,
}

impl Default for CropSettings {
    fn default() -> Self {
        Self {
            min_desired_cop_distance: 0.005,
            max_error_angle: 30f64.to_radians(),
            min_error_across: 0.02,
            min_foot_drop: 0.01,
            foot_drop_reach: 0.15,
            max_occupied_cells: 2,
            max_crops: 6,
            min_area: 0.0,
            max_line_shift_angle: 20f64.to_radians(),
            min_line_shift: 0.008,
            min_kept_width: 0.005,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CropDecision {
    Cropped,
    /// The desired CoP is not far enough past the line.
    DesiredCopNotPast,
    /// The CoP error does not point across the line.
    ErrorDirection,
    /// The side to cut has not dropped enough.
    NotDropped,
    /// The CoP has been on the side that would be cut.
    CopWasThere,
    /// No crops left in this support phase.
    BudgetSpent,
    /// The cut would leave nothing.
    WouldBeEmpty,
    /// The foot rolls about the line foothold itself.
    AboutTheLine,
    /// The cut would leave a sliver along the line (`CropSettings::min_kept_width`).
    WouldLeaveASliver,
}

/// Check a detected line against the evidence and cut `foothold` (sole frame) if it holds.
#[allow(clippy::too_many_arguments)]
pub fn crop_at_line(
    settings: &CropSettings,
    foothold: &mut ConvexPolygon,
    crops_done: &mut u32,
    line: &LineOfRotation,
    cop_desired: &Vector2<f64>,
    cop_measured: &Vector2<f64>,
    turn: Option<&SoleTurn>,
    grid: &CopGrid,
) -> CropDecision {
    if *crops_done >= settings.max_crops {
        return CropDecision::BudgetSpent;
    }
    // Orient the line so the side to cut (where the desired CoP is) is its right.
    let line = line.with_on_right(cop_desired);
    if -line.side(cop_desired) < settings.min_desired_cop_distance {
        return CropDecision::DesiredCopNotPast;
    }
    let error = cop_desired - cop_measured;
    let towards_cut = -line.left_normal();
    let across = error.dot(&towards_cut);
    let cos = across / error.norm().max(1e-12);
    if cos < settings.max_error_angle.cos() && across < settings.min_error_across {
        return CropDecision::ErrorDirection;
    }
    if turn.is_some_and(|t| {
        t.drop_towards(&towards_cut, settings.foot_drop_reach) < settings.min_foot_drop
    }) {
        return CropDecision::NotDropped;
    }
    if grid.occupied_right_of(&line.point, &line.direction) >= settings.max_occupied_cells {
        return CropDecision::CopWasThere;
    }
    let kept = foothold.clip_left_of(&line.point, &line.direction);
    if kept.is_empty() || (kept.len() >= 3 && kept.area() < settings.min_area) {
        return CropDecision::WouldBeEmpty;
    }
    let sliver = foothold.len() >= 3
        && kept
            .vertices()
            .iter()
            .all(|v| line.side(v) < settings.min_kept_width);
    if sliver {
        return CropDecision::WouldLeaveASliver;
    }
    *foothold = kept;
    *crops_done += 1;
    CropDecision::Cropped
}

#[cfg(test)]
mod tests {
    use super::super::cop_grid::CopGridSettings;
    use super::*;

    use super::super::test_sole as sole;
    use nalgebra::UnitQuaternion;

    /// The sole rolled 0.1 rad down on its +y side: 15 mm at 15 cm.
    fn dropped_towards_plus_y() -> SoleTurn {
        SoleTurn {
            since: UnitQuaternion::identity(),
            now: UnitQuaternion::from_euler_angles(-0.1, 0.0, 0.0),
        }
    }

    /// The foot rests on an edge along x at y = 0: pushing the CoP to +y rotates it.
    #[test]
    fn crops_at_a_verified_edge() {
        let mut f = sole();
        let mut n = 0;
        let grid = CopGrid::new(CopGridSettings::default());
        let line = LineOfRotation {
            point: Vector2::new(0.0, 0.0),
            direction: Vector2::new(1.0, 0.0),
        };
        let d = crop_at_line(
            &CropSettings::default(),
            &mut f,
            &mut n,
            &line,
            &Vector2::new(0.0, 0.05),
            &Vector2::new(0.0, 0.0),
            Some(&dropped_towards_plus_y()),
            &grid,
        );
        assert_eq!(d, CropDecision::Cropped);
        assert_eq!(n, 1);
        assert!(f.vertices().iter().all(|v| v.y <= 1e-12));
        assert!((f.area() - 0.263 * 0.0669).abs() < 1e-9);
    }

    /// `crop_at_line` on the whole sole about an edge along x at y = 0, `done` crops
    /// spent; a refusal leaves the foothold and the count as they were.
    fn decide(
        done: u32,
        desired: [f64; 2],
        measured: [f64; 2],
        turn: &SoleTurn,
        grid: &CopGrid,
    ) -> CropDecision {
        let line = LineOfRotation {
            point: Vector2::zeros(),
            direction: Vector2::new(1.0, 0.0),
        };
        let (mut f, mut n) = (sole(), done);
        let d = crop_at_line(
            &CropSettings::default(),
            &mut f,
            &mut n,
            &line,
            &Vector2::from(desired),
            &Vector2::from(measured),
            Some(turn),
            grid,
        );
        if d != CropDecision::Cropped {
            assert_eq!((f, n), (sole(), done), "a refusal changed the foothold");
        }
        d
    }

    /// `lines-unknown`: the desired CoP at the heel corner, the measured one lagging 8 cm
    /// behind along the ridge. 50° off the normal, it is still evidence once it is far
    /// across; a lag as large with the desired CoP just past the line is not.
    #[test]
    fn a_cop_lagging_along_the_line_crops_only_when_far_across() {
        let grid = CopGrid::new(CopGridSettings::default());
        let dropped = dropped_towards_plus_y();
        assert_eq!(
            decide(0, [-0.09, 0.065], [-0.012, 0.0], &dropped, &grid),
            CropDecision::Cropped
        );
        assert_eq!(
            decide(0, [-0.09, 0.015], [-0.012, 0.0], &dropped, &grid),
            CropDecision::ErrorDirection
        );
    }

    /// `lines-unknown`: a half sole whose top edge is the ridge it was cut at, and a line
    /// of rotation through the measured CoP nearly along that edge. The cut would keep a
    /// sliver; a line 1 cm inside the edge cuts.
    #[test]
    fn a_cut_along_an_edge_of_the_foothold_is_a_sliver() {
        let half = ConvexPolygon::hull(&[
            Vector2::new(-0.0905, -0.0669),
            Vector2::new(0.1725, -0.0669),
            Vector2::new(0.1725, 0.002),
            Vector2::new(-0.0905, -0.001),
        ]);
        let grid = CopGrid::new(CopGridSettings::default());
        let cut = |line: LineOfRotation| {
            let (mut f, mut n) = (half, 0);
            let measured = line.point;
            let desired = measured - Vector2::new(0.0, 0.03);
            let d = crop_at_line(
                &CropSettings::default(),
                &mut f,
                &mut n,
                &line,
                &desired,
                &measured,
                None,
                &grid,
            );
            (d, f, n)
        };
        let along_the_edge = LineOfRotation {
            point: Vector2::new(-0.009, 0.0),
            direction: Vector2::new(0.154, 0.0019).normalize(),
        };
        assert_eq!(
            cut(along_the_edge),
            (CropDecision::WouldLeaveASliver, half, 0)
        );
        let inside = LineOfRotation {
            point: Vector2::new(-0.009, -0.01),
            direction: Vector2::new(1.0, 0.0),
        };
        let (d, f, n) = cut(inside);
        assert_eq!((d, n), (CropDecision::Cropped, 1));
        assert!(f.vertices().iter().all(|v| v.y >= -0.01 - 1e-12));
    }

    #[test]
    fn refuses_without_evidence() {
        let mut grid = CopGrid::new(CopGridSettings::default());
        let dropped = dropped_towards_plus_y();
        let judge = |desired: [f64; 2], measured: [f64; 2], turn: &SoleTurn, grid: &CopGrid| {
            decide(0, desired, measured, turn, grid)
        };
        // desired CoP only 2 mm past
        assert_eq!(
            judge([0.0, 0.002], [0.0, 0.0], &dropped, &grid),
            CropDecision::DesiredCopNotPast
        );
        // error along the line, not across it
        assert_eq!(
            judge([0.0, 0.01], [-0.05, 0.0], &dropped, &grid),
            CropDecision::ErrorDirection
        );
        // the +y side has not turned down: level, or only 2° (5 mm at 15 cm)
        for roll in [0.0, -0.035] {
            let settling = SoleTurn {
                since: UnitQuaternion::identity(),
                now: UnitQuaternion::from_euler_angles(roll, 0.0, 0.0),
            };
            assert_eq!(
                judge([0.0, 0.05], [0.0, 0.0], &settling, &grid),
                CropDecision::NotDropped
            );
        }
        // with every check passed it cuts
        assert_eq!(
            judge([0.0, 0.05], [0.0, 0.0], &dropped, &grid),
            CropDecision::Cropped
        );
        // the CoP has been there
        for _ in 0..3 {
            grid.add(&Vector2::new(0.05, 0.03));
            grid.add(&Vector2::new(-0.05, 0.03));
        }
        assert_eq!(
            judge([0.0, 0.05], [0.0, 0.0], &dropped, &grid),
            CropDecision::CopWasThere
        );
        assert_eq!(
            decide(6, [0.0, 0.05], [0.0, 0.0], &dropped, &grid),
            CropDecision::BudgetSpent
        );
    }
}
