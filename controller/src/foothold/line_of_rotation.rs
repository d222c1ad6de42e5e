//! A line about which the foot rotates, in the sole frame.

use nalgebra::Vector2;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineOfRotation {
    /// A point on the line (sole frame) [m].
    pub point: Vector2<f64>,
    /// Unit direction (sole frame).
    pub direction: Vector2<f64>,
}

impl LineOfRotation {
    /// Signed distance of `p` from the line: positive on its left.
    pub fn side(&self, p: &Vector2<f64>) -> f64 {
        self.direction.x * (p.y - self.point.y) - self.direction.y * (p.x - self.point.x)
    }

    /// Unit normal pointing to the line's left.
    pub fn left_normal(&self) -> Vector2<f64> {
        Vector2::new(-self.direction.y, self.direction.x)
    }

    /// The same line with its direction reversed (left and right swap).
    pub fn reversed(&self) -> Self {
        Self {
            point: self.point,
            direction: -self.direction,
        }
    }

    /// The same line, directed so that `p` lies on its right (the side a crop cuts).
    pub fn with_on_right(&self, p: &Vector2<f64>) -> Self {
        if self.side(p) > 0.0 {
            self.reversed()
        } else {
            *self
        }
    }
}
