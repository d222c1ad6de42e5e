//! The planner's pure core: `plan(request, terrain, params) -> Plan`.
//! No sockets, no clocks other than the time budget.

use std::time::Instant;

use scenario::{support_confidence, FootholdKind, SoleShape, SupportScratch, TerrainGeometry};

use crate::foothold_expectation::{double_support_ok, expect_foothold, Expectation};
use crate::footstep_search::{goal_feet, FootstepSearch, PathStep};
use crate::line_alignment::align_path_to_lines;
use crate::parameters::PlannerParameters;
use crate::step_reach::check_reach;
use crate::step_timing::{swing_height, swing_time, transfer_time};
use crate::types::{
    FootPose, Foothold, FootholdPrior, OperatorStep, Plan, PlanRequest, PlanStatus, PlannedStep,
    Side, Task,
};

/// Start feet may differ this much in height from the terrain [m].
pub const START_HEIGHT_TOLERANCE: f64 = 0.05;

/// A foothold this confident and full needs no exploration.
pub const EXPLORE_BELOW_CONFIDENCE: f64 = 0.9;

/// Plans for one request on a terrain.
pub fn plan(request: &PlanRequest, terrain: &TerrainGeometry, params: &PlannerParameters) -> Plan {
    let started = Instant::now();
    let mut out = plan_inner(request, terrain, params, started);
    out.planning_time = started.elapsed().as_secs_f64();
    out
}

fn plan_inner(
    request: &PlanRequest,
    terrain: &TerrainGeometry,
    params: &PlannerParameters,
    started: Instant,
) -> Plan {
    let start = request.start_feet;
    let fail = |status, reason: String| Plan::failure(status, reason, start);
    if let Err(e) = params.validate() {
        return fail(PlanStatus::BadParameters, e.to_string());
    }
    for side in [Side::Left, Side::Right] {
        let f = &start[side.index()];
        if !f.is_finite() {
            return fail(
                PlanStatus::BadRequest,
                format!("{side:?} start foot {f:?} is not finite"),
            );
        }
    }
    match &request.task {
        Task::Goal { x, y, yaw } => {
            if !(x.is_finite() && y.is_finite() && yaw.is_finite()) {
                return fail(
                    PlanStatus::BadRequest,
                    format!("goal ({x}, {y}, {yaw}) is not finite"),
                );
            }
        }
        Task::CheckSteps(steps) => {
            if let Some((i, s)) = steps
                .iter()
                .enumerate()
                .find(|(_, s)| !(s.x.is_finite() && s.y.is_finite() && s.yaw.is_finite()))
            {
                return fail(
                    PlanStatus::BadRequest,
                    format!("operator step {i} {s:?} is not finite"),
                );
            }
        }
    }
    if terrain.is_empty() {
        return fail(
            PlanStatus::StartOffTerrain,
            "the terrain is empty: nothing to stand on".into(),
        );
    }
    let sole = SoleShape::atlas();
    let mut scratch = SupportScratch::default();
    // The start feet, snapped.
    let mut start_snapped = start;
    let mut start_exp: Vec<Expectation> = Vec::with_capacity(2);
    for side in [Side::Left, Side::Right] {
        let f = start[side.index()];
        let e = expect_foothold(terrain, &sole, &f.plane(), params, &mut scratch);
        if e.region.kind == FootholdKind::Empty {
            return fail(
                PlanStatus::StartOffTerrain,
                format!(
                    "{side:?} start foot at ({:.2}, {:.2}) has no terrain under it",
                    f.x, f.y
                ),
            );
        }
        let dz = f.z - e.region.sole_z;
        if dz.abs() > START_HEIGHT_TOLERANCE {
            return fail(
                PlanStatus::StartOffTerrain,
                format!(
                    "{side:?} start foot is {dz:+.2} m off the terrain surface at ({:.2}, {:.2})",
                    f.x, f.y
                ),
            );
        }
        start_snapped[side.index()].z = e.region.sole_z;
        start_exp.push(e);
    }
    let start_exp: [Expectation; 2] = [start_exp[0].clone(), start_exp[1].clone()];

    match &request.task {
        Task::Goal { x, y, yaw } => {
            let goal = goal_feet(*x, *y, *yaw, params);
            // A goal beyond max_steps of the longest strides is refused at once.
            let d = start_snapped[0].distance_xy(&goal[0]) + start_snapped[1].distance_xy(&goal[1]);
            let min_steps = (d / (2.0 * params.max_step_length)).ceil() as usize;
            if min_steps > params.max_steps {
                return fail(
                    PlanStatus::NoPath,
                    format!(
                        "the goal is {:.1} m away: at least {min_steps} steps, more than max_steps {}",
                        0.5 * d,
                        params.max_steps
                    ),
                );
            }
            let mut goal_exp = Vec::with_capacity(2);
            for side in [Side::Left, Side::Right] {
                let g = goal[side.index()];
                let e = expect_foothold(terrain, &sole, &g.plane(), params, &mut scratch);
                if let Some(r) = &e.rejection {
                    return fail(
                        PlanStatus::GoalOffTerrain,
                        format!("{side:?} goal foot at ({:.2}, {:.2}): {r}", g.x, g.y),
                    );
                }
                goal_exp.push(e);
            }
            let goal_exp = [goal_exp[0].clone(), goal_exp[1].clone()];
            let search = |params: &PlannerParameters| {
                FootstepSearch {
                    terrain,
                    sole: &sole,
                    params,
                }
                .run(
                    start_snapped,
                    start_exp.clone(),
                    goal,
                    goal_exp.clone(),
                    request.first_side,
                    started,
                )
            };
            let mut outcome = search(params);
            // No plan within the usual width: once more with wider steps allowed.
            let wide = PlannerParameters {
                max_step_width: params.wide_step_width,
                ..params.clone()
            };
            let mut params = params;
            if outcome.status != PlanStatus::Ok && wide.max_step_width > params.max_step_width {
                let widened = search(&wide);
                let expansions = outcome.expansions + widened.expansions;
                if widened.status == PlanStatus::Ok {
                    let reason = format!(
                        "steps up to {:.2} m wide (wide_step_width): none within max_step_width \
                         {:.2} m ({})",
                        wide.max_step_width, params.max_step_width, outcome.reason
                    );
                    outcome = widened;
                    outcome.reason = reason;
                    params = &wide;
                } else {
                    // The best partial plan stays the one within the usual width.
                    outcome.reason = format!(
                        "{}; with steps up to {:.2} m wide (wide_step_width): {}",
                        outcome.reason, wide.max_step_width, widened.reason
                    );
                }
                outcome.expansions = expansions;
            }
            let mut path = outcome.steps;
            align_path_to_lines(
                &mut path,
                start_snapped,
                &start_exp,
                terrain,
                &sole,
                params,
                &mut scratch,
            );
            let steps = finalize(
                &path,
                start_snapped,
                &start_exp,
                terrain,
                &sole,
                params,
                request.foothold_prior,
            );
            Plan {
                status: outcome.status,
                reason: outcome.reason,
                start_feet: start_snapped,
                steps,
                planning_time: 0.0,
                cost: outcome.cost,
                expansions: outcome.expansions,
            }
        }
        Task::CheckSteps(steps) => check_steps(
            steps,
            start_snapped,
            &start_exp,
            terrain,
            &sole,
            params,
            request.foothold_prior,
        ),
    }
}

/// Times, swing heights, footholds with confidence, and explore flags for
/// a path of snapped steps.
fn finalize(
    path: &[PathStep],
    start: [FootPose; 2],
    start_exp: &[Expectation; 2],
    terrain: &TerrainGeometry,
    sole: &SoleShape,
    params: &PlannerParameters,
    prior: FootholdPrior,
) -> Vec<PlannedStep> {
    let mut scratch = SupportScratch::default();
    let mut current = start;
    let mut quality = [start_exp[0].quality, start_exp[1].quality];
    path.iter()
        .map(|s| {
            let stance_quality = quality[s.side.other().index()];
            let mut step = planned_step(
                s.side,
                s.pose,
                &s.expectation,
                current[s.side.index()],
                stance_quality,
                terrain,
                sole,
                params,
                prior,
                &mut scratch,
            );
            step.feasible = true;
            current[s.side.index()] = s.pose;
            quality[s.side.index()] = s.expectation.quality;
            step
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn planned_step(
    side: Side,
    pose: FootPose,
    e: &Expectation,
    from: FootPose,
    stance_quality: f64,
    terrain: &TerrainGeometry,
    sole: &SoleShape,
    params: &PlannerParameters,
    prior: FootholdPrior,
    scratch: &mut SupportScratch,
) -> PlannedStep {
    let (foothold, explore, swing) = match prior {
        FootholdPrior::Terrain => {
            let confidence = support_confidence(
                terrain,
                sole,
                &pose.plane(),
                &e.region,
                &params.support,
                scratch,
            );
            let explore =
                e.region.kind != FootholdKind::Full || confidence < EXPLORE_BELOW_CONFIDENCE;
            (
                Foothold {
                    kind: e.region.kind,
                    confidence,
                    vertices_sole: e.region.foothold_vertices(),
                },
                explore,
                swing_time(stance_quality, params),
            )
        }
        FootholdPrior::Unknown => (
            Foothold {
                kind: FootholdKind::Unknown,
                confidence: 0.0,
                vertices_sole: sole.contact_sole.clone(),
            },
            true,
            params.swing_time,
        ),
    };
    PlannedStep {
        side,
        pose,
        swing_time: swing,
        transfer_time: transfer_time(params),
        swing_height: swing_height(terrain, &from, &pose, params),
        foothold,
        explore,
        feasible: true,
        reason: String::new(),
    }
}

/// Checks and snaps operator steps (as Director's footstep check did):
/// every step is snapped to the terrain and reports whether it is feasible
/// and why not. The stance for each step is the other foot where it last
/// stood, snapped or as given when it was infeasible.
fn check_steps(
    steps: &[OperatorStep],
    start: [FootPose; 2],
    start_exp: &[Expectation; 2],
    terrain: &TerrainGeometry,
    sole: &SoleShape,
    params: &PlannerParameters,
    prior: FootholdPrior,
) -> Plan {
    let mut scratch = SupportScratch::default();
    let mut current = start;
    let mut current_exp = [start_exp[0].clone(), start_exp[1].clone()];
    let mut out = Vec::with_capacity(steps.len());
    let mut bad = Vec::new();
    for (i, s) in steps.iter().enumerate() {
        let raw = FootPose::new(s.x, s.y, current[s.side.index()].z, s.yaw);
        let e = expect_foothold(terrain, sole, &raw.plane(), params, &mut scratch);
        let stance_side = s.side.other();
        let mut reasons = Vec::new();
        if let Some(r) = &e.rejection {
            reasons.push(r.clone());
        }
        let pose = match (e.region.kind, e.snapped) {
            (FootholdKind::Empty, _) => raw,
            (_, Some(at)) => FootPose {
                x: at.x,
                y: at.y,
                z: e.region.sole_z,
                ..raw
            },
            (_, None) => FootPose {
                z: e.region.sole_z,
                ..raw
            },
        };
        if let Err(r) = check_reach(&current[stance_side.index()], s.side, &pose, params) {
            reasons.push(r.to_string());
        }
        if e.rejection.is_none() {
            if let Err(r) = double_support_ok(
                &current_exp[stance_side.index()].polygon_world,
                &e.polygon_world,
                params,
            ) {
                reasons.push(r);
            }
        }
        let stance_quality = current_exp[stance_side.index()].quality;
        let mut step = planned_step(
            s.side,
            pose,
            &e,
            current[s.side.index()],
            stance_quality,
            terrain,
            sole,
            params,
            prior,
            &mut scratch,
        );
        step.feasible = reasons.is_empty();
        step.reason = reasons.join("; ");
        if !step.feasible {
            bad.push(format!("step {i} ({:?}): {}", s.side, step.reason));
        }
        current[s.side.index()] = pose;
        current_exp[s.side.index()] = e;
        out.push(step);
    }
    let (status, reason) = if bad.is_empty() {
        (PlanStatus::Ok, String::new())
    } else {
        (
            PlanStatus::InfeasibleSteps,
            format!(
                "{} of {} steps infeasible: {}",
                bad.len(),
                steps.len(),
                bad.join(" | ")
            ),
        )
    };
    Plan {
        status,
        reason,
        start_feet: start,
        steps: out,
        planning_time: 0.0,
        cost: 0.0,
        expansions: 0,
    }
}
