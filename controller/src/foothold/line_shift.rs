//! Moving an expected line foothold onto the line the foot rotates about (paper §III, the
//! map-error case): when the foot rolls about a line nearly parallel to the expected one
//! but off it, the real edge is there. A crop would leave nothing of a line, so the line
//! moves instead, as far along as it reached; the line fit at the end of exploration
//! refines it.

use super::cop_grid::CopGrid;
use super::crop::{CropDecision, CropSettings};
use super::line_of_rotation::LineOfRotation;
use super::line_span::line_spanning;
use crate::polygon::ConvexPolygon;
use nalgebra::Vector2;

/// Move the line `foothold` onto the chord of `rotation` across `sole` when the two are
/// within `max_line_shift_angle` of parallel; `None` when they are not (a rotation across
/// the line is a crop's business). The moved line spans what the foothold did along it
/// (an end within `to_sole_end` of the sole's goes out to it). The evidence is a crop's,
/// less the error direction: along a line the CoP error is mostly tracking, and says
/// nothing about the edge.
#[allow(clippy::too_many_arguments)]
pub fn shift_line_to_rotation(
    settings: &CropSettings,
    foothold: &mut ConvexPolygon,
    crops_done: &mut u32,
    sole: &ConvexPolygon,
    to_sole_end: f64,
    rotation: &LineOfRotation,
    cop_desired: &Vector2<f64>,
    grid: &CopGrid,
) -> Option<CropDecision> {
    let v = foothold.vertices();
    if v.len() != 2 {
        return None;
    }
    let along = (v[1] - v[0]).try_normalize(1e-9)?;
    if along.dot(&rotation.direction).abs() < settings.max_line_shift_angle.cos() {
        return None;
    }
    // A foot on an edge rolls about it, and noise skews the line of that roll: a skewed
    // line through the middle of the foothold once moved a true line 7 mm at the toe and
    // restarted its exploration late (`lines`, 1.8 s).
    // A line of rotation crossing the foothold is a roll about a point of it, as at a
    // block's end under the foot (`lines-unknown`: a 13° roll there moved the line, the
    // next roll moved it back, and its cut end went back out to the toe).
    if rotation.side(&((v[0] + v[1]) * 0.5)).abs() < settings.min_line_shift
        || rotation.side(&v[0]) * rotation.side(&v[1]) < 0.0
    {
        return Some(CropDecision::AboutTheLine);
    }
    if *crops_done >= settings.max_crops {
        return Some(CropDecision::BudgetSpent);
    }
    // Orient the line so the side left behind (where the desired CoP is) is its right.
    let line = rotation.with_on_right(cop_desired);
    if -line.side(cop_desired) < settings.min_desired_cop_distance {
        return Some(CropDecision::DesiredCopNotPast);
    }
    if grid.occupied_right_of(&line.point, &line.direction) >= settings.max_occupied_cells {
        return Some(CropDecision::CopWasThere);
    }
    let moved = line_spanning(sole, &line.point, &line.direction, v, to_sole_end);
    if moved.len() != 2 {
        return Some(CropDecision::WouldBeEmpty);
    }
    *foothold = moved;
    *crops_done += 1;
    Some(CropDecision::Cropped)
}

#[cfg(test)]
mod tests {
    use super::super::cop_grid::CopGridSettings;
    use super::*;

    use super::super::test_sole as sole;

    fn line_at(y: f64) -> ConvexPolygon {
        sole().chord(&Vector2::new(0.0, y), &Vector2::new(1.0, 0.0))
    }

    /// Shift `foothold` with the default settings, `crops` done so far and the CoP asked
    /// for at `desired`.
    fn shift(
        foothold: &mut ConvexPolygon,
        crops: &mut u32,
        rotation: &LineOfRotation,
        desired: Vector2<f64>,
        grid: &CopGrid,
    ) -> Option<CropDecision> {
        let settings = CropSettings::default();
        shift_line_to_rotation(
            &settings,
            foothold,
            crops,
            &sole(),
            0.04,
            rotation,
            &desired,
            grid,
        )
    }

    #[test]
    fn a_roll_beside_the_expected_line_moves_it_there() {
        let mut f = line_at(0.0);
        let rotation = LineOfRotation {
            point: Vector2::new(0.03, -0.02),
            direction: Vector2::new(-1.0, -0.02).normalize(),
        };
        let mut grid = CopGrid::new(CopGridSettings::default());
        let mut crops = 0;
        // the CoP asked for on the expected line, 2 cm off, a long way behind along it
        let desired = Vector2::new(-0.05, 0.0);
        assert_eq!(
            shift(&mut f, &mut crops, &rotation, desired, &grid),
            Some(CropDecision::Cropped)
        );
        assert_eq!(crops, 1);
        assert_eq!(f.len(), 2);
        for p in f.vertices() {
            assert!(
                rotation.side(p).abs() < 1e-9,
                "{p} is off the rotation line"
            );
        }
        // it spans the sole
        let length = (f.vertices()[1] - f.vertices()[0]).norm();
        assert!((length - 0.263).abs() < 0.002, "length {length}");

        // never where the CoP has been: with CoPs measured on the expected line it stays
        let mut f = line_at(0.0);
        for _ in 0..5 {
            for x in [-0.05, 0.0, 0.05] {
                grid.add(&Vector2::new(x, 0.0));
            }
        }
        assert_eq!(
            shift(&mut f, &mut crops, &rotation, desired, &grid),
            Some(CropDecision::CopWasThere)
        );
        assert_eq!(f, line_at(0.0));
    }

    /// The roll of a foot on its edge, skewed by noise (`lines`: 0.5 mm off at the heel,
    /// 7 mm at the toe, the desired CoP 5.2 mm beside it near the toe), leaves the line
    /// alone; the same skewed line 2 cm to the side moves it.
    #[test]
    fn a_roll_about_the_line_itself_does_not_move_it() {
        let heel = Vector2::new(-0.0905, 0.0005);
        let toe = Vector2::new(0.1725, -0.0071);
        let skewed = |dy: f64| LineOfRotation {
            point: heel + Vector2::new(0.0, dy),
            direction: (toe - heel).normalize(),
        };
        let grid = CopGrid::new(CopGridSettings::default());
        let mut crops = 0;
        let desired = Vector2::new(0.106, 0.0);
        let expected =
            ConvexPolygon::hull(&[Vector2::new(-0.0905, 0.0), Vector2::new(0.1365, 0.0)]);
        let mut f = expected;
        assert_eq!(
            shift(&mut f, &mut crops, &skewed(0.0), desired, &grid),
            Some(CropDecision::AboutTheLine)
        );
        assert_eq!((f, crops), (expected, 0));
        let mut f = expected;
        assert_eq!(
            shift(&mut f, &mut crops, &skewed(-0.02), desired, &grid),
            Some(CropDecision::Cropped)
        );
        assert_eq!(crops, 1);
        let middle = (f.vertices()[0] + f.vertices()[1]) * 0.5;
        assert!((middle.y + 0.023).abs() < 0.003, "moved to {middle}");
    }

    /// `lines-unknown`, a block ending under the ankle: a line cut there moves beside
    /// itself with its cut end kept, and a roll skewed across it (about the block's end
    /// corner) does not move it.
    #[test]
    fn a_cut_line_moves_with_its_end_and_a_roll_across_it_leaves_it() {
        let cut = ConvexPolygon::hull(&[Vector2::new(-0.0905, 0.0), Vector2::new(0.002, 0.0)]);
        let grid = CopGrid::new(CopGridSettings::default());
        let mut crops = 0;
        let desired = Vector2::new(-0.05, 0.0);
        let beside = LineOfRotation {
            point: Vector2::new(0.0, -0.015),
            direction: Vector2::new(1.0, 0.0),
        };
        let mut f = cut;
        assert_eq!(
            shift(&mut f, &mut crops, &beside, desired, &grid),
            Some(CropDecision::Cropped)
        );
        let x: Vec<f64> = f.vertices().iter().map(|v| v.x).collect();
        assert!(
            (x[0].min(x[1]) + 0.0905).abs() < 1e-9 && (x[0].max(x[1]) - 0.002).abs() < 1e-9,
            "moved to {:?}",
            f.vertices()
        );
        assert!(f.vertices().iter().all(|v| (v.y + 0.015).abs() < 1e-9));
        // 13° across it, through its middle's side by 1 cm
        let skewed = LineOfRotation {
            point: Vector2::new(-0.0905, -0.02),
            direction: Vector2::new(0.264, 0.06).normalize(),
        };
        let mut f = cut;
        assert!(skewed.side(&Vector2::new(-0.044, 0.0)).abs() > 0.008);
        assert_eq!(
            shift(&mut f, &mut crops, &skewed, desired, &grid),
            Some(CropDecision::AboutTheLine)
        );
        assert_eq!((f, crops), (cut, 1));
    }

    #[test]
    fn a_rotation_across_the_line_or_a_polygon_foothold_is_not_a_shift() {
        let across = LineOfRotation {
            point: Vector2::new(0.1, 0.0),
            direction: Vector2::new(0.0, 1.0),
        };
        let grid = CopGrid::new(CopGridSettings::default());
        let mut crops = 0;
        let desired = Vector2::new(0.0, 0.0);
        let mut f = line_at(0.0);
        assert_eq!(shift(&mut f, &mut crops, &across, desired, &grid), None);
        assert_eq!(f, line_at(0.0));
        let mut full = sole();
        let along = LineOfRotation {
            point: Vector2::new(0.0, 0.02),
            direction: Vector2::new(1.0, 0.0),
        };
        assert_eq!(shift(&mut full, &mut crops, &along, desired, &grid), None);
        assert_eq!(full, sole());
        assert_eq!(crops, 0);
    }
}
