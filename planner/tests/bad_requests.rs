//! Bad requests get a failure status with a reason, within the time
//! budget, and the planner keeps serving (driven through the step core
//! `PlannerNode` with encoded messages, no sockets).

use lcmtypes::foothold::{
    foothold_t, footstep_plan_request_t, footstep_plan_t, footstep_t, terrain_map_t,
};
use lcmtypes::Message;
use planner::io::{foot_to_msg, parameters_to_msg, PlannerNode, MAP_WAIT, MAX_HELD_REQUESTS};
use planner::{
    plan, request_for_scenario, FootPose, OperatorStep, PlanStatus, PlannerParameters, Side, Task,
};
use scenario::terrain_map::to_terrain_map;

fn request(name: &str, goal: [f64; 3]) -> footstep_plan_request_t {
    let s = scenario::embedded(name).unwrap();
    let r = request_for_scenario(&s, 7).unwrap();
    let mut m = footstep_plan_request_t {
        request_id: 42,
        mode: footstep_plan_request_t::MODE_GOAL,
        start_feet: [foot_to_msg(&r.start_feet[0]), foot_to_msg(&r.start_feet[1])],
        first_side: -1,
        goal,
        terrain_source: footstep_plan_request_t::TERRAIN_INLINE,
        terrain: to_terrain_map(&s.terrain, 0, 1),
        ..Default::default()
    };
    m.num_steps = 0;
    m
}

fn answer(node: &mut PlannerNode, m: &footstep_plan_request_t) -> footstep_plan_t {
    node.on_request(&m.encode().unwrap(), 0)
}

const BUDGET: f64 = 0.5;

fn assert_failure(p: &footstep_plan_t, status: i8, words: &str) {
    assert_eq!(p.status, status, "status {} reason {}", p.status, p.reason);
    assert!(
        p.reason.to_lowercase().contains(words),
        "reason `{}` should mention `{words}`",
        p.reason
    );
    assert!(
        p.planning_time < BUDGET,
        "answered in {} s",
        p.planning_time
    );
}

#[test]
fn bad_requests_get_a_reason_and_the_planner_keeps_serving() {
    let mut node = PlannerNode::new();
    let good = request("lines", [2.85, 0.0, 0.0]);

    // A malformed message: truncated, garbage, wrong type.
    let bytes = good.encode().unwrap();
    let p = node.on_request(&bytes[..bytes.len() / 2], 0);
    assert_failure(&p, footstep_plan_t::STATUS_BAD_REQUEST, "malformed");
    assert_eq!(p.request_id, -1);
    let p = node.on_request(&[0xde, 0xad, 0xbe, 0xef, 1, 2, 3], 0);
    assert_failure(&p, footstep_plan_t::STATUS_BAD_REQUEST, "malformed");
    let p = node.on_request(&footstep_t::default().encode().unwrap(), 0);
    assert_failure(&p, footstep_plan_t::STATUS_BAD_REQUEST, "malformed");

    // A non-finite goal.
    for g in [
        [f64::NAN, 0.0, 0.0],
        [0.0, f64::INFINITY, 0.0],
        [1.0, 0.0, f64::NEG_INFINITY],
    ] {
        let p = answer(&mut node, &request("flat", g));
        assert_failure(&p, footstep_plan_t::STATUS_BAD_REQUEST, "not finite");
        assert_eq!(p.request_id, 42);
    }

    // Empty terrain.
    let mut m = request("flat", [1.0, 0.0, 0.0]);
    m.terrain = Default::default();
    let p = answer(&mut node, &m);
    assert_failure(&p, footstep_plan_t::STATUS_START_OFF_TERRAIN, "empty");

    // A goal 1 km away.
    let p = answer(&mut node, &request("flat", [1000.0, 0.0, 0.0]));
    assert_failure(&p, footstep_plan_t::STATUS_NO_PATH, "away");

    // A goal beyond the edge of the 40 m ground, within max_steps.
    let mut m = request("flat", [10.0, 25.0, 0.0]);
    m.parameters.max_steps = 200;
    let p = answer(&mut node, &m);
    assert_failure(&p, footstep_plan_t::STATUS_GOAL_OFF_TERRAIN, "no terrain");

    // The start off the terrain: feet 0.5 m above the ground.
    let mut m = request("flat", [1.0, 0.0, 0.0]);
    m.start_feet[0].translation.z = 0.5;
    let p = answer(&mut node, &m);
    assert_failure(
        &p,
        footstep_plan_t::STATUS_START_OFF_TERRAIN,
        "off the terrain",
    );

    // Bad parameters.
    let mut m = request("flat", [1.0, 0.0, 0.0]);
    m.parameters.max_step_length = -0.3;
    let p = answer(&mut node, &m);
    assert_failure(
        &p,
        footstep_plan_t::STATUS_BAD_PARAMETERS,
        "max_step_length",
    );
    let mut m = request("flat", [1.0, 0.0, 0.0]);
    m.parameters.min_step_width = 0.5;
    let p = answer(&mut node, &m);
    assert_failure(&p, footstep_plan_t::STATUS_BAD_PARAMETERS, "min_step_width");
    let mut m = request("flat", [1.0, 0.0, 0.0]);
    m.parameters.time_budget = f64::NAN;
    let p = answer(&mut node, &m);
    assert_failure(&p, footstep_plan_t::STATUS_BAD_PARAMETERS, "time_budget");

    // Bad fields: a zero quaternion, an unknown mode, an unknown terrain source.
    let mut m = request("flat", [1.0, 0.0, 0.0]);
    m.start_feet[1].rotation.w = 0.0;
    let p = answer(&mut node, &m);
    assert_failure(&p, footstep_plan_t::STATUS_BAD_REQUEST, "quaternion");
    let mut m = request("flat", [1.0, 0.0, 0.0]);
    m.mode = 9;
    assert_failure(
        &answer(&mut node, &m),
        footstep_plan_t::STATUS_BAD_REQUEST,
        "mode",
    );
    let mut m = request("flat", [1.0, 0.0, 0.0]);
    m.terrain_source = 5;
    assert_failure(
        &answer(&mut node, &m),
        footstep_plan_t::STATUS_BAD_REQUEST,
        "terrain_source",
    );

    // The map's terrain before any map arrived.
    let mut m = request("flat", [1.0, 0.0, 0.0]);
    m.terrain_source = footstep_plan_request_t::TERRAIN_FROM_MAP;
    assert_failure(
        &answer(&mut node, &m),
        footstep_plan_t::STATUS_BAD_REQUEST,
        "terrain_map",
    );

    // Still serving: a good request plans, on the inline terrain and on a map.
    let p = answer(&mut node, &good);
    assert_eq!(p.status, footstep_plan_t::STATUS_OK, "{}", p.reason);
    assert!(p.num_steps > 4);
    let s = scenario::embedded("lines").unwrap();
    node.on_terrain_map(&to_terrain_map(&s.terrain, 5, 3).encode().unwrap())
        .unwrap();
    assert!(node.on_terrain_map(&[1, 2, 3]).is_err());
    assert_eq!(node.map_id(), Some(3));
    let mut m = good.clone();
    m.terrain_source = footstep_plan_request_t::TERRAIN_FROM_MAP;
    m.terrain = Default::default();
    let p = answer(&mut node, &m);
    assert_eq!(p.status, footstep_plan_t::STATUS_OK, "{}", p.reason);
    // Every answer round-trips through the wire format.
    let back = footstep_plan_t::decode(&p.encode().unwrap()).unwrap();
    assert_eq!(back, p);
    assert!(node.counters.requests >= 18 && node.counters.decode_errors >= 3);
}

#[test]
fn an_exhausted_time_budget_gives_the_best_partial_plan() {
    let s = scenario::embedded("random-lines").unwrap();
    let req = request_for_scenario(&s, 1).unwrap();
    let params = PlannerParameters {
        time_budget: 0.002,
        ..Default::default()
    };
    let p = plan(&req, &s.geometry(), &params);
    assert_eq!(p.status, PlanStatus::Timeout, "{}", p.reason);
    assert!(p.reason.contains("time budget"), "{}", p.reason);
    assert!(p.planning_time < 0.05, "{}", p.planning_time);
    // The partial steps are as good as a full plan's: all feasible.
    assert!(p.steps.iter().all(|st| st.feasible));
}

/// A request for the map's terrain that comes before any map waits for the first one (a
/// session's first request can beat the sim's first map to the planner), and is answered
/// with the reason once it has waited `MAP_WAIT` without one. Waiting is bounded in count
/// too, and requests that need no map are answered at once meanwhile.
#[test]
fn a_request_before_any_map_waits_for_the_map_a_bounded_time() {
    let mut node = PlannerNode::new();
    let mut on_map = request("flat", [1.0, 0.0, 0.0]);
    on_map.terrain_source = footstep_plan_request_t::TERRAIN_FROM_MAP;
    let bytes = on_map.encode().unwrap();
    assert!(node.take_request(&bytes, 5, 10.0).is_none(), "held");
    let inline = request("flat", [1.0, 0.0, 0.0]).encode().unwrap();
    let p = node
        .take_request(&inline, 6, 10.5)
        .expect("inline terrain needs no map");
    assert_eq!(p.status, footstep_plan_t::STATUS_OK, "{}", p.reason);
    assert!(
        node.due_answers(10.0 + 0.9 * MAP_WAIT).is_empty(),
        "still waiting"
    );
    let s = scenario::embedded("flat").unwrap();
    node.on_terrain_map(&to_terrain_map(&s.terrain, 0, 9).encode().unwrap())
        .unwrap();
    let answers = node.due_answers(10.0 + 0.95 * MAP_WAIT);
    assert_eq!(answers.len(), 1);
    assert_eq!(
        answers[0].status,
        footstep_plan_t::STATUS_OK,
        "{}",
        answers[0].reason
    );
    assert_eq!((answers[0].request_id, answers[0].utime), (42, 0));
    assert!(node.due_answers(100.0).is_empty(), "answered once");

    // No map ever: answered with the reason after MAP_WAIT.
    let mut node = PlannerNode::new();
    for _ in 0..MAX_HELD_REQUESTS {
        assert!(node.take_request(&bytes, 0, 1.0).is_none());
    }
    let overflow = node.take_request(&bytes, 0, 1.0).expect("no more are held");
    assert_failure(
        &overflow,
        footstep_plan_t::STATUS_BAD_REQUEST,
        "terrain_map",
    );
    assert!(node.due_answers(1.0 + 0.99 * MAP_WAIT).is_empty());
    let late = node.due_answers(1.0 + MAP_WAIT);
    assert_eq!(late.len(), MAX_HELD_REQUESTS);
    for p in &late {
        assert_failure(p, footstep_plan_t::STATUS_BAD_REQUEST, "terrain_map");
    }
}

/// The search budget counts expansions, so a plan does not depend on how fast the
/// machine is: two runs, one beside two busy threads, stop at the same node with the
/// same partial plan.
#[test]
fn an_exhausted_expansion_budget_gives_the_same_partial_plan_under_load() {
    let s = scenario::embedded("random-lines").unwrap();
    let req = request_for_scenario(&s, 1).unwrap();
    // one search: no second one with wider steps after the first runs out
    let params = PlannerParameters {
        max_expansions: 300,
        wide_step_width: 0.0,
        ..Default::default()
    };
    let terrain = s.geometry();
    let idle = plan(&req, &terrain, &params);
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let hogs: Vec<_> = (0..2)
        .map(|_| {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut x = 0u64;
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            })
        })
        .collect();
    let loaded = plan(&req, &terrain, &params);
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    for h in hogs {
        h.join().unwrap();
    }
    for p in [&idle, &loaded] {
        assert_eq!(p.status, PlanStatus::Timeout, "{}", p.reason);
        assert!(p.reason.contains("max_expansions"), "{}", p.reason);
        assert_eq!(p.expansions, 300);
        assert!(!p.steps.is_empty() && p.steps.iter().all(|st| st.feasible));
    }
    let poses = |p: &planner::Plan| {
        p.steps
            .iter()
            .map(|st| (st.side, st.pose))
            .collect::<Vec<_>>()
    };
    assert_eq!(poses(&idle), poses(&loaded));
}

#[test]
fn max_steps_gives_a_partial_plan_that_gets_closer() {
    // One step fewer than the full plan of `lines` takes.
    let s = scenario::embedded("lines").unwrap();
    let req = request_for_scenario(&s, 1).unwrap();
    let full = plan(&req, &s.geometry(), &PlannerParameters::default());
    assert_eq!(full.status, PlanStatus::Ok, "{}", full.reason);
    let n = full.steps.len() - 1;
    let params = PlannerParameters {
        max_steps: n,
        ..Default::default()
    };
    let p = plan(&req, &s.geometry(), &params);
    assert_eq!(p.status, PlanStatus::Partial, "{}", p.reason);
    assert!(p.reason.contains("max_steps"), "{}", p.reason);
    assert!(!p.steps.is_empty() && p.steps.len() <= n);
    let x_last = p.steps.last().unwrap().pose.x;
    let goal_x = s.goal.unwrap().x;
    assert!(
        x_last > 0.75 * goal_x,
        "the partial plan walks towards the goal at x {goal_x}: {x_last}"
    );
    // A goal the distance alone rules out is refused at once.
    let p = plan(
        &req,
        &s.geometry(),
        &PlannerParameters {
            max_steps: 3,
            ..Default::default()
        },
    );
    assert_eq!(p.status, PlanStatus::NoPath, "{}", p.reason);
}

#[test]
fn operator_steps_are_snapped_and_every_infeasible_one_says_why() {
    let s = scenario::embedded("lines").unwrap();
    let t = s.geometry();
    let params = PlannerParameters::default();
    let req = request_for_scenario(&s, 1).unwrap();
    // The planner's own plan, given back as operator steps without heights, checks out.
    let planned = plan(&req, &t, &params);
    assert_eq!(planned.status, PlanStatus::Ok);
    let steps: Vec<OperatorStep> = planned
        .steps
        .iter()
        .map(|st| OperatorStep {
            side: st.side,
            x: st.pose.x,
            y: st.pose.y,
            yaw: st.pose.yaw,
        })
        .collect();
    let check = plan(
        &planner::PlanRequest {
            task: Task::CheckSteps(steps.clone()),
            ..req.clone()
        },
        &t,
        &params,
    );
    assert_eq!(check.status, PlanStatus::Ok, "{}", check.reason);
    for (a, b) in check.steps.iter().zip(&planned.steps) {
        assert!(
            (a.pose.z - b.pose.z).abs() < 1e-9,
            "snapped to the same height"
        );
        assert_eq!(a.foothold.kind, b.foothold.kind);
    }
    // Break three steps: one into the pit between the rows, one far too
    // long, one crossing under the other foot.
    let mut bad = steps.clone();
    bad[2].y = 0.0; // wedged between the rows
    bad[4].x += 0.8;
    let crossing = OperatorStep {
        side: Side::Left,
        x: bad[6].x,
        y: -0.4,
        yaw: 0.0,
    };
    bad[6] = crossing;
    let check = plan(
        &planner::PlanRequest {
            task: Task::CheckSteps(bad),
            ..req
        },
        &t,
        &params,
    );
    assert_eq!(check.status, PlanStatus::InfeasibleSteps);
    let infeasible: Vec<usize> = check
        .steps
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.feasible)
        .map(|(i, _)| i)
        .collect();
    assert!(
        infeasible.contains(&2) && infeasible.contains(&4) && infeasible.contains(&6),
        "{infeasible:?}"
    );
    assert!(
        check.steps[2].reason.contains("gap") || check.steps[2].reason.contains("rests on"),
        "{}",
        check.steps[2].reason
    );
    assert!(
        check.steps[4].reason.contains("max_step_length"),
        "{}",
        check.steps[4].reason
    );
    assert!(
        check.steps[6].reason.contains("min_step_width"),
        "{}",
        check.steps[6].reason
    );
    for i in [0, 1] {
        assert!(check.steps[i].feasible && check.steps[i].reason.is_empty());
    }
    assert!(
        check.reason.contains("step 2")
            && check.reason.contains("step 4")
            && check.reason.contains("step 6"),
        "{}",
        check.reason
    );
}

#[test]
fn parameters_survive_the_message_and_zero_means_default() {
    let p = PlannerParameters {
        max_step_length: 0.3,
        time_budget: 0.2,
        max_steps: 20,
        ..Default::default()
    };
    let defaults = PlannerParameters::default();
    let back = planner::io::parameters_from_msg(&parameters_to_msg(&p), &defaults).unwrap();
    assert_eq!(back, p);
    let d = planner::io::parameters_from_msg(&Default::default(), &defaults).unwrap();
    assert_eq!(d, defaults);
    // A width limit of the request's own is kept: no second search with wider steps.
    let narrow = PlannerParameters {
        max_step_width: 0.3,
        ..Default::default()
    };
    let back = planner::io::parameters_from_msg(&parameters_to_msg(&narrow), &defaults).unwrap();
    assert_eq!((back.max_step_width, back.wide_step_width), (0.3, 0.0));
    let _ = FootPose::new(0.0, 0.0, 0.0, 0.0);
}

/// The planner process's defaults (`--swing-time`) stand for a request's zeros; a
/// request that sets a field still wins.
#[test]
fn a_node_s_defaults_fill_the_request_s_zeros() {
    let slow = PlannerParameters {
        swing_time: 1.0,
        fast_swing_time: 1.0,
        ..Default::default()
    };
    let mut node = PlannerNode::with_defaults(slow);
    let mut req = request("flat", [1.0, 0.0, 0.0]);
    let plan = answer(&mut node, &req);
    assert_eq!(plan.status, footstep_plan_t::STATUS_OK, "{}", plan.reason);
    assert!(!plan.steps.is_empty() && plan.steps.iter().all(|s| s.swing_time == 1.0));
    req.parameters.swing_time = 0.7;
    let plan = answer(&mut node, &req);
    assert_eq!(plan.status, footstep_plan_t::STATUS_OK, "{}", plan.reason);
    assert!(
        plan.steps.iter().all(|s| s.swing_time == 0.7),
        "the request's own swing time"
    );
    // Only the swings off a poor stance: on `lines`, those off an edge take 1 s.
    let mut node = PlannerNode::with_defaults(PlannerParameters {
        fast_swing_time: 1.0,
        ..Default::default()
    });
    let plan = answer(&mut node, &request("lines", [2.9, 0.0, 0.0]));
    assert!(
        plan.status <= footstep_plan_t::STATUS_PARTIAL,
        "{}",
        plan.reason
    );
    let slow = plan
        .steps
        .iter()
        .filter(|s| s.swing_time > 0.6 + 1e-9)
        .count();
    assert!(
        slow > 0 && slow < plan.steps.len(),
        "{slow} of {} steps slow",
        plan.steps.len()
    );
    assert!(plan
        .steps
        .iter()
        .all(|s| (0.6..=1.0).contains(&s.swing_time)));
}

#[test]
fn mutated_requests_never_panic_and_always_get_an_answer() {
    let mut node = PlannerNode::new();
    let base = request("random-lines", [2.9, 0.0, 0.0]).encode().unwrap();
    let mut rng = scenario::embedded::SplitMix64::new(99);
    let mut decoded = 0;
    for _ in 0..400 {
        let mut bytes = base.clone();
        let flips = 1 + (rng.next_u64() % 4) as usize;
        for _ in 0..flips {
            let i = (rng.next_u64() as usize) % bytes.len();
            bytes[i] ^= 1 << (rng.next_u64() % 8);
        }
        if rng.uniform(0.0, 1.0) < 0.2 {
            let cut = (rng.next_u64() as usize) % bytes.len();
            bytes.truncate(cut);
        }
        // Keep each run short: a mutation that still decodes gets a small budget.
        if let Ok(mut m) = footstep_plan_request_t::decode(&bytes) {
            decoded += 1;
            m.parameters.time_budget = 0.02;
            if let Ok(b) = m.encode() {
                bytes = b;
            }
        }
        let p = node.on_request(&bytes, 0);
        assert!((0..=8).contains(&p.status), "status {}", p.status);
        if p.status != footstep_plan_t::STATUS_OK {
            assert!(!p.reason.is_empty(), "a failure without a reason");
            assert!(
                !p.reason.contains("internal planner error"),
                "the core panicked: {}",
                p.reason
            );
        }
        // The answer is always publishable.
        footstep_plan_t::decode(&p.encode().unwrap()).unwrap();
    }
    assert!(
        decoded > 50,
        "only {decoded} mutations decoded; the test exercises too little planning"
    );
    assert_eq!(node.counters.requests, 400);
}

/// A TERRAIN_MAP that says the footholds are unknown (the sim's `lines-unknown`) makes
/// every step of a plan on it expect the full sole and explore; one with a code nobody
/// knows is refused and the map in use stays.
#[test]
fn a_map_without_footholds_plans_full_soles_that_explore() {
    let mut node = PlannerNode::new();
    let s = scenario::embedded("lines").unwrap();
    let mut map = to_terrain_map(&s.terrain, 5, 3);
    map.footholds = terrain_map_t::FOOTHOLDS_UNKNOWN;
    node.on_terrain_map(&map.encode().unwrap()).unwrap();
    let mut m = request("lines", [2.85, 0.0, 0.0]);
    m.terrain_source = footstep_plan_request_t::TERRAIN_FROM_MAP;
    m.terrain = Default::default();
    let p = answer(&mut node, &m);
    assert_eq!(p.status, footstep_plan_t::STATUS_OK, "{}", p.reason);
    assert!(p.steps.iter().all(|st| st.explore
        && st.expected_foothold.kind == foothold_t::KIND_UNKNOWN
        && st.expected_foothold.num_vertices >= 4));
    // The same terrain with its footholds from the map plans lines.
    map.footholds = terrain_map_t::FOOTHOLDS_FROM_MAP;
    map.map_id = 4;
    node.on_terrain_map(&map.encode().unwrap()).unwrap();
    let p = answer(&mut node, &m);
    assert!(p
        .steps
        .iter()
        .any(|st| st.expected_foothold.kind == foothold_t::KIND_LINE));
    map.footholds = 7;
    map.map_id = 5;
    let e = node.on_terrain_map(&map.encode().unwrap()).unwrap_err();
    assert!(e.contains("footholds 7"), "{e}");
    assert_eq!(node.map_id(), Some(4));
}
