//! Footsteps as the controller holds them: a committed plan's steps in controller types.

use crate::polygon::ConvexPolygon;
use nalgebra::{Isometry3, Point3, Vector2};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left = 0,
    Right = 1,
}

impl Side {
    pub fn other(self) -> Self {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
    pub fn index(self) -> usize {
        self as usize
    }
    pub fn from_index(i: usize) -> Self {
        if i == 0 {
            Side::Left
        } else {
            Side::Right
        }
    }
}

/// What the plan says to expect of a foothold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FootholdKind {
    Full,
    Partial,
    Line,
    Point,
    Unknown,
}

impl FootholdKind {
    /// A line or a point: a hinge the contact forces cannot hold the foot's roll on.
    pub fn is_hinge(self) -> bool {
        matches!(self, FootholdKind::Line | FootholdKind::Point)
    }

    /// Known to be less than the full sole: a partial sole, a line or a point.
    pub fn is_partial(self) -> bool {
        matches!(
            self,
            FootholdKind::Partial | FootholdKind::Line | FootholdKind::Point
        )
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footstep {
    pub side: Side,
    /// Sole frame in world.
    pub sole_pose: Isometry3<f64>,
    pub swing_time: f64,
    pub transfer_time: f64,
    pub swing_height: f64,
    /// Expected foothold in the sole frame; the full sole when nothing is known.
    pub foothold: ConvexPolygon,
    pub foothold_kind: FootholdKind,
    pub explore: bool,
}

impl Footstep {
    /// A point of the foothold (sole frame) in world x, y.
    pub fn to_world_xy(&self, p_sole: &Vector2<f64>) -> Vector2<f64> {
        (self.sole_pose * Point3::new(p_sole.x, p_sole.y, 0.0))
            .coords
            .xy()
    }

    /// The foothold centroid in world x, y: where the CMP rests on this foot.
    pub fn foothold_centroid_world(&self) -> Vector2<f64> {
        self.to_world_xy(&self.foothold.centroid())
    }

    /// The foothold polygon in world x, y.
    pub fn foothold_world(&self) -> ConvexPolygon {
        let mut pts = [Vector2::zeros(); crate::polygon::MAX_VERTICES];
        let v = self.foothold.vertices();
        for (i, p) in v.iter().enumerate() {
            pts[i] = self.to_world_xy(p);
        }
        ConvexPolygon::hull(&pts[..v.len()])
    }
}
