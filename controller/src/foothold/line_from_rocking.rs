//! A line contact found by rocking (paper §III, unknown footholds): a foot that was cut at
//! a line of rotation and then rolls the other way about nearly the same line rests on
//! that line alone, as on a block's edge the plan did not know of. A second crop would
//! cut where the CoP has been, or leave nothing; the foothold becomes the line instead,
//! and the line fit at the end of exploration refines it. A rotation the geometric
//! detector saw has no sense of roll; when its cut would keep a sliver along the last
//! cut, the foot is on that line too (`line_along_cut`).

use super::crop::{CropDecision, CropSettings};
use super::line_of_rotation::LineOfRotation;
use crate::polygon::ConvexPolygon;
use nalgebra::Vector2;

/// The farthest the second line of rotation may pass from the first one's crop, at the
/// point of the first [m]: the two detections of one edge agree within millimetres.
pub const MAX_ROCKING_LINE_OFFSET: f64 = 0.015;

/// `last_crop` is the line the foothold was last cut at, oriented with the kept side on
/// its left; `rolling` is a line of rotation along the foot's angular velocity, so its
/// right side goes down. When the two are within `max_line_shift_angle` of opposite
/// (the kept side now goes down) and `rolling` passes within `MAX_ROCKING_LINE_OFFSET`
/// of the crop, `foothold` becomes the chord of `sole` along the mean of the two lines.
/// `None` when the rotation is not such a rocking.
pub fn line_from_rocking(
    settings: &CropSettings,
    foothold: &mut ConvexPolygon,
    crops_done: &mut u32,
    sole: &ConvexPolygon,
    last_crop: &LineOfRotation,
    rolling: &LineOfRotation,
) -> Option<CropDecision> {
    let cos = last_crop.direction.dot(&rolling.direction);
    if cos > -settings.max_line_shift_angle.cos() {
        return None;
    }
    if rolling.side(&last_crop.point).abs() > MAX_ROCKING_LINE_OFFSET {
        return None;
    }
    if *crops_done >= settings.max_crops {
        return Some(CropDecision::BudgetSpent);
    }
    let direction = (last_crop.direction - rolling.direction).normalize();
    let point: Vector2<f64> = 0.5 * (last_crop.point + rolling.point);
    Some(become_chord(foothold, crops_done, sole, &point, &direction))
}

/// A cut at `rotation` that would keep only a sliver along `last_crop`: when the two are
/// within `max_line_shift_angle` of parallel, either sense, and `rotation` passes within
/// `MAX_ROCKING_LINE_OFFSET` of the crop, `foothold` becomes the chord of `sole` along
/// `rotation`. `None` when the rotation is not along the last cut.
pub fn line_along_cut(
    settings: &CropSettings,
    foothold: &mut ConvexPolygon,
    crops_done: &mut u32,
    sole: &ConvexPolygon,
    last_crop: &LineOfRotation,
    rotation: &LineOfRotation,
) -> Option<CropDecision> {
    let cos = last_crop.direction.dot(&rotation.direction).abs();
    if cos < settings.max_line_shift_angle.cos()
        || rotation.side(&last_crop.point).abs() > MAX_ROCKING_LINE_OFFSET
    {
        return None;
    }
    if *crops_done >= settings.max_crops {
        return Some(CropDecision::BudgetSpent);
    }
    Some(become_chord(
        foothold,
        crops_done,
        sole,
        &rotation.point,
        &rotation.direction,
    ))
}

/// The foothold becomes the chord of `sole` along the line through `point`, a crop.
fn become_chord(
    foothold: &mut ConvexPolygon,
    crops_done: &mut u32,
    sole: &ConvexPolygon,
    point: &Vector2<f64>,
    direction: &Vector2<f64>,
) -> CropDecision {
    let line = sole.chord(point, direction);
    if line.len() != 2 {
        return CropDecision::WouldBeEmpty;
    }
    *foothold = line;
    *crops_done += 1;
    CropDecision::Cropped
}

#[cfg(test)]
mod tests {
    use super::*;

    use super::super::test_sole as sole;

    /// The foot was cut at y = 0 keeping +y (the line along +x has +y on its left).
    fn first_cut() -> LineOfRotation {
        LineOfRotation {
            point: Vector2::new(0.0, 0.0),
            direction: Vector2::new(1.0, 0.0),
        }
    }

    fn half_sole() -> ConvexPolygon {
        sole().clip_left_of(&Vector2::zeros(), &Vector2::new(1.0, 0.0))
    }

    #[test]
    fn rolling_back_about_the_same_edge_makes_it_a_line() {
        let mut f = half_sole();
        let mut crops = 1;
        // the kept +y side goes down: ω along -x, detected 3 mm off and 5° from the cut
        let (s, c) = 5f64.to_radians().sin_cos();
        let rolling = LineOfRotation {
            point: Vector2::new(0.02, 0.003),
            direction: -Vector2::new(c, s),
        };
        let d = line_from_rocking(
            &CropSettings::default(),
            &mut f,
            &mut crops,
            &sole(),
            &first_cut(),
            &rolling,
        );
        assert_eq!(d, Some(CropDecision::Cropped));
        assert_eq!(crops, 2);
        let v = f.vertices();
        assert_eq!(v.len(), 2);
        // the chord runs heel to toe, within the two detections
        assert!(v.iter().all(|p| p.y.abs() < 0.015), "{v:?}");
        assert!((v[0] - v[1]).norm() > 0.25);
    }

    /// A rotation along the cut, in either sense, makes the foothold its chord; one 4 cm
    /// off the cut or across it does not.
    #[test]
    fn a_sliver_along_the_cut_is_that_line() {
        let settings = CropSettings::default();
        for sense in [1.0, -1.0] {
            let (mut f, mut crops) = (half_sole(), 1);
            let along = LineOfRotation {
                point: Vector2::new(-0.01, 0.002),
                direction: Vector2::new(sense, 0.01),
            };
            let d = line_along_cut(&settings, &mut f, &mut crops, &sole(), &first_cut(), &along);
            assert_eq!((d, crops), (Some(CropDecision::Cropped), 2));
            assert_eq!(f.len(), 2);
            assert!(f.vertices().iter().all(|p| p.y.abs() < 0.005), "{f:?}");
        }
        let (mut f, mut crops) = (half_sole(), 1);
        let far = LineOfRotation {
            point: Vector2::new(0.0, 0.04),
            direction: Vector2::new(1.0, 0.0),
        };
        let across = LineOfRotation {
            point: Vector2::new(0.05, 0.0),
            direction: Vector2::new(0.0, 1.0),
        };
        for r in [far, across] {
            let d = line_along_cut(&settings, &mut f, &mut crops, &sole(), &first_cut(), &r);
            assert_eq!(d, None, "{r:?}");
        }
        assert_eq!((f, crops), (half_sole(), 1));
    }

    #[test]
    fn a_rotation_elsewhere_or_towards_the_cut_side_is_not_rocking() {
        let settings = CropSettings::default();
        let mut f = half_sole();
        let mut crops = 1;
        let across = LineOfRotation {
            point: Vector2::new(0.05, 0.03),
            direction: Vector2::new(0.0, 1.0),
        };
        let parallel_far = LineOfRotation {
            point: Vector2::new(0.0, 0.04),
            direction: Vector2::new(-1.0, 0.0),
        };
        // the same edge, the cut side still going down: a crop's case
        let same_way = first_cut();
        for r in [across, parallel_far, same_way] {
            let d = line_from_rocking(&settings, &mut f, &mut crops, &sole(), &first_cut(), &r);
            assert_eq!(d, None, "{r:?}");
        }
        assert_eq!(f, half_sole());
        assert_eq!(crops, 1);
    }
}
