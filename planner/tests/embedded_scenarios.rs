//! Plans on every embedded scenario reach the goal, never step over a gap,
//! and each step's expected foothold matches the support computed
//! independently from the terrain geometry: lines by clipping the blocks'
//! top edges (found from their vertices) with the sole rectangle, areas and
//! points by dense point-in-box sampling of the sole.

use nalgebra::Point3;
use planner::{plan, request_for_scenario, PlanStatus, PlannedStep, PlannerParameters, Side};
use scenario::polygon::{self, Point2};
use scenario::{FootholdKind, SolePose2, TerrainGeometry};

/// Atlas' load-carrying sole rectangle (DESIGN §3), written out here on purpose.
const SOLE_X: (f64, f64) = (-0.0905, 0.1365);
const SOLE_Y: (f64, f64) = (-0.0669435, 0.0669435);
/// The whole foot outline including the toe box, for clearance.
const TOE_X: (f64, f64) = (0.0725, 0.1725);
const TOE_Y: (f64, f64) = (-0.04, 0.04);

/// Default parameters with a generous time budget: these tests check what
/// is planned, not how fast (that is the benchmark's job), and the machine
/// may be busy.
fn test_params() -> PlannerParameters {
    PlannerParameters {
        time_budget: 20.0,
        ..Default::default()
    }
}

fn to_world(pose: &SolePose2, p: Point2) -> Point2 {
    let (s, c) = pose.yaw.sin_cos();
    [pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]]
}

fn to_sole(pose: &SolePose2, p: Point2) -> Point2 {
    let (s, c) = pose.yaw.sin_cos();
    let (dx, dy) = (p[0] - pose.x, p[1] - pose.y);
    [c * dx + s * dy, -s * dx + c * dy]
}

fn inside_any(t: &TerrainGeometry, p: [f64; 3]) -> bool {
    let p = Point3::new(p[0], p[1], p[2]);
    t.boxes.iter().any(|b| b.contains(&p, 1e-9))
}

/// Sole-frame sample points (1 mm grid) under which terrain lies within
/// [z - tol, z] (point-in-box at several heights).
fn sampled_support(t: &TerrainGeometry, pose: &SolePose2, z: f64, tol: f64) -> Vec<Point2> {
    let h = 0.001;
    let mut pts = Vec::new();
    let mut x = SOLE_X.0 + 0.5 * h;
    while x < SOLE_X.1 {
        let mut y = SOLE_Y.0 + 0.5 * h;
        while y < SOLE_Y.1 {
            let w = to_world(pose, [x, y]);
            if (0..=8).any(|k| inside_any(t, [w[0], w[1], z - tol + tol * k as f64 / 8.0])) {
                pts.push([x, y]);
            }
            y += h;
        }
        x += h;
    }
    pts
}

/// Nothing of the terrain is above the sole plane under the foot (5 mm grid, 1 mm above).
fn penetrates(t: &TerrainGeometry, pose: &SolePose2, z: f64) -> bool {
    let h = 0.005;
    for (xr, yr) in [(SOLE_X, SOLE_Y), (TOE_X, TOE_Y)] {
        let mut x = xr.0;
        while x <= xr.1 {
            let mut y = yr.0;
            while y <= yr.1 {
                let w = to_world(pose, [x, y]);
                if inside_any(t, [w[0], w[1], z + 0.001]) {
                    return true;
                }
                y += h;
            }
            x += h;
        }
    }
    false
}

/// Liang-Barsky clip of a segment by an axis-aligned rectangle.
fn clip_segment(a: Point2, b: Point2) -> Option<(Point2, Point2)> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d[0], a[0] - SOLE_X.0),
        (d[0], SOLE_X.1 - a[0]),
        (-d[1], a[1] - SOLE_Y.0),
        (d[1], SOLE_Y.1 - a[1]),
    ] {
        if p.abs() < 1e-15 {
            if q < 0.0 {
                return None;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    (t0 < t1).then(|| {
        (
            [a[0] + t0 * d[0], a[1] + t0 * d[1]],
            [a[0] + t1 * d[0], a[1] + t1 * d[1]],
        )
    })
}

/// The true line contact: the top edges at height z of all boxes, clipped to
/// the sole rectangle, merged along their common direction.
fn true_line(t: &TerrainGeometry, pose: &SolePose2, z: f64, tol: f64) -> Option<(Point2, Point2)> {
    let mut pieces = Vec::new();
    for b in &t.boxes {
        let mut v: Vec<[f64; 3]> = b.vertices.iter().map(|p| [p.x, p.y, p.z]).collect();
        v.sort_by(|a, b| b[2].total_cmp(&a[2]));
        // A top edge (two highest vertices level, the rest well below) at
        // the sole's height. An edge lower by more than a millimetre (another stone under
        // the heel, 1.5 mm down) carries nothing under a rigid sole; within the height
        // tolerance it is only a sliver, which the planner drops.
        let level = (v[0][2] - v[1][2]).abs() < 1e-9 && v[0][2] - v[2][2] > 1e-3;
        if !level || v[0][2] > z + 1e-9 || v[0][2] < z - tol.min(1e-3) {
            continue;
        }
        if let Some(s) = clip_segment(
            to_sole(pose, [v[0][0], v[0][1]]),
            to_sole(pose, [v[1][0], v[1][1]]),
        ) {
            pieces.push(s);
        }
    }
    let (a0, b0) = *pieces.first()?;
    let dir = [b0[0] - a0[0], b0[1] - a0[1]];
    let n = dir[0].hypot(dir[1]);
    let u = [dir[0] / n, dir[1] / n];
    let proj = |p: Point2| (p[0] - a0[0]) * u[0] + (p[1] - a0[1]) * u[1];
    let pts: Vec<Point2> = pieces.iter().flat_map(|(a, b)| [*a, *b]).collect();
    let lo = pts
        .iter()
        .copied()
        .min_by(|a, b| proj(*a).total_cmp(&proj(*b)))?;
    let hi = pts
        .iter()
        .copied()
        .max_by(|a, b| proj(*a).total_cmp(&proj(*b)))?;
    Some((lo, hi))
}

fn check_step_against_truth(
    name: &str,
    i: usize,
    step: &PlannedStep,
    t: &TerrainGeometry,
    tol: f64,
) {
    let pose = SolePose2::new(step.pose.x, step.pose.y, step.pose.yaw);
    let z = step.pose.z;
    assert!(
        !penetrates(t, &pose, z),
        "{name} step {i}: terrain above the sole"
    );
    let samples = sampled_support(t, &pose, z, tol);
    assert!(
        !samples.is_empty(),
        "{name} step {i}: nothing under the sole (a gap)"
    );
    let f = &step.foothold;
    match f.kind {
        FootholdKind::Line => {
            assert_eq!(
                f.vertices_sole.len(),
                2,
                "{name} step {i}: a line has two end points"
            );
            let (p, q) = true_line(t, &pose, z, tol)
                .unwrap_or_else(|| panic!("{name} step {i}: no edge under a line foothold"));
            let (a, b) = (f.vertices_sole[0], f.vertices_sole[1]);
            let d = |u: Point2, v: Point2| (u[0] - v[0]).hypot(u[1] - v[1]);
            let err = d(a, p).max(d(b, q)).min(d(a, q).max(d(b, p)));
            assert!(
                err < 0.005,
                "{name} step {i}: line {a:?}-{b:?} vs true edge {p:?}-{q:?} ({err} m)"
            );
            // the ankle (the sole origin) is over the true edge
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            let from_ankle = (p[0] * dy - p[1] * dx).abs() / dx.hypot(dy);
            assert!(
                from_ankle <= 0.01 + 1e-9,
                "{name} step {i}: the edge passes {from_ankle} m from the ankle"
            );
            // and the edge ends at most max_line_end_gap short of the point beside the
            // ankle (a negative gap: it reaches that far past it on both sides), to
            // within the 5 mm the edge itself is allowed
            let len = dx.hypot(dy);
            let along = -(p[0] * dx + p[1] * dy) / len;
            let short = -along.min(len - along);
            assert!(
                short <= PlannerParameters::default().max_line_end_gap + 0.005,
                "{name} step {i}: the edge ends {short} m short of the ankle"
            );
        }
        FootholdKind::Full | FootholdKind::Partial | FootholdKind::Point => {
            let area = polygon::area(&f.vertices_sole);
            let sampled = samples.len() as f64 * 1e-6;
            let sampled_hull = polygon::area(&polygon::convex_hull(&samples));
            // The foothold is the hull of the supported pieces: at least the
            // sampled union, at most the sampled hull grown by the grid.
            assert!(
                (area - sampled).abs() < 1e-4
                    || (area >= sampled_hull - 1e-4 && area <= sampled_hull + 5e-4),
                "{name} step {i}: {:?} area {area} vs sampled {sampled} (hull {sampled_hull})",
                f.kind
            );
            // Centred like the sampled hull, or like the sampled union: a few samples of
            // a steep face's sliver (which carries no load, and the planner drops) move
            // the hull's centroid but hardly the union's.
            let c = polygon::centroid(&f.vertices_sole);
            let cs = polygon::centroid(&polygon::convex_hull(&samples));
            let n = samples.len() as f64;
            let cu = samples
                .iter()
                .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
            let off = |q: Point2| (c[0] - q[0]).hypot(c[1] - q[1]);
            assert!(
                off(cs) < 0.005 || off(cu) < 0.005,
                "{name} step {i}: {:?} centroid {c:?} vs {cs:?} (hull), {cu:?} (union)",
                f.kind
            );
            // The ankle stands on the sampled support, not beyond a rim (within the 1 mm
            // grid).
            if f.kind == FootholdKind::Partial {
                let hull = polygon::convex_hull(&samples);
                assert!(
                    polygon::contains(&hull, [0.0, 0.0], 0.0015),
                    "{name} step {i}: the ankle is beyond the partial foothold's rim"
                );
            }
        }
        FootholdKind::Unknown => {}
        FootholdKind::Empty => panic!("{name} step {i}: empty foothold in a plan"),
    }
}

#[test]
fn plans_on_every_embedded_scenario_reach_the_goal_on_true_footholds() {
    let params = test_params();
    for name in scenario::names() {
        let s = scenario::embedded(name).unwrap();
        let t = s.geometry();
        let req = request_for_scenario(&s, 1).expect("embedded scenarios have a goal");
        let p = plan(&req, &t, &params);
        assert_eq!(p.status, PlanStatus::Ok, "{name}: {}", p.reason);
        assert!(p.steps.len() >= 2, "{name}");
        // The last two steps put both feet on the goal poses.
        let g = s.goal.unwrap();
        let goal = planner::footstep_search::goal_feet(g.x, g.y, g.yaw, &params);
        for side in [Side::Left, Side::Right] {
            let last = p.steps.iter().rev().find(|st| st.side == side).unwrap();
            assert!(
                last.pose.distance_xy(&goal[side.index()]) < 0.01,
                "{name}: {side:?} ends at {:?}",
                last.pose
            );
        }
        for (i, st) in p.steps.iter().enumerate() {
            assert!(st.feasible);
            check_step_against_truth(name, i, st, &t, params.support.height_tolerance);
            assert!(
                st.swing_time >= params.fast_swing_time - 1e-9
                    && st.swing_time <= params.swing_time + 1e-9
            );
        }
        let kinds: Vec<&str> = p.steps.iter().map(|s| s.foothold.kind.name()).collect();
        println!(
            "{name}: {} steps in {:.1} ms, {} expansions: {kinds:?}",
            p.steps.len(),
            p.planning_time * 1e3,
            p.expansions
        );
    }
}

fn kinds_of(name: &str) -> (Vec<FootholdKind>, Vec<PlannedStep>) {
    let s = scenario::embedded(name).unwrap();
    let p = plan(
        &request_for_scenario(&s, 1).unwrap(),
        &s.geometry(),
        &test_params(),
    );
    assert_eq!(p.status, PlanStatus::Ok, "{name}: {}", p.reason);
    (p.steps.iter().map(|s| s.foothold.kind).collect(), p.steps)
}

#[test]
fn lines_are_walked_on_the_edges_along_the_sole() {
    let (kinds, steps) = kinds_of("lines");
    let s = scenario::embedded("lines").unwrap();
    let first = s.object("left-0").unwrap().center[0] - 0.2;
    let last = s.object("left-4").unwrap().center[0] + 0.2;
    // Every step whose sole lies over the rows lands on an edge.
    let over_rows: Vec<&PlannedStep> = steps
        .iter()
        .filter(|s| s.pose.x - 0.0905 > first && s.pose.x + 0.1365 < last)
        .collect();
    assert!(over_rows.len() >= 4, "{kinds:?}");
    let lines: Vec<&PlannedStep> = steps
        .iter()
        .filter(|s| s.foothold.kind == FootholdKind::Line)
        .collect();
    for s in &over_rows {
        assert_eq!(s.foothold.kind, FootholdKind::Line, "{kinds:?}");
    }
    for s in &over_rows {
        // The edge runs along the sole's x axis near its centre line.
        let [a, b] = [s.foothold.vertices_sole[0], s.foothold.vertices_sole[1]];
        assert!((b[0] - a[0]).abs() > 0.15, "{a:?} {b:?}");
        assert!(a[1].abs() < 0.03 && b[1].abs() < 0.03, "{a:?} {b:?}");
        assert!(s.explore);
        assert!(
            s.foothold.confidence > 0.9,
            "an edge's length does not depend on the tolerance"
        );
    }
    // Swing is faster when the stance foot is on a line.
    for w in steps.windows(2) {
        if w[0].foothold.kind == FootholdKind::Line {
            assert!(w[1].swing_time < 0.6 - 1e-6, "{w:?}");
        }
    }
    // Both feet use the lines: no foot ever lands off the rows in the pit section.
    assert!(
        lines.iter().any(|s| s.side == Side::Left) && lines.iter().any(|s| s.side == Side::Right)
    );
}

#[test]
fn point_scenario_alternates_posts_and_full_footholds() {
    let (kinds, steps) = kinds_of("point");
    let points = kinds.iter().filter(|k| **k == FootholdKind::Point).count();
    assert!(points >= 2, "{kinds:?}");
    for w in steps.windows(2) {
        assert!(
            !(w[0].foothold.kind == FootholdKind::Point
                && w[1].foothold.kind == FootholdKind::Point),
            "two points in a row cannot regain balance: {kinds:?}"
        );
    }
}

#[test]
fn random_lines_land_on_lines() {
    let (kinds, _) = kinds_of("random-lines");
    assert!(
        kinds.iter().filter(|k| **k == FootholdKind::Line).count() >= 6,
        "{kinds:?}"
    );
}

/// Seed 6's stones 2 turn 0.72 rad against each other: the search finds no plan within
/// `max_step_width` and finds one with the wider steps of `wide_step_width`, which says
/// so, and whose steps stand on the true footholds.
#[test]
fn a_goal_out_of_reach_of_usual_widths_is_planned_with_wider_steps() {
    let name = "random-lines:6";
    let s = scenario::embedded::load(name).unwrap();
    let t = s.geometry();
    let req = request_for_scenario(&s, 1).unwrap();
    let params = PlannerParameters {
        time_budget: 60.0,
        ..Default::default()
    };
    let p = plan(&req, &t, &params);
    assert_eq!(p.status, PlanStatus::Ok, "{}", p.reason);
    assert!(p.reason.contains("wide_step_width"), "{}", p.reason);
    let mut feet = p.start_feet;
    let mut widest: f64 = 0.0;
    for (i, st) in p.steps.iter().enumerate() {
        let stance = feet[st.side.other().index()];
        let (sy, cy) = stance.yaw.sin_cos();
        let (dx, dy) = (st.pose.x - stance.x, st.pose.y - stance.y);
        widest = widest.max((-sy * dx + cy * dy).abs());
        check_step_against_truth(name, i, st, &t, params.support.height_tolerance);
        feet[st.side.index()] = st.pose;
    }
    assert!(
        widest > params.max_step_width && widest <= params.wide_step_width + 1e-6,
        "widest step {widest:.3} m"
    );
    let narrow = PlannerParameters {
        wide_step_width: 0.0,
        ..params
    };
    let p = plan(&req, &t, &narrow);
    assert_ne!(p.status, PlanStatus::Ok, "{} steps", p.steps.len());
}

/// The angle between a sole's x axis and the true edge under it [rad], in [0, π/2].
/// The true edge under a line step's sole (clipped from the blocks' edges), sole frame.
fn true_edge(t: &TerrainGeometry, step: &PlannedStep, tol: f64) -> (Point2, Point2) {
    let pose = SolePose2::new(step.pose.x, step.pose.y, step.pose.yaw);
    true_line(t, &pose, step.pose.z, tol).expect("an edge under a line foothold")
}

fn across_edge(t: &TerrainGeometry, step: &PlannedStep, tol: f64) -> f64 {
    let (p, q) = true_edge(t, step, tol);
    let a = (q[1] - p[1]).atan2(q[0] - p[0]).abs();
    a.min(std::f64::consts::PI - a)
}

fn true_line_length(t: &TerrainGeometry, step: &PlannedStep, tol: f64) -> f64 {
    let (p, q) = true_edge(t, step, tol);
    (q[0] - p[0]).hypot(q[1] - p[1])
}

/// `cost_short_line` (off by default, the planner's `--short-line-cost`) steers a plan
/// over `random-lines` onto longer lines, measured on the true edges under the soles.
#[test]
fn a_cost_on_short_lines_plans_longer_lines() {
    let s = scenario::embedded::random_lines(14)
        .unwrap()
        .build()
        .unwrap();
    let t = s.geometry();
    let short_lines = |cost: f64| {
        let params = PlannerParameters {
            cost_short_line: cost,
            ..test_params()
        };
        let p = plan(&request_for_scenario(&s, 1).unwrap(), &t, &params);
        assert_eq!(p.status, PlanStatus::Ok, "cost {cost}: {}", p.reason);
        let tol = params.support.height_tolerance;
        let mut short = 0;
        for (i, st) in p.steps.iter().enumerate() {
            check_step_against_truth("random-lines", i, st, &t, tol);
            if st.foothold.kind == FootholdKind::Line && true_line_length(&t, st, tol) < 0.12 {
                short += 1;
            }
        }
        short
    };
    let (without, with) = (short_lines(0.0), short_lines(1.0));
    println!("lines under 12 cm: {without} without the cost, {with} with it");
    assert!(
        with < without,
        "{with} short lines with the cost, {without} without"
    );
}

/// A swing off a line is as short as one onto a line (`max_line_swing_length`), also
/// when it lands on full ground: off the last stones of seed 13 a 0.69 m swing onto the
/// end platform left the other leg stretched behind, and its swing landed 11 cm short.
#[test]
fn swings_off_a_line_are_no_longer_than_onto_one() {
    let params = test_params();
    for seed in [10, 13] {
        let s = scenario::embedded::random_lines(seed)
            .unwrap()
            .build()
            .unwrap();
        let p = plan(
            &request_for_scenario(&s, 1).unwrap(),
            &s.geometry(),
            &params,
        );
        assert_eq!(p.status, PlanStatus::Ok, "seed {seed}: {}", p.reason);
        // The last placement of each foot: [left, right], with whether it is a line.
        let mut last: Vec<(f64, f64, bool)> =
            p.start_feet.iter().map(|f| (f.x, f.y, false)).collect();
        let mut off_lines = 0;
        for (i, st) in p.steps.iter().enumerate() {
            let (x, y, on_line) = last[st.side.index()];
            let swing = (st.pose.x - x).hypot(st.pose.y - y);
            if on_line {
                off_lines += 1;
                assert!(
                    swing <= params.max_line_swing_length + 1e-6,
                    "seed {seed} step {i}: a {swing:.2} m swing off a line"
                );
            }
            last[st.side.index()] = (st.pose.x, st.pose.y, st.foothold.kind == FootholdKind::Line);
        }
        assert!(off_lines >= 10, "seed {seed}: {off_lines} swings off lines");
    }
}

#[test]
fn soles_on_randomly_yawed_stones_run_along_the_edges() {
    // Before the turn along the line (ten stones, seeds 1 to 8) the soles crossed their
    // edges by 0.21 rad at the median, 5 of 126 within 0.02 rad: a stance foot then
    // carries the CoP beside the ankle, whose roll saturates. The rest stay across where
    // turning them would put a step out of reach.
    let params = test_params();
    let mut across = Vec::new();
    let mut planned = 0;
    for seed in 1..=8 {
        let s = scenario::embedded::random_lines(seed)
            .unwrap()
            .build()
            .unwrap();
        let t = s.geometry();
        let p = plan(&request_for_scenario(&s, 1).unwrap(), &t, &params);
        if p.status != PlanStatus::Ok {
            // Seed 6's stones leave no path whose lines all reach the ankles.
            println!("seed {seed}: no plan ({:?})", p.status);
            continue;
        }
        planned += 1;
        for (i, st) in p.steps.iter().enumerate() {
            check_step_against_truth("random-lines", i, st, &t, params.support.height_tolerance);
            if st.foothold.kind == FootholdKind::Line {
                across.push(across_edge(&t, st, params.support.height_tolerance));
            }
        }
    }
    assert!(planned >= 6, "{planned} of 8 seeds planned");
    across.sort_by(f64::total_cmp);
    let median = across[across.len() / 2];
    let along = across.iter().filter(|a| **a < 0.02).count();
    println!(
        "{} line steps: median {median:.3} rad across the edge, {along} within 0.02 rad, worst {:.2}",
        across.len(),
        across[across.len() - 1]
    );
    assert!(median < 0.02, "median {median} rad across the edge");
    assert!(
        along * 2 >= across.len(),
        "{along} of {} along their edge",
        across.len()
    );
}

#[test]
fn unknown_prior_expects_the_full_sole_and_explores() {
    let (kinds, steps) = kinds_of("lines-unknown");
    assert!(kinds.iter().all(|k| *k == FootholdKind::Unknown));
    for s in &steps {
        assert!(s.explore);
        assert!((polygon::area(&s.foothold.vertices_sole) - 0.227 * 0.133887).abs() < 1e-6);
    }
}

#[test]
fn map_error_shifts_the_expected_line_by_two_centimetres() {
    // Plan on the published map (left row 2 cm off), compare with the truth.
    let s = scenario::embedded("lines-map-error").unwrap();
    let map = TerrainGeometry::new(&s.published_terrain());
    let truth = s.geometry();
    let p = plan(&request_for_scenario(&s, 1).unwrap(), &map, &test_params());
    assert_eq!(p.status, PlanStatus::Ok, "{}", p.reason);
    let left_lines: Vec<&PlannedStep> = p
        .steps
        .iter()
        .filter(|st| st.side == Side::Left && st.foothold.kind == FootholdKind::Line)
        .collect();
    assert!(left_lines.len() >= 2, "left steps on the shifted row");
    for st in left_lines {
        let pose = SolePose2::new(st.pose.x, st.pose.y, st.pose.yaw);
        let (p, q) = true_line(&truth, &pose, st.pose.z, 0.002)
            .expect("the true edge is still under the sole");
        let planned = 0.5 * (st.foothold.vertices_sole[0][1] + st.foothold.vertices_sole[1][1]);
        let true_y = 0.5 * (p[1] + q[1]);
        assert!(
            ((planned - true_y) - 0.02).abs() < 0.003,
            "planned line at y {planned}, true {true_y}"
        );
    }
}

#[test]
fn turning_sideways_and_backward_goals_are_reached_on_flat() {
    let s = scenario::embedded("flat").unwrap();
    let t = s.geometry();
    let params = test_params();
    for goal in [
        [1.0, 1.0, std::f64::consts::FRAC_PI_2],
        [0.0, -0.8, 0.0],
        [-0.6, 0.0, 0.0],
        [0.0, 0.0, 3.0],
    ] {
        let mut req = request_for_scenario(&s, 1).unwrap();
        req.task = planner::Task::Goal {
            x: goal[0],
            y: goal[1],
            yaw: goal[2],
        };
        let p = plan(&req, &t, &params);
        assert_eq!(p.status, PlanStatus::Ok, "{goal:?}: {}", p.reason);
        println!(
            "goal {goal:?}: {} steps in {:.1} ms",
            p.steps.len(),
            p.planning_time * 1e3
        );
        let feet = planner::footstep_search::goal_feet(goal[0], goal[1], goal[2], &params);
        for side in [Side::Left, Side::Right] {
            let last = p.steps.iter().rev().find(|st| st.side == side).unwrap();
            assert!(
                last.pose.distance_xy(&feet[side.index()]) < 0.01,
                "{goal:?}"
            );
        }
        // Every step respects the reach limits relative to the other foot.
        let mut current = p.start_feet;
        for st in &p.steps {
            let stance = current[st.side.other().index()];
            planner::step_reach::check_reach(&stance, st.side, &st.pose, &params).unwrap();
            current[st.side.index()] = st.pose;
        }
    }
}

#[test]
fn swing_height_clears_the_terrain_between_footholds() {
    let s = scenario::embedded("lines").unwrap();
    let t = s.geometry();
    let params = test_params();
    let p = plan(&request_for_scenario(&s, 1).unwrap(), &t, &params);
    let mut current = p.start_feet;
    for st in &p.steps {
        let from = current[st.side.index()];
        let top = from.z.max(st.pose.z);
        assert!(st.swing_height >= params.swing_height - 1e-12);
        // Sampled independently along the straight path, every 1 cm.
        let n = (from.distance_xy(&st.pose) / 0.01).ceil() as usize + 1;
        for k in 0..=n {
            let u = k as f64 / n as f64;
            let (x, y) = (
                from.x + u * (st.pose.x - from.x),
                from.y + u * (st.pose.y - from.y),
            );
            if let Some((z, _)) = t.height_at(x, y) {
                assert!(
                    top + st.swing_height >= z + params.swing_height - 0.01,
                    "swing at ({x}, {y}) clears {z}"
                );
            }
        }
        current[st.side.index()] = st.pose;
    }
}

#[test]
fn partial_blocks_give_partial_footholds() {
    let (kinds, steps) = kinds_of("partial");
    let partial: Vec<&PlannedStep> = steps
        .iter()
        .filter(|s| s.foothold.kind == FootholdKind::Partial)
        .collect();
    assert!(partial.len() >= 4, "{kinds:?}");
    for s in partial {
        assert!(s.explore);
        let a = polygon::area(&s.foothold.vertices_sole);
        assert!(a > 0.004 && a < 0.98 * 0.227 * 0.133887, "{a}");
    }
}
