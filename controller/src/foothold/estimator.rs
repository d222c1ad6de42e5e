//! Per-foot foothold estimation (paper §III): exploration, rotation detection, crop
//! checks and crops, the CoP hull and the line fit, reset at every touchdown.
//! Everything it knows comes from the controller's own sensing and the plan.

use super::contact_points::{contact_points, CONTACT_POINTS_PER_FOOT};
use super::cop_grid::{CopGrid, CopGridSettings};
use super::crop::{crop_at_line, CropDecision, CropSettings};
use super::explore::{Exploration, ExplorationSettings};
use super::foot_drop::SoleTurn;
use super::line_fit::{fit_line, LineFit};
use super::line_from_rocking::{line_along_cut, line_from_rocking};
use super::line_of_rotation::LineOfRotation;
use super::line_shift::shift_line_to_rotation;
use super::line_span::line_spanning;
use super::line_watch::{shift_to_cops, LineWatchSettings};
use super::post_fit::post_over_cops;
use super::rotation_geometric::{GeometricDetectorSettings, GeometricRotationDetector};
use super::rotation_velocity::{VelocityDetectorSettings, VelocityRotationDetector};
use crate::polygon::{ConvexPolygon, MAX_VERTICES};
use crate::walking::FootholdKind;
use nalgebra::{UnitQuaternion, Vector2, Vector3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RotationDetectors {
    Velocity,
    Geometric,
    Both,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootholdEstimatorSettings {
    pub detectors: RotationDetectors,
    pub velocity: VelocityDetectorSettings,
    pub geometric: GeometricDetectorSettings,
    pub crop: CropSettings,
    pub grid: CopGridSettings,
    pub exploration: ExplorationSettings,
    /// Weight ratio between consecutive CoP samples in the line fit (newest weighs 1).
    pub line_fit_decay: f64,
    /// When nothing was expected and the CoP could only move along a line (its history
    /// within `line_max_residual` RMS of one, over at least `line_min_length`), the
    /// foothold is that line [m].
    pub line_max_residual: f64,
    pub line_min_length: f64,
    /// A fitted line keeps the foothold's ends along it, except an end this close to the
    /// sole's own, which goes out to the sole's [m]: the planner's sole ends at the main
    /// collision box (0.137 m), this one at the toe (0.1725 m), which also bears on an
    /// edge once the foot pitches 0.03°.
    pub line_end_to_sole_end: f64,
    /// Below this normal force the measured CoP is meaningless [N].
    pub min_force: f64,
    /// CoPs measured under less normal force stay out of the conservative foothold (the
    /// CoPs' hull) [N]: the force sensor's noise scattered the CoPs measured at 50 to 70 N
    /// just after touchdown 1.5 cm around a 2 x 2 cm post; in a trial that pushed the CoP
    /// to the foothold's corners, the hull of them let it off the post (the foot rolled
    /// 8°).
    pub hull_min_force: f64,
    /// An expected point stays its expected shape, moved the least that holds the firm
    /// CoPs, when that is no farther than this [m]; farther, the plan was off by more
    /// than the CoPs can say, and the foothold is their hull.
    pub point_max_shift: f64,
    /// A line walked on unexplored follows the measured CoP across it.
    pub line_watch: LineWatchSettings,
}

impl Default for FootholdEstimatorSettings {
    fn default() -> Self {
        Self {
            detectors: RotationDetectors::Both,
            velocity: VelocityDetectorSettings::default(),
            geometric: GeometricDetectorSettings::default(),
            crop: CropSettings::default(),
            grid: CopGridSettings::default(),
            exploration: ExplorationSettings::default(),
            line_fit_decay: 0.999,
            line_max_residual: 0.003,
            line_min_length: 0.06,
            line_end_to_sole_end: 0.04,
            min_force: 30.0,
            hull_min_force: 200.0,
            point_max_shift: 0.003,
            line_watch: LineWatchSettings::default(),
        }
    }
}

/// One tick of what the controller measures of a foot in contact.
#[derive(Clone, Copy, Debug)]
pub struct FootMeasurement {
    pub cop_sole: Vector2<f64>,
    pub fz: f64,
    pub omega_world: Vector3<f64>,
    pub sole_orientation: UnitQuaternion<f64>,
    /// Terrain normal under the foot when known, else world up.
    pub ground_normal_world: Vector3<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExplorationPhase {
    None,
    Waiting,
    Running,
    Done,
}

#[derive(Clone, Copy, Debug)]
pub struct FootholdUpdate {
    /// The desired CoP exploration asks for (sole frame), if exploring.
    pub cop_desired: Option<Vector2<f64>>,
    pub cropped: bool,
    pub last_decision: Option<CropDecision>,
    pub phase: ExplorationPhase,
}

const HISTORY: usize = 4096;
/// The longest CoP window a watched line follows (`LineWatchSettings::window`).
const MAX_WATCH_WINDOW: usize = 256;

pub struct FootholdEstimator {
    settings: FootholdEstimatorSettings,
    foothold: ConvexPolygon,
    /// This support phase's expected foothold (the full sole when nothing was expected).
    expected: ConvexPolygon,
    /// The start when nothing is expected, and the outline a line or post is clipped to.
    full_sole: ConvexPolygon,
    /// What an unknown foothold nothing rotated on ends as.
    flat_sole: ConvexPolygon,
    kind: FootholdKind,
    grid: CopGrid,
    crops: u32,
    /// The line of this support phase's last crop, the kept side on its left.
    last_crop: Option<LineOfRotation>,
    /// The sole's orientation when the crop checks' foot-drop measurement began: the
    /// first detecting tick, then each crop.
    drop_reference: Option<UnitQuaternion<f64>>,
    velocity: VelocityRotationDetector,
    geometric: GeometricRotationDetector,
    exploration: Option<Exploration>,
    exploration_time: Option<f64>,
    touchdown_time: f64,
    history: [Vector2<f64>; HISTORY],
    history_len: usize,
    history_head: usize,
    /// The hull of this support phase's CoPs measured under at least `hull_min_force`.
    firm_cops: ConvexPolygon,
    line: Option<LineFit>,
}

impl FootholdEstimator {
    pub fn new(settings: FootholdEstimatorSettings, full_sole: ConvexPolygon) -> Self {
        Self {
            settings,
            foothold: full_sole,
            expected: full_sole,
            full_sole,
            flat_sole: full_sole,
            kind: FootholdKind::Full,
            grid: CopGrid::new(settings.grid),
            crops: 0,
            last_crop: None,
            drop_reference: None,
            velocity: VelocityRotationDetector::new(settings.velocity),
            geometric: GeometricRotationDetector::new(settings.geometric),
            exploration: None,
            exploration_time: None,
            touchdown_time: 0.0,
            history: [Vector2::zeros(); HISTORY],
            history_len: 0,
            history_head: 0,
            firm_cops: ConvexPolygon::default(),
            line: None,
        }
    }

    /// End an unknown foothold explored without a crop or a line as `sole`, not the full
    /// sole it started from.
    pub fn with_flat_sole(mut self, sole: ConvexPolygon) -> Self {
        self.flat_sole = sole;
        self
    }

    /// A new support phase: start from the expected foothold (the full sole when unknown),
    /// reset the grid, the crop count and the detectors.
    pub fn touchdown(
        &mut self,
        time: f64,
        expected: Option<(&ConvexPolygon, FootholdKind)>,
        explore: bool,
    ) {
        let (f, kind) = match expected {
            Some((p, k)) if !p.is_empty() && k != FootholdKind::Unknown => (*p, k),
            _ => (self.full_sole, FootholdKind::Unknown),
        };
        self.foothold = f;
        self.expected = f;
        self.kind = kind;
        self.grid.reset();
        self.crops = 0;
        self.last_crop = None;
        self.drop_reference = None;
        self.velocity.reset();
        self.history_len = 0;
        self.history_head = 0;
        self.firm_cops = ConvexPolygon::default();
        self.line = None;
        self.exploration_time = None;
        self.touchdown_time = time;
        self.exploration =
            explore.then(|| Exploration::new(self.settings.exploration, time, &self.foothold));
    }

    pub fn foothold(&self) -> &ConvexPolygon {
        &self.foothold
    }

    pub fn crops(&self) -> u32 {
        self.crops
    }

    pub fn kind(&self) -> FootholdKind {
        self.kind
    }

    pub fn fitted_line(&self) -> Option<LineFit> {
        self.line
    }

    /// Seconds from touchdown to the end of exploration, once it has ended.
    pub fn exploration_time(&self) -> Option<f64> {
        self.exploration_time
    }

    pub fn phase(&self, time: f64) -> ExplorationPhase {
        match &self.exploration {
            None if self.exploration_time.is_some() => ExplorationPhase::Done,
            None => ExplorationPhase::None,
            Some(e) if e.is_finished() => ExplorationPhase::Done,
            Some(e) if e.elapsed(time) < e.settings.start_delay => ExplorationPhase::Waiting,
            Some(_) => ExplorationPhase::Running,
        }
    }

    pub fn is_exploring(&self) -> bool {
        self.exploration.as_ref().is_some_and(|e| !e.is_finished())
    }

    /// The QP's 4 contact points for this foot (sole frame).
    pub fn contact_points(&self) -> [Vector2<f64>; CONTACT_POINTS_PER_FOOT] {
        contact_points(&self.foothold)
    }

    /// The convex hull of the CoPs measured under a firm load: a conservative foothold.
    pub fn cop_hull(&self) -> ConvexPolygon {
        self.firm_cops
    }

    fn record(&mut self, cop: Vector2<f64>, fz: f64) {
        if fz >= self.settings.hull_min_force {
            let mut points = [Vector2::zeros(); MAX_VERTICES + 1];
            let n = self.firm_cops.len();
            points[..n].copy_from_slice(self.firm_cops.vertices());
            points[n] = cop;
            self.firm_cops = ConvexPolygon::hull(&points[..=n]);
        }
        self.history[self.history_head] = cop;
        self.history_head = (self.history_head + 1) % HISTORY;
        self.history_len = (self.history_len + 1).min(HISTORY);
        self.grid.add(&cop);
    }

    /// The newest CoP samples, oldest first, as many as fit in `out` and there are;
    /// returns how many.
    fn history_newest(&self, out: &mut [Vector2<f64>]) -> usize {
        let n = self.history_len.min(out.len());
        let start = (self.history_head + HISTORY - n) % HISTORY;
        for (i, o) in out.iter_mut().take(n).enumerate() {
            *o = self.history[(start + i) % HISTORY];
        }
        n
    }

    /// One tick while the foot is in contact. `cop_desired` is what the controller asked
    /// of this foot last tick (sole frame).
    pub fn update(
        &mut self,
        time: f64,
        dt: f64,
        m: &FootMeasurement,
        cop_desired: &Vector2<f64>,
    ) -> FootholdUpdate {
        let mut update = FootholdUpdate {
            cop_desired: None,
            cropped: false,
            last_decision: None,
            phase: self.phase(time),
        };
        let loaded = m.fz >= self.settings.min_force && m.cop_sole.iter().all(|v| v.is_finite());
        let detecting = self
            .exploration
            .as_ref()
            .is_some_and(|e| !e.is_finished() && e.elapsed(time) >= e.settings.start_delay);
        // A line walked on unexplored (the foot landed with the ICP outside the support)
        // is still watched: landed 1.2 cm beside its expected line, a foot rolled 45° onto
        // the block's face in the first weight shift, its ankle roll holding the CoP
        // where the controller believed the line to be, while the measured CoP sat on
        // the real one all along.
        let watching = self.kind == FootholdKind::Line
            && self.exploration.is_none()
            && time - self.touchdown_time >= self.settings.exploration.start_delay;
        if loaded && watching {
            self.record(m.cop_sole, m.fz);
            self.follow_cop_across_line();
            return update;
        }
        if !loaded || !detecting {
            if let Some(e) = self.exploration.as_mut() {
                update.cop_desired = e.desired_cop(time, &self.foothold);
            }
            return update;
        }
        self.record(m.cop_sole, m.fz);
        let turn = SoleTurn {
            since: *self.drop_reference.get_or_insert(m.sole_orientation),
            now: m.sole_orientation,
        };

        let by_velocity = match self.settings.detectors {
            RotationDetectors::Velocity | RotationDetectors::Both => {
                self.velocity
                    .update(dt, &m.omega_world, &m.sole_orientation, &m.cop_sole)
            }
            RotationDetectors::Geometric => None,
        };
        let by_geometry = match self.settings.detectors {
            RotationDetectors::Geometric | RotationDetectors::Both => {
                self.geometric
                    .update(&m.sole_orientation, &m.ground_normal_world, &m.cop_sole)
                    .1
            }
            RotationDetectors::Velocity => None,
        };
        let line: Option<LineOfRotation> = by_velocity.or(by_geometry);
        if let Some(line) = line {
            let d = self.judge_rotation(
                &line,
                by_velocity.is_some(),
                cop_desired,
                &m.cop_sole,
                &turn,
            );
            update.last_decision = Some(d);
            if d == CropDecision::Cropped {
                update.cropped = true;
                self.drop_reference = Some(m.sole_orientation);
                self.velocity.reset();
                if let Some(e) = self.exploration.as_mut() {
                    e.restart(time, m.cop_sole, &self.foothold, &line);
                }
            }
        }

        if let Some(e) = self.exploration.as_mut() {
            update.cop_desired = e.desired_cop(time, &self.foothold);
            if e.is_finished() {
                self.exploration_time = Some(e.elapsed(time));
                self.finish_exploration();
            }
        }
        update.phase = self.phase(time);
        update
    }

    /// What a detected line of rotation does to the foothold: a line the foot rolls beside
    /// moves there; a foot rolling back about the line it was cut at rests on that line
    /// alone (told by the sense of the angular velocity, so `along_omega` lines only);
    /// anything else is cut.
    fn judge_rotation(
        &mut self,
        line: &LineOfRotation,
        along_omega: bool,
        cop_desired: &Vector2<f64>,
        cop_measured: &Vector2<f64>,
        turn: &SoleTurn,
    ) -> CropDecision {
        let settings = &self.settings.crop;
        if self.kind == FootholdKind::Line {
            let shifted = shift_line_to_rotation(
                settings,
                &mut self.foothold,
                &mut self.crops,
                &self.full_sole,
                self.settings.line_end_to_sole_end,
                line,
                cop_desired,
                &self.grid,
            );
            if let Some(d) = shifted {
                return d;
            }
        }
        if let (false, true, Some(last)) = (self.kind.is_hinge(), along_omega, self.last_crop) {
            let rocked = line_from_rocking(
                settings,
                &mut self.foothold,
                &mut self.crops,
                &self.full_sole,
                &last,
                line,
            );
            if let Some(d) = rocked {
                return self.on_a_line_if(d);
            }
        }
        // The foot-drop check guards expected lines only: a sole held flat on an edge
        // nobody knew of rolls a degree or two, and with the check on every foothold
        // `lines-unknown` kept the full sole there and fell (0/6; 4/6 with it on
        // expected lines only).
        let turn = (self.kind == FootholdKind::Line).then_some(turn);
        let d = crop_at_line(
            settings,
            &mut self.foothold,
            &mut self.crops,
            line,
            cop_desired,
            cop_measured,
            turn,
            &self.grid,
        );
        if d == CropDecision::Cropped {
            // oriented as crop_at_line cut: the desired CoP's side went
            self.last_crop = Some(line.with_on_right(cop_desired));
        }
        // A roll about an edge the foothold was cut at, whichever detector saw it, is a
        // foot on that line: kept as a sliver, it took a 3-corner round (1.4 s) and the
        // line fit saw only the sliver's end of the CoPs (`lines-unknown`, 8 cm short).
        if let (CropDecision::WouldLeaveASliver, false, Some(last)) =
            (d, self.kind.is_hinge(), self.last_crop)
        {
            let along = line_along_cut(
                settings,
                &mut self.foothold,
                &mut self.crops,
                &self.full_sole,
                &last,
                line,
            );
            if let Some(d) = along {
                return self.on_a_line_if(d);
            }
        }
        d
    }

    /// A rule that finds the foot on a line made the foothold that line when it `Cropped`.
    fn on_a_line_if(&mut self, d: CropDecision) -> CropDecision {
        if d == CropDecision::Cropped {
            self.kind = FootholdKind::Line;
        }
        d
    }

    /// Move the line foothold across itself onto the newest measured CoPs, when they
    /// agree on a place beside it.
    fn follow_cop_across_line(&mut self) {
        // only the newest samples count: copy those, oldest first
        let mut buf = [Vector2::zeros(); MAX_WATCH_WINDOW];
        let window = self.settings.line_watch.window.min(MAX_WATCH_WINDOW);
        let k = self.history_newest(&mut buf[..window]);
        let Some(shift) = shift_to_cops(&self.settings.line_watch, &self.foothold, &buf[..k])
        else {
            return;
        };
        let mut moved = [Vector2::zeros(); 2];
        for (m, v) in moved.iter_mut().zip(self.foothold.vertices()) {
            *m = v + shift;
        }
        self.foothold = ConvexPolygon::hull(&moved);
    }

    /// On an expected line, replace the foothold by the fitted line's chord of the sole,
    /// as far along it as the foothold and the CoP went;
    /// where nothing was expected, do so when the CoP history is a line, and end as the
    /// flat sole when it is not and nothing was cut. On an expected
    /// point, the foothold is the expected post moved the least that holds the firm
    /// CoPs, if that is a small move; else it is where the CoP was under load (its
    /// hull): the post is there, wherever the foot landed on it.
    fn finish_exploration(&mut self) {
        if self.kind == FootholdKind::Point {
            let hull = self.cop_hull();
            let near = post_over_cops(&self.expected, &hull, &self.full_sole).filter(|p| {
                (p.centroid() - self.expected.centroid()).norm() <= self.settings.point_max_shift
            });
            if let Some(post) = near {
                self.foothold = post;
            } else if !hull.is_empty() {
                self.foothold = hull;
            }
            return;
        }
        let mut buf = [Vector2::zeros(); HISTORY];
        let n = self.history_newest(&mut buf);
        let fit = fit_line(&buf[..n], self.settings.line_fit_decay);
        let line_like = fit.is_some_and(|f| {
            f.rms_residual <= self.settings.line_max_residual
                && f.length >= self.settings.line_min_length
        });
        if self.kind == FootholdKind::Unknown && !line_like {
            if self.crops == 0 {
                self.foothold = self.flat_sole;
            }
            return;
        }
        let Some(fit) = fit else {
            return;
        };
        match self.kind {
            FootholdKind::Line => {}
            FootholdKind::Unknown => self.kind = FootholdKind::Line,
            _ => return,
        }
        self.line = Some(fit);
        // The fit says where the line runs, not how far: it keeps the ends of the foothold
        // so far (an expected line's, or the cropped sole's), and wherever the CoP has
        // been. Taken across the whole sole, a stone ending under the ankle became a line
        // to the toe, and the foot tipped over the stone's end (`random-lines`).
        let line = line_spanning(
            &self.full_sole,
            &fit.point,
            &fit.direction,
            self.foothold.vertices().iter().chain(&buf[..n]),
            self.settings.line_end_to_sole_end,
        );
        if !line.is_empty() {
            self.foothold = line;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use super::super::test_sole as sole;

    /// Run exploration to its end against a toy plant: `plant(t, cop_desired)` gives the
    /// measured CoP and the foot's roll rate [rad/s]. Returns the end time and when the
    /// foothold first changed.
    fn explore_with(
        est: &mut FootholdEstimator,
        plant: impl Fn(f64, &Vector2<f64>) -> (Vector2<f64>, f64),
    ) -> (f64, Option<f64>) {
        explore_watching(est, plant, |_, _| {})
    }

    /// `explore_with`, showing `watch` the estimator after every tick.
    fn explore_watching(
        est: &mut FootholdEstimator,
        plant: impl Fn(f64, &Vector2<f64>) -> (Vector2<f64>, f64),
        mut watch: impl FnMut(f64, &FootholdEstimator),
    ) -> (f64, Option<f64>) {
        let dt = 1e-3;
        let mut cop_desired: Vector2<f64> = Vector2::zeros();
        let mut t = 0.0;
        let mut first_change = None;
        // the toy foot turns at the roll rate the plant gives
        let mut roll_angle = 0.0;
        while t < 12.0 && est.phase(t) != ExplorationPhase::Done {
            t += dt;
            let (cop, roll) = plant(t, &cop_desired);
            roll_angle += roll * dt;
            let m = FootMeasurement {
                cop_sole: cop,
                fz: 800.0,
                omega_world: Vector3::new(roll, 0.0, 0.0),
                sole_orientation: UnitQuaternion::from_euler_angles(roll_angle, 0.0, 0.0),
                ground_normal_world: Vector3::z(),
            };
            let u = est.update(t, dt, &m, &cop_desired);
            if u.cropped && first_change.is_none() {
                first_change = Some(t);
            }
            if let Some(c) = u.cop_desired {
                cop_desired = c;
            }
            watch(t, est);
        }
        (t, first_change)
    }

    /// A toy plant of a foot on a ridge along x at `ridge_y`: the measured CoP follows the
    /// desired one along the ridge but cannot leave it (it wanders `wander` m across at
    /// `wander_rad_s`), and the foot rolls at 1 rad/s towards the desired CoP's side.
    fn on_ridge(
        ridge_y: f64,
        wander: f64,
        wander_rad_s: f64,
    ) -> impl Fn(f64, &Vector2<f64>) -> (Vector2<f64>, f64) {
        move |t, cop_desired| {
            let across = wander * (t * wander_rad_s).sin();
            let cop = Vector2::new(cop_desired.x.clamp(-0.09, 0.17), ridge_y + across);
            let off = cop_desired.y - ridge_y;
            let roll = if off.abs() > 0.004 {
                -off.signum()
            } else {
                0.0
            };
            (cop, roll)
        }
    }

    /// Explore on a ridge at `ridge_y` with a little noise across it.
    fn explore_on_ridge(est: &mut FootholdEstimator, ridge_y: f64) -> (f64, Option<f64>) {
        explore_with(est, on_ridge(ridge_y, 2e-4, 50.0))
    }

    fn assert_fitted_to_ridge(est: &FootholdEstimator, t: f64, ridge_y: f64) {
        assert_eq!(
            est.phase(t),
            ExplorationPhase::Done,
            "exploration did not finish"
        );
        assert!(est.crops() >= 1 && est.crops() <= 6);
        let line = est.fitted_line().expect("a line was fitted");
        assert!(line.direction.x.abs() > 0.999);
        assert!(
            (line.point.y - ridge_y).abs() < 1e-3,
            "line offset {}",
            line.point.y - ridge_y
        );
        // the foothold is now the ridge's chord of the sole
        let f = est.foothold();
        assert_eq!(f.len(), 2);
        assert!(f.vertices().iter().all(|v| (v.y - ridge_y).abs() < 1e-3));
        assert_eq!(est.contact_points().len(), 4);
        let hull = est.cop_hull();
        assert!(hull.vertices().iter().all(|v| (v.y - ridge_y).abs() < 1e-3));
    }

    /// A line is expected but nothing of where: exploration crops the sole to the ridge.
    #[test]
    fn exploration_on_a_line_crops_and_fits_the_ridge() {
        let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole());
        est.touchdown(0.0, Some((&sole(), FootholdKind::Line)), true);
        let (t, _) = explore_on_ridge(&mut est, 0.01);
        assert_fitted_to_ridge(&est, t, 0.01);
    }

    /// The map puts the line 2 cm off the ridge: the first verified roll moves the line
    /// onto the ridge, long before the fit at the end.
    #[test]
    fn a_line_expected_two_centimetres_off_moves_onto_the_ridge() {
        let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole());
        let expected = sole().chord(&Vector2::new(0.0, 0.03), &Vector2::new(1.0, 0.0));
        est.touchdown(0.0, Some((&expected, FootholdKind::Line)), true);
        let (t, moved) = explore_on_ridge(&mut est, 0.01);
        let moved = moved.expect("the line never moved");
        assert!(moved < 0.2, "the line moved only at {moved:.3} s");
        assert_fitted_to_ridge(&est, t, 0.01);
    }

    /// A line walked on unexplored, 1.2 cm beside the ridge the foot really stands on:
    /// the measured CoP, which can only be on the ridge, moves the line there within
    /// a few tens of milliseconds, keeping its direction and ends; a CoP on the line
    /// leaves it. A full foothold is not watched.
    #[test]
    fn an_unexplored_line_follows_the_measured_cop_across_it() {
        let ridge_y = -0.012;
        let run = |expected: &ConvexPolygon, kind: FootholdKind, cop_y: f64| {
            let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole());
            est.touchdown(0.0, Some((expected, kind)), false);
            let mut moved_at = None;
            for k in 1..=300 {
                let t = k as f64 * 1e-3;
                let wobble = 5e-4 * (t * 300.0).sin();
                let m = FootMeasurement {
                    cop_sole: Vector2::new(0.03 * (t * 10.0).sin(), cop_y + wobble),
                    fz: 900.0,
                    omega_world: Vector3::zeros(),
                    sole_orientation: UnitQuaternion::identity(),
                    ground_normal_world: Vector3::z(),
                };
                est.update(t, 1e-3, &m, &Vector2::zeros());
                if moved_at.is_none() && est.foothold() != expected {
                    moved_at = Some(t);
                }
            }
            (est, moved_at)
        };
        let line = line_along_x_to(0.0, 0.137);
        let (est, moved_at) = run(&line, FootholdKind::Line, ridge_y);
        let moved_at = moved_at.expect("the line never moved");
        assert!(moved_at < 0.1, "the line moved only at {moved_at:.3} s");
        let f = est.foothold();
        assert_eq!(f.len(), 2);
        assert!(
            f.vertices().iter().all(|v| (v.y - ridge_y).abs() < 1e-3),
            "{:?}",
            f.vertices()
        );
        assert_eq!(x_extent(f), x_extent(&line));
        assert_eq!(est.phase(0.3), ExplorationPhase::None);
        // on the line: stays
        let (est, moved_at) = run(&line, FootholdKind::Line, 0.001);
        assert_eq!(moved_at, None);
        assert_eq!(est.foothold(), &line);
        // a full sole walked on unexplored is not a line: no CoP moves it
        let (est, moved_at) = run(&sole(), FootholdKind::Full, ridge_y);
        assert_eq!(moved_at, None);
        assert_eq!(est.foothold(), &sole());
    }

    /// An expected line along x at `ridge_y`, from the heel to `end_x`.
    fn line_along_x_to(ridge_y: f64, end_x: f64) -> ConvexPolygon {
        let x = Vector2::new(1.0, 0.0);
        sole().chord(&Vector2::new(0.0, ridge_y), &x).clipped_along(
            &Vector2::zeros(),
            &x,
            -1.0,
            end_x,
        )
    }

    /// An estimator that has just touched down on `expected`, a line, and explores it.
    fn exploring_line(expected: &ConvexPolygon) -> FootholdEstimator {
        let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole());
        est.touchdown(0.0, Some((expected, FootholdKind::Line)), true);
        est
    }

    /// The smallest and largest x of a polygon's vertices.
    fn x_extent(p: &ConvexPolygon) -> (f64, f64) {
        p.vertices()
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v.x), hi.max(v.x))
            })
    }

    /// A line expected from the middle of the sole (x = 17 mm, a stone's end) to the
    /// toe, the foot landed on that end with its toe a little high: asked forward, the
    /// CoP stays at the stone's end while the toe turns down at 1 rad/s for `turning`
    /// seconds, then the CoP can follow along the line if `toe_lands`. Returns the crops
    /// and the foothold's x extent when exploration is done.
    fn explore_from_a_stone_end(turning: f64, toe_lands: bool) -> (u32, (f64, f64)) {
        let end = 0.017;
        let mut est = exploring_line(&line_along_x_to(0.0, 0.137).clipped_along(
            &Vector2::zeros(),
            &Vector2::new(1.0, 0.0),
            end,
            1.0,
        ));
        let dt = 1e-3;
        let (mut t, mut pitch, mut turned) = (0.0, 0.0, 0.0);
        let mut cop_desired: Vector2<f64> = Vector2::new(end, 0.0);
        while t < 12.0 && est.phase(t) != ExplorationPhase::Done {
            t += dt;
            let asked_forward = cop_desired.x > end + 0.004;
            let landed = toe_lands && turned >= turning;
            let rate = if asked_forward && turned < turning {
                1.0
            } else {
                0.0
            };
            turned += rate * dt;
            pitch += rate * dt;
            let cop = if landed {
                Vector2::new(cop_desired.x.clamp(end, 0.137), 0.0)
            } else {
                Vector2::new(end, 0.0)
            };
            let m = FootMeasurement {
                cop_sole: cop,
                fz: 800.0,
                omega_world: Vector3::new(0.0, rate, 0.0),
                sole_orientation: UnitQuaternion::from_euler_angles(0.0, pitch, 0.0),
                ground_normal_world: Vector3::z(),
            };
            if let Some(c) = est.update(t, dt, &m, &cop_desired).cop_desired {
                cop_desired = c;
            }
        }
        assert_eq!(est.phase(t), ExplorationPhase::Done);
        (est.crops(), x_extent(est.foothold()))
    }

    /// A toe that turns down 0.03 rad onto its line (4.5 mm at 15 cm) is settling, not
    /// tipping off an edge: the line is kept. A foot that keeps turning is cut at the
    /// stone's end. (Before the foot-drop check a crop at the first 1.5° cut a
    /// `random-lines` line to its end corner.)
    #[test]
    fn a_toe_settling_onto_its_line_keeps_it_and_one_tipping_off_is_cut() {
        let (crops, (_, hi)) = explore_from_a_stone_end(0.03, true);
        assert_eq!(crops, 0, "the settling foot's line was cut to x <= {hi:.3}");
        assert!(hi > 0.13, "the line ends at {hi:.3}");
        let (crops, (_, hi)) = explore_from_a_stone_end(0.5, false);
        assert!(crops >= 1, "the tipping foot was never cut");
        assert!(hi < 0.025, "the tipping foot's foothold reaches {hi:.3}");
    }

    /// A line expected from the heel to the ankle, where the stone ends: the fit keeps
    /// that end. (It had been the sole's whole chord, out to the toe.)
    #[test]
    fn a_line_ending_under_the_ankle_keeps_its_end() {
        let ridge_y = 0.01;
        let mut est = exploring_line(&line_along_x_to(ridge_y, 0.0));
        let (t, _) = explore_with(&mut est, |t, cop_desired| {
            let wobble = 2e-4 * (t * 50.0).sin();
            (
                Vector2::new(cop_desired.x.clamp(-0.09, 0.0), ridge_y + wobble),
                0.0,
            )
        });
        assert_eq!(est.phase(t), ExplorationPhase::Done);
        assert!(est.fitted_line().is_some(), "no line was fitted");
        assert_eq!(est.foothold().len(), 2);
        let (lo, hi) = x_extent(est.foothold());
        assert!(
            hi < 0.002,
            "the line reaches {hi:.3} m, past the stone's end at 0"
        );
        assert!(
            lo < -0.085,
            "the line starts at {lo:.3} m, short of the heel"
        );
    }

    /// A line expected out to the planner's sole end (0.137 m), on a ridge the whole sole
    /// rests on: the fit takes it out to this sole's toe (0.1725 m), as the real foot bears
    /// on an edge there.
    #[test]
    fn a_line_ending_near_the_sole_end_goes_out_to_it() {
        let ridge_y = 0.01;
        let mut est = exploring_line(&line_along_x_to(ridge_y, 0.137));
        let (t, _) = explore_on_ridge(&mut est, ridge_y);
        assert_eq!(est.phase(t), ExplorationPhase::Done);
        let (_, hi) = x_extent(est.foothold());
        let (_, toe) = x_extent(&sole());
        assert!(
            (hi - toe).abs() < 1e-6,
            "the line ends at {hi:.4} m, the toe is at {toe:.4} m"
        );
    }

    /// The main box's bottom, shorter than `sole()` at the toe: the flat sole in the tests.
    fn flat_sole() -> ConvexPolygon {
        crate::sole::main_box_sole()
    }

    /// Nothing expected, a ridge under the sole: the crops and the CoP history make it a
    /// line, not the flat sole.
    #[test]
    fn an_unknown_foothold_on_a_ridge_is_found_to_be_a_line() {
        let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole())
            .with_flat_sole(flat_sole());
        est.touchdown(0.0, None, true);
        assert_eq!(est.kind(), FootholdKind::Unknown);
        let (t, _) = explore_on_ridge(&mut est, 0.01);
        assert_eq!(est.kind(), FootholdKind::Line);
        assert_fitted_to_ridge(&est, t, 0.01);
    }

    /// Nothing expected, a ridge at y = 1 cm, and a CoP that wanders 6 mm across it (so its
    /// history is no line): the foot is cut at the ridge once, rolls back about it, and is
    /// then on the line, well before exploration ends.
    #[test]
    fn a_foot_rocking_on_an_unknown_ridge_is_on_a_line() {
        let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole())
            .with_flat_sole(flat_sole());
        est.touchdown(0.0, None, true);
        let ridge_y = 0.01;
        let mut line_at = None;
        let (t, _) = explore_watching(&mut est, on_ridge(ridge_y, 0.006, 7.0), |t, est| {
            if line_at.is_none() && est.kind() == FootholdKind::Line {
                line_at = Some(t);
                let v = est.foothold().vertices();
                assert_eq!(v.len(), 2);
                assert!(v.iter().all(|p| (p.y - ridge_y).abs() < 0.005), "{v:?}");
            }
        });
        let line_at = line_at.expect("the rocking foot was found on a line");
        assert!(
            line_at < t - 0.3,
            "on a line at {line_at} s, exploration ended at {t} s"
        );
        assert_eq!(est.crops(), 2);
    }

    /// The same ridge seen by the geometric detector alone, which tells no sense of roll:
    /// the foot tilts 10° onto one side and is cut at the ridge, then tilts back past
    /// level onto the other. That cut would keep a sliver along the first; the foothold
    /// is the ridge's line from then on.
    #[test]
    fn a_foot_tilting_back_over_its_cut_is_on_that_line() {
        let settings = FootholdEstimatorSettings {
            detectors: RotationDetectors::Geometric,
            ..Default::default()
        };
        let mut est = FootholdEstimator::new(settings, sole()).with_flat_sole(flat_sole());
        est.touchdown(0.0, None, true);
        let ridge_y = 0.01;
        let mut line_at = None;
        let (t, _) = explore_watching(&mut est, on_ridge(ridge_y, 2e-4, 50.0), |t, est| {
            if line_at.is_none() && est.kind() == FootholdKind::Line {
                line_at = Some((t, est.crops()));
                let v = est.foothold().vertices();
                assert_eq!(v.len(), 2);
                assert!(v.iter().all(|p| (p.y - ridge_y).abs() < 0.005), "{v:?}");
            }
        });
        let (line_at, crops) = line_at.expect("the tilting foot was found on a line");
        assert_eq!(crops, 2, "on a line at the second cut");
        assert!(
            line_at < t - 0.3,
            "on a line at {line_at} s, exploration ended at {t} s"
        );
        assert_fitted_to_ridge(&est, t, ridge_y);
    }

    /// Nothing expected, flat ground: the CoP reaches every corner, nothing is cut and
    /// the foothold stays the full sole.
    #[test]
    fn an_unknown_foothold_on_flat_ground_stays_the_sole() {
        let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole());
        est.touchdown(0.0, None, true);
        let (t, _) = explore_with(&mut est, |t, cop_desired| {
            (
                cop_desired + Vector2::new(2e-4 * (t * 50.0).sin(), 0.0),
                0.0,
            )
        });
        assert_eq!(est.phase(t), ExplorationPhase::Done);
        assert_eq!(est.kind(), FootholdKind::Unknown);
        assert_eq!(*est.foothold(), sole());
        assert!(est.fitted_line().is_none());
    }

    /// As above with a flat sole given: exploration starts from the full sole and ends,
    /// nothing having rotated, as the flat sole.
    #[test]
    fn an_unknown_foothold_nothing_rotated_on_ends_as_the_flat_sole() {
        let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole())
            .with_flat_sole(flat_sole());
        est.touchdown(0.0, None, true);
        assert_eq!(*est.foothold(), sole());
        let mut explored = 0;
        let (t, _) = explore_watching(
            &mut est,
            |_, cop_desired| (*cop_desired, 0.0),
            |t, est| {
                if est.is_exploring() {
                    explored += 1;
                    assert_eq!(*est.foothold(), sole(), "at {t} s");
                }
            },
        );
        assert_eq!(est.phase(t), ExplorationPhase::Done);
        assert!(explored > 1000, "{explored} ticks exploring");
        assert_eq!(est.kind(), FootholdKind::Unknown);
        assert_eq!(est.crops(), 0);
        assert_eq!(*est.foothold(), flat_sole());
    }

    /// A post 3 cm ahead of where the plan expected it: the CoP stays on the post while
    /// exploration asks for the expected corners; at the end the foothold is the post.
    #[test]
    fn a_point_foothold_ends_where_the_cop_was() {
        let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole());
        let expected = ConvexPolygon::hull(&[
            Vector2::new(-0.01, -0.01),
            Vector2::new(0.01, -0.01),
            Vector2::new(0.01, 0.01),
            Vector2::new(-0.01, 0.01),
        ]);
        est.touchdown(0.0, Some((&expected, FootholdKind::Point)), true);
        let post = Vector2::new(0.03, 0.005);
        // the CoP cannot leave the 2 x 2 cm post
        let (t, _) = explore_with(&mut est, |_, cop_desired| {
            let cop = Vector2::new(
                cop_desired.x.clamp(post.x - 0.01, post.x + 0.01),
                cop_desired.y.clamp(post.y - 0.01, post.y + 0.01),
            );
            (cop, 0.0)
        });
        assert_eq!(est.phase(t), ExplorationPhase::Done);
        let f = est.foothold();
        assert!(
            (f.centroid() - Vector2::new(0.02, 0.0)).norm() < 0.005,
            "foothold centred at {}",
            f.centroid()
        );
        assert!(f
            .vertices()
            .iter()
            .all(|v| (v - post).amax() <= 0.01 + 1e-9));
    }

    /// A post 3 mm ahead of where it was expected. The first CoPs on it, lightly loaded
    /// just after touchdown, scatter 2 cm with the sensor's noise and stay out; the
    /// loaded ones, which reach 2 mm past the expected post's front, move it there.
    #[test]
    fn a_point_foothold_is_the_expected_post_moved_onto_the_firm_cops() {
        let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole());
        let square = |cx: f64, half: f64| crate::foothold::test_square(cx, 0.0, half);
        est.touchdown(0.0, Some((&square(0.0, 0.01), FootholdKind::Point)), true);
        let (dt, mut t) = (1e-3, 0.0);
        let mut cop_desired: Vector2<f64> = Vector2::zeros();
        let mut k = 0u32;
        while t < 12.0 && est.phase(t) != ExplorationPhase::Done {
            t += dt;
            k += 1;
            // 60 N for the first 0.25 s; then 800 N and the CoP 2 mm ahead of where
            // asked, within the real post (at x = 3 mm) less 1 mm
            let light = t < 0.25;
            let cop = if light {
                let a = f64::from(k) * 2.4;
                Vector2::new(0.02 * a.cos(), 0.02 * a.sin())
            } else {
                Vector2::new(
                    (cop_desired.x + 0.002).clamp(-0.006, 0.012),
                    cop_desired.y.clamp(-0.009, 0.009),
                )
            };
            let m = FootMeasurement {
                cop_sole: cop,
                fz: if light { 60.0 } else { 800.0 },
                omega_world: Vector3::zeros(),
                sole_orientation: UnitQuaternion::identity(),
                ground_normal_world: Vector3::z(),
            };
            if let Some(c) = est.update(t, dt, &m, &cop_desired).cop_desired {
                cop_desired = c;
            }
        }
        assert_eq!(est.phase(t), ExplorationPhase::Done);
        let f = est.foothold();
        let moved = square(0.002, 0.01);
        assert_eq!(f.len(), 4, "{f:?}");
        for v in f.vertices() {
            let nearest = moved
                .vertices()
                .iter()
                .map(|m| (m - v).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-9, "{f:?}");
        }
    }

    #[test]
    fn touchdown_without_expectation_starts_from_the_full_sole() {
        let mut est = FootholdEstimator::new(FootholdEstimatorSettings::default(), sole());
        est.touchdown(0.0, None, false);
        assert_eq!(*est.foothold(), sole());
        assert_eq!(est.phase(0.1), ExplorationPhase::None);
    }
}
