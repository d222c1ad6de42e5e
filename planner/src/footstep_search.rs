//! Weighted A* over flat footstep poses (x, y, yaw), each snapped onto the
//! terrain under the sole (DESIGN §7).
//!
//! A node is one placed foot; its parent is the other foot, so every node
//! knows its double support. Successors are a lattice of steps relative to
//! the stance foot, plus the exact goal pose of the swing foot when it is in
//! reach. The goal is reached when both feet stand on their goal poses.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::time::Instant;

use scenario::{SoleShape, SupportScratch, TerrainGeometry};

use crate::foothold_expectation::{expect_foothold, Expectation};
use crate::parameters::PlannerParameters;
use crate::step_reach::{check_reach, step_fits, Misfit};
use crate::types::{FootPose, PlanStatus, Side};

/// One placed foot of a found path.
#[derive(Debug, Clone)]
pub struct PathStep {
    pub side: Side,
    pub pose: FootPose,
    pub expectation: Expectation,
}

/// What the search found.
#[derive(Debug, Clone)]
pub struct SearchOutcome {
    pub status: PlanStatus,
    pub reason: String,
    /// The steps, best partial ones when the goal was not reached.
    pub steps: Vec<PathStep>,
    /// The start feet's expectations [left, right].
    pub start: [Expectation; 2],
    pub cost: f64,
    pub expansions: usize,
}

/// The goal, as the two sole poses (mid-feet frame ± half the nominal width).
pub fn goal_feet(x: f64, y: f64, yaw: f64, p: &PlannerParameters) -> [FootPose; 2] {
    let mid = FootPose::new(x, y, 0.0, yaw);
    let h = 0.5 * p.nominal_step_width;
    [mid.offset(0.0, h, 0.0), mid.offset(0.0, -h, 0.0)]
}

#[derive(Debug, Clone)]
struct Node {
    side: Side,
    pose: FootPose,
    exp: usize,
    parent: usize,
    g: f64,
    depth: usize,
    at_goal: bool,
    key: Key,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    g: f64,
    /// Index into the nodes, or into the pending candidates.
    node: usize,
    is_candidate: bool,
}

/// A successor not yet evaluated: its foothold is computed when popped.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    parent: usize,
    pose: FootPose,
    key: Key,
    is_goal: bool,
    /// Its cost without the foothold terms, a lower bound.
    g_lower: f64,
}

impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Smallest f first; among equal f, the deeper (larger g) first.
        other.f.total_cmp(&self.f).then(self.g.total_cmp(&other.g))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

type Key = (Side, i64, i64, i64, bool);

/// One foot's part of the A* heuristic: its distance, turn and steps to its goal pose.
#[derive(Clone, Copy)]
struct HeuristicShare {
    distance: f64,
    turn: f64,
    steps: f64,
}

/// A multiplicative hasher for the small integer keys of the lattice
/// (SipHash's DoS resistance buys nothing here and costs time).
#[derive(Default, Clone, Copy)]
struct LatticeHasher(u64);

impl std::hash::Hasher for LatticeHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_i64(&mut self, v: i64) {
        self.write_u64(v as u64);
    }
    fn write_u8(&mut self, v: u8) {
        self.write_u64(v as u64);
    }
    fn write_isize(&mut self, v: isize) {
        self.write_u64(v as u64);
    }
}

type FastMap<K, V> = HashMap<K, V, std::hash::BuildHasherDefault<LatticeHasher>>;

/// Settings of one search.
pub struct FootstepSearch<'a> {
    pub terrain: &'a TerrainGeometry,
    pub sole: &'a SoleShape,
    pub params: &'a PlannerParameters,
}

/// Counts why candidate steps were dropped, to explain a failure.
#[derive(Debug, Default, Clone)]
struct Rejections {
    gap: usize,
    foothold: usize,
    reach: usize,
    support: usize,
}

impl FootstepSearch<'_> {
    /// Searches from the start feet [left, right] (already snapped) to the
    /// goal feet; `first_side` fixes which foot moves first.
    pub fn run(
        &self,
        start: [FootPose; 2],
        start_exp: [Expectation; 2],
        goal: [FootPose; 2],
        goal_exp: [Expectation; 2],
        first_side: Option<Side>,
        started: Instant,
    ) -> SearchOutcome {
        let p = self.params;
        let mut scratch = SupportScratch::default();
        let mut exps: Vec<Expectation> = Vec::with_capacity(4096);
        let mut exp_cache: FastMap<(i64, i64, i64), usize> = FastMap::default();
        exps.extend(start_exp.iter().cloned());
        exps.extend(goal_exp.iter().cloned());
        let (exp_start, exp_goal) = ([0usize, 1], [2usize, 3]);
        let mut goal = goal;
        for (i, g) in goal.iter_mut().enumerate() {
            g.z = exps[exp_goal[i]].region.sole_z;
        }
        let near_goal = |side: Side, pose: &FootPose| {
            let g = goal[side.index()];
            pose.distance_xy(&g) < 0.01 && crate::types::wrap_angle(pose.yaw - g.yaw).abs() < 0.02
        };
        let stride = 2.0 * p.max_step_length;
        let per_metre = p.cost_per_metre + p.cost_per_step / stride;
        let lateral = (p.max_step_width - p.min_step_width).max(p.position_resolution);
        // Two lower bounds: the feet's distances (each step moves one foot
        // at most a stride) and their headings (each step turns one foot at
        // most twice max_step_yaw against the goal's heading); the larger counts.
        // Each foot's share is computed apart, so an expansion reckons its
        // stance foot's share once for all its candidates.
        let goal_trig = goal.map(|g| g.yaw.sin_cos());
        let foot_share = |side: Side, f: &FootPose| {
            let g = &goal[side.index()];
            let (dx, dy) = (g.x - f.x, g.y - f.y);
            // Steps the foot needs: a step moves a foot at most a stride
            // along its heading and (max - min width) across it, reckoned
            // in the foot's frame or the goal's, whichever is kinder.
            let along_across = |(s, c): (f64, f64)| {
                let a = (c * dx + s * dy).abs() / stride;
                let b = (-s * dx + c * dy).abs() / lateral;
                a.max(b)
            };
            let steps = along_across(f.yaw.sin_cos()).min(along_across(goal_trig[side.index()]));
            HeuristicShare {
                distance: dx.hypot(dy),
                turn: crate::types::wrap_angle(f.yaw - g.yaw).abs(),
                steps,
            }
        };
        let heuristic = |a: HeuristicShare, b: HeuristicShare| {
            let d = a.distance + b.distance;
            let turn = a.turn + b.turn;
            let steps = a.steps + b.steps;
            let by_distance = (p.cost_per_metre * d + p.cost_per_step * steps).max(per_metre * d);
            let by_turning = (p.cost_per_step + p.cost_per_radian * p.max_step_yaw) * turn
                / (2.0 * p.max_step_yaw);
            p.heuristic_weight * by_distance.max(by_turning)
        };

        let mut nodes: Vec<Node> = Vec::with_capacity(8192);
        let mut open = BinaryHeap::new();
        let mut best_g: FastMap<Key, f64> = FastMap::default();
        // Two roots, one per choice of the first swing foot. A root is the
        // stance foot; its parent is a pseudo node for the other start foot.
        for stance in [Side::Right, Side::Left] {
            if first_side.is_some_and(|f| f == stance) {
                continue;
            }
            let swing = stance.other();
            let pseudo = nodes.len();
            nodes.push(Node {
                side: swing,
                pose: start[swing.index()],
                exp: exp_start[swing.index()],
                parent: usize::MAX,
                g: 0.0,
                depth: 0,
                at_goal: near_goal(swing, &start[swing.index()]),
                key: (swing, i64::MIN, 0, 0, false),
            });
            let root = nodes.len();
            nodes.push(Node {
                side: stance,
                pose: start[stance.index()],
                exp: exp_start[stance.index()],
                parent: pseudo,
                g: 0.0,
                depth: 0,
                at_goal: near_goal(stance, &start[stance.index()]),
                key: (stance, i64::MIN, 0, 0, false),
            });
            let h = heuristic(
                foot_share(stance, &start[stance.index()]),
                foot_share(swing, &start[swing.index()]),
            );
            open.push(Open {
                f: h,
                g: 0.0,
                node: root,
                is_candidate: false,
            });
        }

        let res = p.position_resolution;
        let yaw_res = p.yaw_resolution;
        let steps_x: Vec<f64> = lattice(-p.max_step_back, p.max_step_length, res);
        let widths: Vec<f64> = lattice(p.min_step_width, p.max_step_width, p.width_resolution);
        let yaws: Vec<f64> = lattice(-p.max_step_yaw, p.max_step_yaw, yaw_res);
        let grid = 0.5 * res;
        let yaw_grid = yaw_res;
        let quantize = |pose: &FootPose| {
            (
                (pose.x / grid).round() as i64,
                (pose.y / grid).round() as i64,
                (pose.yaw / yaw_grid).round() as i64,
            )
        };

        let mut expansions = 0usize;
        let mut pops = 0usize;
        let mut best_partial: Option<(f64, usize)> = None;
        let mut rejections = Rejections::default();
        let mut depth_limited = false;
        let mut timed_out = false;
        let mut out_of_expansions = false;
        let mut found: Option<usize> = None;
        let mut candidates: Vec<(FootPose, bool)> =
            Vec::with_capacity(steps_x.len() * widths.len() * yaws.len() + 1);

        // The goal pose's height is known only after snapping; its height
        // change is checked with the other limits afterwards.
        let reach_any_height = PlannerParameters {
            max_step_height: f64::INFINITY,
            ..p.clone()
        };
        // Lazy evaluation: a node's successors enter the open list with a
        // lower bound of their cost (no foothold terms); the foothold is
        // computed only when a candidate is popped. Most candidates never are.
        let mut pending: Vec<Candidate> = Vec::with_capacity(16384);
        while let Some(Open {
            node: oi,
            is_candidate,
            ..
        }) = open.pop()
        {
            pops += 1;
            // The clock costs more than a pop: read it every 64th.
            if pops.is_multiple_of(64) && started.elapsed().as_secs_f64() > p.time_budget {
                timed_out = true;
                break;
            }
            if is_candidate {
                let c = pending[oi];
                if best_g
                    .get(&c.key)
                    .is_some_and(|&bg| bg <= c.g_lower + 1e-12)
                {
                    continue;
                }
                let n = &nodes[c.parent];
                let stance = n.pose;
                let swing = c.key.0;
                let ei = if c.is_goal {
                    exp_goal[swing.index()]
                } else {
                    let q = (c.key.1, c.key.2, c.key.3);
                    *exp_cache.entry(q).or_insert_with(|| {
                        exps.push(expect_foothold(
                            self.terrain,
                            self.sole,
                            &c.pose.plane(),
                            p,
                            &mut scratch,
                        ));
                        exps.len() - 1
                    })
                };
                let e = &exps[ei];
                if e.rejection.is_some() {
                    if e.region.kind == scenario::FootholdKind::Empty {
                        rejections.gap += 1;
                    } else {
                        rejections.foothold += 1;
                    }
                    continue;
                }
                let pose = match e.snapped {
                    Some(at) => FootPose {
                        x: at.x,
                        y: at.y,
                        z: e.region.sole_z,
                        ..c.pose
                    },
                    None => FootPose {
                        z: e.region.sole_z,
                        ..c.pose
                    },
                };
                let lifted = &nodes[n.parent];
                match step_fits(
                    &stance,
                    &exps[n.exp],
                    &lifted.pose,
                    &exps[lifted.exp],
                    swing,
                    &pose,
                    e,
                    p,
                ) {
                    Ok(()) => {}
                    Err(Misfit::Reach) => {
                        rejections.reach += 1;
                        continue;
                    }
                    Err(Misfit::Support) => {
                        rejections.support += 1;
                        continue;
                    }
                }
                let g_new = c.g_lower
                    + p.cost_poor_foothold * (1.0 - e.quality)
                    + p.cost_off_centre * e.centre_offset
                    + p.cost_short_line * e.line_shortfall();
                if best_g.get(&c.key).is_some_and(|&bg| bg <= g_new + 1e-12) {
                    continue;
                }
                best_g.insert(c.key, g_new);
                let at_goal = c.is_goal || near_goal(swing, &pose);
                let idx = nodes.len();
                let depth = n.depth + 1;
                nodes.push(Node {
                    side: swing,
                    pose,
                    exp: ei,
                    parent: c.parent,
                    g: g_new,
                    depth,
                    at_goal,
                    key: c.key,
                });
                let h = heuristic(foot_share(swing, &pose), foot_share(swing.other(), &stance));
                open.push(Open {
                    f: g_new + h,
                    g: g_new,
                    node: idx,
                    is_candidate: false,
                });
                continue;
            }
            let ni = oi;
            let n = nodes[ni].clone();
            if n.depth > 0 && best_g.get(&n.key).is_some_and(|&bg| bg < n.g - 1e-12) {
                continue; // superseded by a cheaper node on the same lattice point
            }
            let other = nodes[n.parent].clone();
            if n.at_goal && other.at_goal {
                found = Some(ni);
                break;
            }
            // Remaining distance of both feet: the best partial plan minimises it.
            let remaining = n.pose.distance_xy(&goal[n.side.index()])
                + other.pose.distance_xy(&goal[other.side.index()]);
            if n.depth > 0 && best_partial.is_none_or(|(d, _)| remaining < d - 1e-9) {
                best_partial = Some((remaining, ni));
            }
            if n.depth >= p.max_steps {
                // The most promising node is as deep as allowed: searching
                // the shallower rest would not reach the goal either.
                depth_limited = true;
                break;
            }
            if expansions >= p.max_expansions {
                out_of_expansions = true;
                break;
            }
            expansions += 1;
            let swing = n.side.other();
            let stance = n.pose;

            let stance_share = foot_share(n.side, &stance);
            candidates.clear();
            let g_pose = goal[swing.index()];
            if check_reach(
                &stance,
                swing,
                &FootPose {
                    z: stance.z,
                    ..g_pose
                },
                &reach_any_height,
            )
            .is_ok()
            {
                candidates.push((g_pose, true));
            }
            for &dx in &steps_x {
                for &w in &widths {
                    for &dyaw in &yaws {
                        let c = stance.offset(dx, swing.sign() * w, dyaw);
                        // Onto the global lattice, so revisits share cache and keys.
                        let (qx, qy, qa) = quantize(&c);
                        let c = FootPose::new(
                            qx as f64 * grid,
                            qy as f64 * grid,
                            0.0,
                            qa as f64 * yaw_grid,
                        );
                        candidates.push((c, false));
                    }
                }
            }
            for &(cand, is_goal) in &candidates {
                let q = quantize(&cand);
                let key: Key = (swing, q.0, q.1, q.2, is_goal);
                let travel = other.pose.distance_xy(&cand);
                let (_, _, dyaw) = stance.relative(&cand);
                let off_heading = crate::types::wrap_angle(cand.yaw - goal[swing.index()].yaw);
                let g_lower = n.g
                    + p.cost_per_step
                    + p.cost_per_metre * travel
                    + p.cost_per_radian * dyaw.abs()
                    + p.cost_off_heading * off_heading.abs();
                if best_g.get(&key).is_some_and(|&bg| bg <= g_lower + 1e-12) {
                    continue;
                }
                if !is_goal
                    && check_reach(
                        &stance,
                        swing,
                        &FootPose {
                            z: stance.z,
                            ..cand
                        },
                        &reach_any_height,
                    )
                    .is_err()
                {
                    rejections.reach += 1;
                    continue;
                }
                let h = heuristic(foot_share(swing, &cand), stance_share);
                pending.push(Candidate {
                    parent: ni,
                    pose: cand,
                    key,
                    is_goal,
                    g_lower,
                });
                open.push(Open {
                    f: g_lower + h,
                    g: g_lower,
                    node: pending.len() - 1,
                    is_candidate: true,
                });
            }
        }

        let start_out = [exps[exp_start[0]].clone(), exps[exp_start[1]].clone()];
        let path_to = |end: usize| -> Vec<PathStep> {
            let mut v = Vec::new();
            let mut i = end;
            while nodes[i].depth > 0 {
                v.push(PathStep {
                    side: nodes[i].side,
                    pose: nodes[i].pose,
                    expectation: exps[nodes[i].exp].clone(),
                });
                i = nodes[i].parent;
            }
            v.reverse();
            v
        };
        if let Some(end) = found {
            return SearchOutcome {
                status: PlanStatus::Ok,
                reason: String::new(),
                steps: path_to(end),
                start: start_out,
                cost: nodes[end].g,
                expansions,
            };
        }
        let (steps, cost, left) = match best_partial {
            Some((d, i)) => (path_to(i), nodes[i].g, d),
            None => (Vec::new(), 0.0, f64::NAN),
        };
        let r = &rejections;
        let why = format!(
            "{expansions} expansions; candidate steps dropped: {} over gaps, {} on poor footholds, {} out of reach, {} with too small a double support",
            r.gap, r.foothold, r.reach, r.support
        );
        let partial = if steps.is_empty() {
            "no partial plan".to_string()
        } else {
            format!(
                "best partial plan of {} steps leaves the feet {left:.2} m (sum) from the goal",
                steps.len()
            )
        };
        let (status, reason) = if out_of_expansions {
            (
                PlanStatus::Timeout,
                format!(
                    "search budget of {} expansions (max_expansions) used up; {partial}; {why}",
                    p.max_expansions
                ),
            )
        } else if timed_out {
            (
                PlanStatus::Timeout,
                format!(
                    "wall-clock time budget (time_budget) of {:.3} s used up; {partial}; {why}",
                    p.time_budget
                ),
            )
        } else if depth_limited {
            (
                PlanStatus::Partial,
                format!(
                    "goal not reached within max_steps {}; {partial}; {why}",
                    p.max_steps
                ),
            )
        } else {
            (
                PlanStatus::NoPath,
                format!("no path to the goal; {partial}; {why}"),
            )
        };
        SearchOutcome {
            status,
            reason,
            steps,
            start: start_out,
            cost,
            expansions,
        }
    }
}

/// lo, lo + step, ..., up to hi (hi included when it falls on the lattice).
fn lattice(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step + 1e-9).floor() as usize;
    (0..=n).map(|i| lo + i as f64 * step).collect()
}
