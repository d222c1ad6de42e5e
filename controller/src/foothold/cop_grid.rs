//! CoP occupancy grid over the sole (paper §III; DESIGN §4 step 3): where the measured
//! CoP has been. The CoP cannot leave the real support, so a cell it has occupied is
//! supported, and a crop must never cut through such cells.

use nalgebra::Vector2;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CopGridSettings {
    pub cells_x: usize,
    pub cells_y: usize,
    /// Samples in a cell before it counts as occupied.
    pub samples_to_occupy: u16,
    /// Sole bounds covered by the grid (sole frame) [m].
    pub min: Vector2<f64>,
    pub max: Vector2<f64>,
}

impl Default for CopGridSettings {
    fn default() -> Self {
        Self {
            cells_x: 40,
            cells_y: 20,
            samples_to_occupy: 3,
            min: Vector2::new(-0.0905, -0.0669435),
            max: Vector2::new(0.1725, 0.0669435),
        }
    }
}

/// Fixed capacity: 40 x 20 cells.
const MAX_CELLS: usize = 40 * 20;

#[derive(Clone, Debug)]
pub struct CopGrid {
    settings: CopGridSettings,
    counts: [u16; MAX_CELLS],
}

impl CopGrid {
    pub fn new(settings: CopGridSettings) -> Self {
        let mut s = settings;
        s.cells_x = s.cells_x.clamp(1, 40);
        s.cells_y = s.cells_y.clamp(1, MAX_CELLS / s.cells_x);
        Self {
            settings: s,
            counts: [0; MAX_CELLS],
        }
    }

    pub fn reset(&mut self) {
        self.counts = [0; MAX_CELLS];
    }

    fn cell_size(&self) -> Vector2<f64> {
        let s = &self.settings;
        Vector2::new(
            (s.max.x - s.min.x) / s.cells_x as f64,
            (s.max.y - s.min.y) / s.cells_y as f64,
        )
    }

    /// Record a measured CoP (sole frame); points off the grid are ignored.
    pub fn add(&mut self, cop: &Vector2<f64>) {
        let s = &self.settings;
        if !(cop.x.is_finite() && cop.y.is_finite()) {
            return;
        }
        let size = self.cell_size();
        let ix = ((cop.x - s.min.x) / size.x).floor();
        let iy = ((cop.y - s.min.y) / size.y).floor();
        if ix < 0.0 || iy < 0.0 || ix >= s.cells_x as f64 || iy >= s.cells_y as f64 {
            return;
        }
        let i = iy as usize * s.cells_x + ix as usize;
        self.counts[i] = self.counts[i].saturating_add(1);
    }

    /// Centres of the occupied cells.
    pub fn occupied_cells(&self) -> impl Iterator<Item = Vector2<f64>> + '_ {
        let s = self.settings;
        let size = self.cell_size();
        (0..s.cells_x * s.cells_y)
            .filter(move |&i| self.counts[i] >= s.samples_to_occupy)
            .map(move |i| {
                let (ix, iy) = (i % s.cells_x, i / s.cells_x);
                Vector2::new(
                    s.min.x + (ix as f64 + 0.5) * size.x,
                    s.min.y + (iy as f64 + 0.5) * size.y,
                )
            })
    }

    /// Occupied cells wholly on the right of the directed line through `a` along `dir`.
    /// A cell the line crosses says nothing: a detected line passes through the
    /// measured CoP, so its own cell straddles it, and judged by its centre the CoP
    /// had "been" on whichever side that centre fell (`lines-unknown`: 1 mm).
    pub fn occupied_right_of(&self, a: &Vector2<f64>, dir: &Vector2<f64>) -> usize {
        let Some(dir) = dir.try_normalize(1e-12) else {
            return 0;
        };
        let left = Vector2::new(-dir.y, dir.x);
        let half = self.cell_size() / 2.0;
        let reach = left.x.abs() * half.x + left.y.abs() * half.y;
        self.occupied_cells()
            .filter(|c| left.dot(&(c - a)) < -reach)
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_fill_after_three_samples_and_count_by_side() {
        let mut g = CopGrid::new(CopGridSettings::default());
        let p = Vector2::new(0.1, 0.02);
        g.add(&p);
        g.add(&p);
        assert_eq!(g.occupied_cells().count(), 0);
        g.add(&p);
        assert_eq!(g.occupied_cells().count(), 1);
        // the line x = 0 pointing +y: +x is on its right
        assert_eq!(
            g.occupied_right_of(&Vector2::zeros(), &Vector2::new(0.0, 1.0)),
            1
        );
        assert_eq!(
            g.occupied_right_of(&Vector2::zeros(), &Vector2::new(0.0, -1.0)),
            0
        );
        // a line through the cell (its centre just left of it) does not count it
        let centre = g.occupied_cells().next().unwrap();
        for offset in [-0.001, 0.001] {
            let a = centre + Vector2::new(offset, 0.0);
            assert_eq!(g.occupied_right_of(&a, &Vector2::new(0.0, 1.0)), 0);
        }
        g.add(&Vector2::new(f64::NAN, 0.0));
        g.add(&Vector2::new(5.0, 0.0));
        g.reset();
        assert_eq!(g.occupied_cells().count(), 0);
    }
}
