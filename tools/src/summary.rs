//! The run summary, computed from a session's log: steps, falls, foothold
//! explorations (how long, how many crops) and how far each detected
//! foothold is from the sim's true contact polygon at the end of exploration.

use std::path::Path;

use anyhow::Result;
use lcmtypes::foothold::{controller_status_t, foot_status_t, foothold_t, sim_truth_t};
use serde::Serialize;

use crate::geometry::{convex_hull, polygon_area};
use crate::plot::{read_series, LogSeries};

/// One foothold exploration, from its start to EXPLORE_DONE.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Exploration {
    pub foot: &'static str,
    pub step_index: i32,
    /// Reached EXPLORE_DONE; false when the exploration was cut short
    /// (the foot left contact, the robot fell, the log ended).
    pub finished: bool,
    /// Sim time at the start [s since the first CONTROLLER_STATUS].
    pub start_s: f64,
    /// The controller's own exploration time at the end [s].
    pub duration_s: f64,
    pub crops: i32,
    /// The detected foothold's kind at the end ("line", "point", "partial", ...).
    pub kind: &'static str,
    pub detected_area_cm2: f64,
    /// Area of the true contact polygon (0 for a line or a point) [cm^2].
    pub true_area_cm2: f64,
    /// Farthest true contact point outside the detected foothold [m]: support
    /// the controller does not use (0 when the truth is inside).
    pub true_outside_max_m: f64,
    /// Farthest detected vertex from the true contact polygon [m]: support
    /// the controller believes in but does not have.
    pub detected_excess_max_m: f64,
    /// For a detected line: how far the true contact segment's midpoint is from it [m],
    /// and the angle between the two [deg]; NaN otherwise.
    pub line_offset_m: f64,
    pub line_angle_deg: f64,
}

#[derive(Clone, Debug, Serialize, Default)]
pub struct RunSummary {
    pub scenario: String,
    pub goal: Option<[f64; 3]>,
    pub sim_time_s: f64,
    pub controller_samples: usize,
    pub plan_id: i64,
    pub steps_planned: i32,
    pub steps_taken: i32,
    pub falls: usize,
    pub fall_times_s: Vec<f64>,
    /// Mid-feet position at the end (truth) [m].
    pub final_mid_feet: Option<[f64; 2]>,
    pub distance_to_goal_m: Option<f64>,
    pub explorations: Vec<Exploration>,
    pub qp_failures: i64,
    pub safe_mode_entries: i64,
    pub plans_accepted: i64,
    pub plans_rejected: i64,
    pub last_plan_rejection: String,
    pub lunged: bool,
    /// RMS of the measured minus the desired CoP of a foot being explored (sole frame)
    /// [m]; NaN when nothing was explored. The paper reports about 2 cm.
    pub exploration_cop_error_rms_m: f64,
    /// Largest distance of the desired CMP from the measured CoP while the controller
    /// was active [m]: beyond the support it is lunging.
    pub cmp_cop_max_m: f64,
}

/// Distance from `p` to the segment a-b.
fn segment_distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
}

/// Distance from `p` to a convex polygon (0 inside); a polygon of 1 or 2
/// vertices is a point or a segment.
pub fn distance_to_convex(p: (f64, f64), poly: &[(f64, f64)]) -> f64 {
    match poly.len() {
        0 => f64::INFINITY,
        1 => (p.0 - poly[0].0).hypot(p.1 - poly[0].1),
        2 => segment_distance(p, poly[0], poly[1]),
        n => {
            let ccw = polygon_area(poly) > 0.0;
            let inside = (0..n).all(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                let c = (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0);
                if ccw {
                    c >= -1e-12
                } else {
                    c <= 1e-12
                }
            });
            if inside {
                0.0
            } else {
                (0..n)
                    .map(|i| segment_distance(p, poly[i], poly[(i + 1) % n]))
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }
}

fn polygon(v: &[[f64; 2]]) -> Vec<(f64, f64)> {
    v.iter().map(|p| (p[0], p[1])).collect()
}

/// Compare a detected foothold with the true contact polygon (both sole frame).
fn compare(detected: &[[f64; 2]], truth: &[[f64; 2]]) -> (f64, f64, f64, f64) {
    let d = convex_hull(polygon(detected));
    let t = convex_hull(polygon(truth));
    let area = |p: &[(f64, f64)]| {
        if p.len() >= 3 {
            polygon_area(p).abs() * 1e4
        } else {
            0.0
        }
    };
    let outside = t
        .iter()
        .map(|&p| distance_to_convex(p, &d))
        .fold(0.0, f64::max);
    let excess = d
        .iter()
        .map(|&p| distance_to_convex(p, &t))
        .fold(0.0, f64::max);
    (area(&d), area(&t), outside, excess)
}

/// Centroid and unit principal direction of a point set (None for fewer than two
/// distinct points).
fn principal_line(p: &[(f64, f64)]) -> Option<((f64, f64), (f64, f64))> {
    let n = p.len() as f64;
    if p.len() < 2 {
        return None;
    }
    let (cx, cy) = p
        .iter()
        .fold((0.0, 0.0), |a, q| (a.0 + q.0 / n, a.1 + q.1 / n));
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for q in p {
        let (dx, dy) = (q.0 - cx, q.1 - cy);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    if sxx + syy < 1e-12 {
        return None;
    }
    let a = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    Some(((cx, cy), (a.cos(), a.sin())))
}

/// Offset [m] and angle [deg] of a detected line foothold against the true contact
/// segment (both sole frame).
fn line_error(detected: &[[f64; 2]], truth: &[[f64; 2]]) -> Option<(f64, f64)> {
    let (dc, dd) = principal_line(&polygon(detected))?;
    let (tc, td) = principal_line(&polygon(truth))?;
    let offset = ((tc.0 - dc.0) * -dd.1 + (tc.1 - dc.1) * dd.0).abs();
    let cos = (dd.0 * td.0 + dd.1 * td.1).abs().min(1.0);
    Some((offset, cos.acos().to_degrees()))
}

fn nearest_truth(truth: &[sim_truth_t], utime: i64) -> Option<&sim_truth_t> {
    let i = truth.partition_point(|m| m.utime < utime);
    [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter_map(|k| truth.get(k))
        .min_by_key(|m| (m.utime - utime).abs())
}

/// Below this normal force a foot's true contact is not its support [N].
const LOADED: f64 = 150.0;

/// The first instants of a landing are not the foothold [µs]: the foot, still pitched,
/// touched with its toe box (3.6 cm past the main sole's front edge) for up to 0.03 s at
/// the end platform's rim, making the true contact bigger than the sole (318 cm² against
/// the sole's 304). The detectors wait as long (DESIGN §4: detection starts 0.05 s after
/// touchdown).
const LANDING_SETTLE_US: i64 = 50_000;

/// The true contact of foot `side` over `from..=to` (sole frame): the hull of every
/// contact vertex while the foot carried at least `LOADED`, since Bullet's manifold may
/// hold 3 of a post's 4 corners at a time, from `LANDING_SETTLE_US` after it was first
/// loaded (all of them when none is that late); the contact nearest `to` when it never
/// was.
fn true_contact(truth: &[sim_truth_t], side: usize, from: i64, to: i64) -> Vec<[f64; 2]> {
    // the series is in time order, as `nearest_truth` has it
    let window = &truth[truth.partition_point(|m| m.utime < from)..];
    let loaded: Vec<&sim_truth_t> = window[..window.partition_point(|m| m.utime <= to)]
        .iter()
        .filter(|m| m.feet[side].normal_force >= LOADED)
        .collect();
    let Some(first) = loaded.first() else {
        return nearest_truth(truth, to)
            .map(|t| t.feet[side].vertices.clone())
            .unwrap_or_default();
    };
    let settled = first.utime + LANDING_SETTLE_US;
    let late = loaded.partition_point(|m| m.utime < settled);
    let samples = if late < loaded.len() {
        &loaded[late..]
    } else {
        &loaded[..]
    };
    let points = samples
        .iter()
        .flat_map(|m| m.feet[side].vertices.iter().map(|v| (v[0], v[1])));
    convex_hull(points.collect())
        .into_iter()
        .map(|(x, y)| [x, y])
        .collect()
}

/// Steps whose swing finished: step k counts once a sample in swing on k is
/// followed by one on another step index (the controller sets -1 when the
/// plan is done). A step the robot falls out of does not count.
pub fn steps_completed<'a>(status: impl Iterator<Item = &'a controller_status_t>) -> i32 {
    let mut swinging: Option<i32> = None;
    let mut done = 0;
    for m in status {
        if let Some(k) = swinging {
            if m.step_index != k {
                done += 1;
                swinging = None;
            }
        }
        if m.state == controller_status_t::STATE_SWING && m.step_index >= 0 {
            swinging = Some(m.step_index);
        }
    }
    done
}

/// Summarise already-read series.
pub fn summarize(s: &LogSeries, scenario: &str, goal: Option<[f64; 3]>) -> RunSummary {
    let mut out = RunSummary {
        scenario: scenario.into(),
        goal,
        controller_samples: s.status.len(),
        ..Default::default()
    };
    let t0 = s
        .status
        .first()
        .map(|m| m.utime)
        .or(s.truth.first().map(|m| m.utime))
        .unwrap_or(0);
    let secs = |u: i64| (u - t0) as f64 * 1e-6;
    if let Some(last) = s.status.last() {
        out.plan_id = last.plan_id;
        // The controller may clear num_steps once the plan is done: take
        // the most seen while this plan was the controller's.
        let of_plan = || s.status.iter().filter(|m| m.plan_id == last.plan_id);
        out.steps_planned = of_plan().map(|m| m.num_steps).max().unwrap_or(0).max(0);
        out.steps_taken = steps_completed(of_plan()).clamp(0, out.steps_planned);
        out.qp_failures = last.qp_failures;
        out.safe_mode_entries = last.safe_mode_entries;
        out.plans_accepted = last.plans_accepted;
        out.plans_rejected = last.plans_rejected;
        out.last_plan_rejection = last.last_plan_rejection.clone();
        out.lunged = s.status.iter().any(|m| m.lunging);
    }
    let end = s
        .status
        .last()
        .map(|m| m.utime)
        .into_iter()
        .chain(s.truth.last().map(|m| m.utime))
        .max()
        .unwrap_or(t0);
    out.sim_time_s = secs(end);

    let mut was_fallen = false;
    for m in &s.truth {
        if m.fallen && !was_fallen {
            out.falls += 1;
            out.fall_times_s.push(secs(m.utime));
        }
        was_fallen = m.fallen;
    }
    if let Some(m) = s.truth.last() {
        let mid = [
            (m.feet[0].sole_pose.translation.x + m.feet[1].sole_pose.translation.x) / 2.0,
            (m.feet[0].sole_pose.translation.y + m.feet[1].sole_pose.translation.y) / 2.0,
        ];
        out.final_mid_feet = Some(mid);
        out.distance_to_goal_m = goal.map(|g| (mid[0] - g[0]).hypot(mid[1] - g[1]));
    }

    // Explorations: WAITING/RUNNING .. DONE per foot; one that stops
    // without DONE is recorded as unfinished.
    let active = |p: i8| p == foot_status_t::EXPLORE_WAITING || p == foot_status_t::EXPLORE_RUNNING;
    let mut start: [Option<(i64, i32)>; 2] = [None, None];
    let mut prev: [Option<(i64, foot_status_t)>; 2] = [None, None];
    let record = |out: &mut RunSummary,
                  side: usize,
                  utime: i64,
                  f: &foot_status_t,
                  t_start: i64,
                  step: i32,
                  finished: bool| {
        let truth = true_contact(&s.truth, side, t_start, utime);
        let (detected_area_cm2, true_area_cm2, outside, excess) =
            compare(&f.current_foothold.vertices, &truth);
        // a line against the contact at the end: a foot that rolled about its edge on
        // the way touched the block's face too
        let line = (f.current_foothold.kind == foothold_t::KIND_LINE)
            .then(|| {
                let now = nearest_truth(&s.truth, utime)?;
                line_error(&f.current_foothold.vertices, &now.feet[side].vertices)
            })
            .flatten();
        out.explorations.push(Exploration {
            foot: if side == 0 { "left" } else { "right" },
            step_index: step,
            finished,
            start_s: secs(t_start),
            duration_s: f.exploration_time,
            crops: f.num_crops,
            kind: crate::operator::kind_name(f.current_foothold.kind),
            detected_area_cm2,
            true_area_cm2,
            true_outside_max_m: if truth.is_empty() { f64::NAN } else { outside },
            detected_excess_max_m: if truth.is_empty() { f64::NAN } else { excess },
            line_offset_m: line.map_or(f64::NAN, |l| l.0),
            line_angle_deg: line.map_or(f64::NAN, |l| l.1),
        });
    };
    for m in &s.status {
        for side in 0..2 {
            let f = &m.feet[side];
            let phase = f.exploration_phase;
            let was = prev[side]
                .as_ref()
                .map(|(_, p)| p.exploration_phase)
                .unwrap_or(foot_status_t::EXPLORE_NONE);
            if active(phase) && !active(was) {
                start[side] = Some((m.utime, m.step_index));
            }
            if phase == foot_status_t::EXPLORE_DONE && was != foot_status_t::EXPLORE_DONE {
                if let Some((t_start, step)) = start[side].take() {
                    record(&mut out, side, m.utime, f, t_start, step, true);
                }
            } else if !active(phase) && active(was) {
                if let (Some((t_start, step)), Some((u, p))) =
                    (start[side].take(), prev[side].as_ref())
                {
                    record(&mut out, side, *u, p, t_start, step, false);
                }
            }
            prev[side] = Some((m.utime, f.clone()));
        }
    }
    for side in 0..2 {
        if let (Some((t_start, step)), Some((u, p))) = (start[side].take(), prev[side].as_ref()) {
            record(&mut out, side, *u, p, t_start, step, false);
        }
    }

    // CoP tracking while exploring, and how far the CMP left the CoP.
    let (mut sum, mut count, mut cmp_cop) = (0.0, 0usize, 0.0f64);
    for m in &s.status {
        let active = m.state != controller_status_t::STATE_HOLD
            && m.state != controller_status_t::STATE_SAFE_DAMPING
            && m.state != controller_status_t::STATE_WAITING;
        // before a fall, with the feet loaded (else the CoP means nothing)
        let loaded = m.feet.iter().map(|f| f.fz).sum::<f64>() > 100.0;
        let before_fall = out.fall_times_s.first().is_none_or(|&t| secs(m.utime) < t);
        if !active || !loaded || !before_fall {
            continue;
        }
        cmp_cop = cmp_cop.max((m.cmp_desired[0] - m.cop[0]).hypot(m.cmp_desired[1] - m.cop[1]));
        for f in &m.feet {
            if f.exploration_phase == foot_status_t::EXPLORE_RUNNING && f.fz > 50.0 {
                sum +=
                    (f.cop[0] - f.cop_desired[0]).powi(2) + (f.cop[1] - f.cop_desired[1]).powi(2);
                count += 1;
            }
        }
    }
    out.exploration_cop_error_rms_m = if count > 0 {
        (sum / count as f64).sqrt()
    } else {
        f64::NAN
    };
    out.cmp_cop_max_m = cmp_cop;
    out
}

/// Read a session log and summarise it.
pub fn summarize_log(log: &Path, scenario: &str, goal: Option<[f64; 3]>) -> Result<RunSummary> {
    let s = read_series(log, 10)?;
    Ok(summarize(&s, scenario, goal))
}

/// The summary as text for the terminal.
pub fn text(s: &RunSummary) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "scenario {}: {:.2} s of sim time, {} controller samples",
        s.scenario, s.sim_time_s, s.controller_samples
    );
    let _ = writeln!(
        o,
        "steps {} of {} (plan {}), falls {}{}",
        s.steps_taken,
        s.steps_planned,
        s.plan_id,
        s.falls,
        if s.fall_times_s.is_empty() {
            String::new()
        } else {
            let times: Vec<String> = s.fall_times_s.iter().map(|t| format!("{t:.2}")).collect();
            format!(" at {} s", times.join(", "))
        }
    );
    if let (Some(m), Some(d)) = (s.final_mid_feet, s.distance_to_goal_m) {
        let _ = writeln!(
            o,
            "final mid-feet ({:.3}, {:.3}) m, {:.3} m from the goal",
            m[0], m[1], d
        );
    }
    let _ = writeln!(
        o,
        "QP failures {}, safe-mode entries {}, plans accepted {} / rejected {}{}",
        s.qp_failures,
        s.safe_mode_entries,
        s.plans_accepted,
        s.plans_rejected,
        if s.lunged { ", lunged" } else { "" }
    );
    // No exploration (flat ground) leaves no CoP tracking to report, not a NaN.
    let tracking = if s.exploration_cop_error_rms_m.is_finite() {
        format!(
            "CoP tracking while exploring {:.1} cm RMS",
            s.exploration_cop_error_rms_m * 1e2
        )
    } else {
        "no exploration".to_string()
    };
    let _ = writeln!(
        o,
        "{tracking}, CMP up to {:.1} cm from the CoP",
        s.cmp_cop_max_m * 1e2
    );
    if !s.explorations.is_empty() {
        let _ = writeln!(o, "explorations:");
        let _ = writeln!(
            o,
            "  {:<5} {:>4} {:>4} {:>7} {:>6} {:>5} {:>7} {:>9} {:>9} {:>10} {:>10} {:>10} {:>9}",
            "foot",
            "step",
            "done",
            "start s",
            "dur s",
            "crops",
            "kind",
            "det cm2",
            "true cm2",
            "missed mm",
            "excess mm",
            "line off mm",
            "line deg"
        );
        for e in &s.explorations {
            let _ = writeln!(
                o,
                "  {:<5} {:>4} {:>4} {:>7.2} {:>6.2} {:>5} {:>7} {:>9.1} {:>9.1} {:>10.1} {:>10.1} {:>10.1} {:>9.1}",
                e.foot,
                e.step_index,
                if e.finished { "yes" } else { "no" },
                e.start_s,
                e.duration_s,
                e.crops,
                e.kind,
                e.detected_area_cm2,
                e.true_area_cm2,
                e.true_outside_max_m * 1e3,
                e.detected_excess_max_m * 1e3,
                e.line_offset_m * 1e3,
                e.line_angle_deg
            );
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bullet's manifold on a post holds 3 of its 4 corners at a time, which 3 changing:
    /// the true contact is their hull while loaded, and a light touch elsewhere is not.
    #[test]
    fn the_true_contact_is_the_loaded_contact_over_the_window() {
        let corners = [[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]];
        let truth: Vec<sim_truth_t> = (0..8)
            .map(|k: usize| {
                let mut t = sim_truth_t {
                    utime: k as i64 * 1000,
                    ..Default::default()
                };
                let f = &mut t.feet[0];
                f.normal_force = if k == 0 { 40.0 } else { 900.0 };
                f.vertices = if k == 0 {
                    vec![[0.05, 0.05], [0.06, 0.05], [0.05, 0.06]]
                } else {
                    (0..4)
                        .filter(|i| i % 4 != k % 4)
                        .map(|i| corners[i])
                        .collect()
                };
                f.num_vertices = f.vertices.len() as i32;
                t
            })
            .collect();
        let hull = true_contact(&truth, 0, 0, 7000);
        let area = polygon_area(&polygon(&hull)).abs();
        assert!((area - 4e-4).abs() < 1e-12, "{hull:?}");
        // one loaded sample alone is its own 3 corners
        assert_eq!(true_contact(&truth, 0, 1000, 1000).len(), 3);
        // never loaded: the contact nearest the end
        assert_eq!(true_contact(&truth, 0, 0, 0), truth[0].feet[0].vertices);
    }

    #[test]
    fn line_error_is_the_offset_and_angle_of_the_true_segment() {
        let strip = [[-0.09, 0.015], [0.13, 0.015], [0.13, 0.005], [-0.09, 0.005]];
        let (off, deg) = line_error(&strip, &[[-0.05, 0.0], [0.1, 0.0]]).unwrap();
        assert!(
            (off - 0.01).abs() < 1e-12 && deg.abs() < 1e-6,
            "{off} {deg}"
        );
        let a = 5f64.to_radians();
        let tilted = [
            [-0.1 * a.cos(), 0.01 - 0.1 * a.sin()],
            [0.1 * a.cos(), 0.01 + 0.1 * a.sin()],
        ];
        let (off, deg) = line_error(&strip, &tilted).unwrap();
        assert!(off < 1e-9 && (deg - 5.0).abs() < 1e-9, "{off} {deg}");
        assert!(line_error(&strip, &[[0.0, 0.0]]).is_none());
    }

    #[test]
    fn distances_to_polygons_segments_and_points() {
        let sq = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        assert_eq!(distance_to_convex((0.5, 0.5), &sq), 0.0);
        assert!((distance_to_convex((2.0, 0.5), &sq) - 1.0).abs() < 1e-12);
        let cw: Vec<_> = sq.iter().rev().copied().collect();
        assert_eq!(distance_to_convex((0.5, 0.5), &cw), 0.0);
        assert!((distance_to_convex((0.5, 2.0), &[(0.0, 0.0), (1.0, 0.0)]) - 2.0).abs() < 1e-12);
        assert!((distance_to_convex((3.0, 4.0), &[(0.0, 0.0)]) - 5.0).abs() < 1e-12);
    }

    fn status(
        utime: i64,
        step: i32,
        phase: i8,
        t_explore: f64,
        foothold: Vec<[f64; 2]>,
    ) -> controller_status_t {
        let mut m = controller_status_t {
            utime,
            step_index: step,
            num_steps: 4,
            state: controller_status_t::STATE_SWING,
            ..Default::default()
        };
        m.feet[0].exploration_phase = phase;
        m.feet[0].exploration_time = t_explore;
        m.feet[0].num_crops = 2;
        m.feet[0].current_foothold.num_vertices = foothold.len() as i32;
        m.feet[0].current_foothold.vertices = foothold;
        // cropped footholds are partial
        m.feet[0].current_foothold.kind = if step > 0 {
            foothold_t::KIND_PARTIAL
        } else {
            foothold_t::KIND_FULL
        };
        m
    }

    /// The whole sole as a foot status carries it (sole frame) [m].
    fn full_sole() -> Vec<[f64; 2]> {
        vec![
            [-0.09, -0.067],
            [0.17, -0.067],
            [0.17, 0.067],
            [-0.09, 0.067],
        ]
    }

    #[test]
    fn explorations_falls_and_foothold_errors() {
        let full = full_sole();
        // The controller cropped to the front half; the truth is a line at x = 0.05.
        let front = vec![[0.03, -0.067], [0.17, -0.067], [0.17, 0.067], [0.03, 0.067]];
        let line = vec![[0.05, -0.06], [0.05, 0.06]];
        let s = LogSeries {
            status: vec![
                status(1_000_000, 0, foot_status_t::EXPLORE_NONE, 0.0, full.clone()),
                status(
                    1_100_000,
                    1,
                    foot_status_t::EXPLORE_RUNNING,
                    0.0,
                    full.clone(),
                ),
                status(
                    2_300_000,
                    1,
                    foot_status_t::EXPLORE_RUNNING,
                    1.2,
                    front.clone(),
                ),
                status(
                    2_400_000,
                    2,
                    foot_status_t::EXPLORE_DONE,
                    1.3,
                    front.clone(),
                ),
                status(3_000_000, 3, foot_status_t::EXPLORE_DONE, 1.3, front),
            ],
            truth: (0..31)
                .map(|k| {
                    let mut t = sim_truth_t {
                        utime: 1_000_000 + k * 100_000,
                        fallen: k >= 25,
                        ..Default::default()
                    };
                    t.feet[0].num_vertices = 2;
                    t.feet[0].vertices = line.clone();
                    t.feet[1].sole_pose.translation.x = 1.0;
                    t
                })
                .collect(),
            terrain: None,
            undecodable: 0,
        };
        let r = summarize(&s, "lines", Some([1.0, 0.0, 0.0]));
        assert_eq!(r.steps_taken, 3);
        assert_eq!(r.steps_planned, 4);
        assert_eq!(r.falls, 1);
        assert!((r.fall_times_s[0] - 2.5).abs() < 1e-9);
        assert_eq!(r.explorations.len(), 1, "{:?}", r.explorations);
        let e = &r.explorations[0];
        assert!(e.finished);
        assert_eq!((e.foot, e.step_index, e.crops), ("left", 1, 2));
        assert_eq!(e.kind, "partial");
        assert!((e.start_s - 0.1).abs() < 1e-9 && (e.duration_s - 1.3).abs() < 1e-12);
        assert!((e.detected_area_cm2 - 0.14 * 0.134 * 1e4).abs() < 1e-6);
        assert_eq!(e.true_area_cm2, 0.0);
        assert_eq!(
            e.true_outside_max_m, 0.0,
            "the line lies inside the cropped foothold"
        );
        // The far corner (0.17, 0.067) is 0.12 m along x and 0.007 m past the line's end.
        assert!((e.detected_excess_max_m - 0.12f64.hypot(0.007)).abs() < 1e-9);
        assert!((r.final_mid_feet.unwrap()[0] - 0.5).abs() < 1e-12);
        assert!((r.distance_to_goal_m.unwrap() - 0.5).abs() < 1e-12);
        assert!(text(&r).contains("steps 3 of 4"));
    }

    /// A landing's toe touch in its first 0.05 s is not the foothold; what the foot
    /// touches after it is.
    #[test]
    fn the_landing_instants_are_not_the_true_contact() {
        let main_box = [
            [-0.09, -0.067],
            [0.1365, -0.067],
            [0.1365, 0.067],
            [-0.09, 0.067],
        ];
        let toe = [[0.1725, -0.04], [0.1725, 0.04]];
        let truth: Vec<sim_truth_t> = (0..20)
            .map(|k: i64| {
                let mut t = sim_truth_t {
                    utime: k * 10_000,
                    ..Default::default()
                };
                let f = &mut t.feet[0];
                f.normal_force = 1500.0;
                f.vertices = main_box.to_vec();
                if k < 4 {
                    f.vertices.extend_from_slice(&toe);
                }
                f.num_vertices = f.vertices.len() as i32;
                t
            })
            .collect();
        let hull = true_contact(&truth, 0, 0, 190_000);
        let area = polygon_area(&polygon(&hull)).abs();
        assert!((area - 0.2265 * 0.134).abs() < 1e-12, "{hull:?}");
        // a window inside the landing's first instants keeps them
        let early = true_contact(&truth, 0, 0, 30_000);
        assert_eq!(early.len(), 6, "{early:?}");
    }

    #[test]
    fn a_walk_without_exploration_says_so_instead_of_nan() {
        let full = full_sole();
        let s = LogSeries {
            status: (0..3)
                .map(|k| {
                    status(
                        1_000_000 + k * 100_000,
                        0,
                        foot_status_t::EXPLORE_NONE,
                        0.0,
                        full.clone(),
                    )
                })
                .collect(),
            truth: vec![],
            terrain: None,
            undecodable: 0,
        };
        let r = summarize(&s, "flat", None);
        assert!(r.explorations.is_empty());
        let shown = text(&r);
        assert!(shown.contains("no exploration, CMP up to"), "{shown}");
        assert!(!shown.contains("NaN"), "{shown}");
    }

    #[test]
    fn an_exploration_cut_short_is_recorded_unfinished() {
        let mk = |utime: i64, phase: i8, t: f64| {
            let mut m = controller_status_t {
                utime,
                step_index: 2,
                ..Default::default()
            };
            m.feet[1].exploration_phase = phase;
            m.feet[1].exploration_time = t;
            m
        };
        let s = LogSeries {
            status: vec![
                mk(0, foot_status_t::EXPLORE_NONE, 0.0),
                mk(100_000, foot_status_t::EXPLORE_WAITING, 0.0),
                mk(200_000, foot_status_t::EXPLORE_RUNNING, 0.1),
                mk(700_000, foot_status_t::EXPLORE_RUNNING, 0.6),
                mk(800_000, foot_status_t::EXPLORE_NONE, 0.0),
                mk(900_000, foot_status_t::EXPLORE_RUNNING, 0.1),
            ],
            ..Default::default()
        };
        let r = summarize(&s, "x", None);
        assert_eq!(r.explorations.len(), 2, "{:?}", r.explorations);
        let (a, b) = (&r.explorations[0], &r.explorations[1]);
        assert!(!a.finished && !b.finished);
        assert_eq!((a.foot, a.step_index), ("right", 2));
        assert!((a.start_s - 0.1).abs() < 1e-12 && (a.duration_s - 0.6).abs() < 1e-12);
        assert!(
            (b.start_s - 0.9).abs() < 1e-12,
            "one still running when the log ends"
        );
        assert!(a.true_outside_max_m.is_nan(), "no truth, no error figure");
    }
}
