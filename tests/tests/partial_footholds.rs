//! Walking on partial footholds (issue 7's must-shows): line contacts on the edges of
//! 45° blocks (a), a lateral push on a line stance (d), edges the plan did not know of
//! (e), a map error (f), and 2 x 2 cm posts (c). The planner plans (or checks and snaps the operator's steps) with expected
//! footholds that ask for exploration; the controller explores each new foothold in
//! double support, fits it and walks on. Sim, estimator, controller and planner run as
//! separate processes over LCM, in lockstep with the sim's default noise; SIM_TRUTH
//! judges, the controller never sees it.

use anyhow::{ensure, Context, Result};
use foothold_tests::session::Session;
use lcmtypes::bot_core;
use lcmtypes::foothold::{controller_status_t, foot_status_t, foothold_t};
use scenario::polygon::{area, convex_hull};

/// Centroid and unit principal direction of some points, and their spread across it.
fn principal_line(p: &[[f64; 2]]) -> Option<([f64; 2], [f64; 2], f64)> {
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let c = p
        .iter()
        .fold([0.0, 0.0], |a, q| [a[0] + q[0] / n, a[1] + q[1] / n]);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for q in p {
        let (dx, dy) = (q[0] - c[0], q[1] - c[1]);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let a = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let d = [a.cos(), a.sin()];
    let across = p
        .iter()
        .map(|q| ((q[0] - c[0]) * -d[1] + (q[1] - c[1]) * d[0]).abs())
        .fold(0.0, f64::max);
    Some((c, d, across))
}

/// One landing of a foot, judged by SIM_TRUTH once it has carried weight a while.
#[derive(Debug)]
struct Landing {
    foot: usize,
    time: f64,
    /// Where the sole is (world x, y) [m], its height and yaw.
    position: [f64; 2],
    sole_z: f64,
    yaw: f64,
    /// The true contact polygon (sole frame).
    contact: Vec<[f64; 2]>,
    /// The hull of the true contact over the stance, loaded over 150 N (sole frame):
    /// Bullet's contact manifold may hold 3 of a post's 4 corners at a time.
    support: Vec<[f64; 2]>,
}

impl Landing {
    /// A point of the sole frame in world x, y.
    fn to_world(&self, p: &[f64; 2]) -> [f64; 2] {
        let (sin, cos) = self.yaw.sin_cos();
        [
            self.position[0] + cos * p[0] - sin * p[1],
            self.position[1] + sin * p[0] + cos * p[1],
        ]
    }

    /// On a post: the true contact within the post's 2 x 2 cm top (and not nothing).
    fn on_a_post(&self) -> bool {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for v in &self.contact {
            for k in 0..2 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        !self.contact.is_empty() && hi[0] - lo[0] < 0.025 && hi[1] - lo[1] < 0.025
    }

    /// On a block's edge: above the start platform, and the true contact a line.
    fn on_an_edge(&self) -> bool {
        let length = |p: &[[f64; 2]]| {
            p.iter()
                .flat_map(|a| p.iter().map(move |b| (a[0] - b[0]).hypot(a[1] - b[1])))
                .fold(0.0, f64::max)
        };
        self.sole_z > 0.03
            && principal_line(&self.contact).is_some_and(|(_, _, across)| across < 0.005)
            && length(&self.contact) > 0.05
    }
}

#[test]
fn walks_on_the_edges_of_two_rows_of_tilted_blocks() -> Result<()> {
    let mut s = Session::start_with("lines", 70.0, &[], true)?;
    s.wait_standing(1.0)?;
    // Operator steps onto the lines, checked and snapped by the planner, which gives each
    // its expected foothold: two on the start platform, then six on the edges, each foot
    // joining the other before the next one moves on, ending on two edges.
    let mut steps = Vec::new();
    for (x, z) in [(0.1, 0.0), (0.45, 0.06), (0.6, 0.06), (0.9, 0.06)] {
        for (side, y) in [("left", 0.125), ("right", -0.125)] {
            steps.push((side, x, y, z));
        }
    }
    let shown = plan_steps_and_commit(&s, "lines", &steps)?;
    let planned_lines = shown.matches(" line ").count();
    ensure!(
        planned_lines >= 6,
        "only {planned_lines} line steps planned"
    );

    let (landings, statuses) = walk_to_the_end(&mut s, 60.0, |_| false, |_| Ok(()))?;
    let mut best = 0;
    let mut run = 0;
    for l in &landings {
        run = if l.on_an_edge() { run + 1 } else { 0 };
        best = best.max(run);
        eprintln!(
            "{:.2} s {} foot: z {:.3} m, contact {:?}, on an edge: {}",
            l.time,
            ["left", "right"][l.foot],
            l.sole_z,
            l.contact,
            l.on_an_edge()
        );
    }
    ensure!(best >= 6, "only {best} consecutive steps on edges");

    // Metrics from CONTROLLER_STATUS, against the truth at the end of each exploration.
    let report = exploration_report(&statuses, &landings);
    ensure!(
        report.explored >= 6,
        "only {} explorations ended",
        report.explored
    );
    eprintln!(
        "{best} consecutive steps on edges; {} explorations, {:.2} s each at most; line offset \
         {:.1} mm, angle {:.1} deg at most; CoP tracking while exploring {:.1} cm RMS; CMP at \
         most {:.1} cm from the CoP",
        report.explored,
        report.max_time,
        report.max_offset * 1e3,
        report.max_angle,
        report.cop_rms * 1e2,
        report.cmp_cop_max * 1e2
    );
    report.ensure_line_goals()
}

/// Must-show (f): the left row's edges are published 2 cm to the left of where they are.
/// The planner plans onto the published edges; at the first left edge the foot rolls about
/// the real one, the controller moves its line there, steps the foot again with its ankle
/// over the edge, fits the line, and carries the correction to the rest of the row.
#[test]
fn a_line_two_centimetres_off_the_map_is_found_fitted_and_walked() -> Result<()> {
    let (mut s, _, plan) = walk_to_the_goal("lines-map-error")?;
    let planned = plan["plan"]["steps"]
        .as_array()
        .context("the saved plan has steps")?
        .clone();

    // Judged over the first eight landings on edges: the corrected one, its re-step and
    // six more along both rows (must-show (a)'s count). How often whole walks reach the
    // goal is the partial-footholds benchmark's `lines-map-error` row.
    let enough = |l: &[Landing]| l.iter().filter(|l| l.on_an_edge()).count() >= 8;
    let (landings, statuses) = walk_to_the_end(&mut s, 90.0, enough, |_| Ok(()))?;
    let on_edges = landings.iter().filter(|l| l.on_an_edge()).count();
    ensure!(on_edges >= 8, "only {on_edges} landings on edges");

    // The map error was there: the first left edge as planned against as touched.
    let first_left_line = planned
        .iter()
        .find(|st| st["side"] == 0 && st["expected_foothold"]["kind"] == foothold_t::KIND_LINE)
        .context("no left line step planned")?;
    let planned_line = world_line(
        &first_left_line["sole_pose"],
        &first_left_line["expected_foothold"]["vertices"],
    )?;
    let touched = landings
        .iter()
        .find(|l| l.foot == 0 && l.on_an_edge())
        .context("the left foot never landed on an edge")?;
    let true_line: Vec<[f64; 2]> = touched
        .contact
        .iter()
        .map(|v| touched.to_world(v))
        .collect();
    let (tc, _, _) = principal_line(&true_line).context("true contact is a line")?;
    let (pc, pd, _) = principal_line(&planned_line).context("planned foothold is a line")?;
    let map_error = ((tc[0] - pc[0]) * -pd[1] + (tc[1] - pc[1]) * pd[0]).abs();
    ensure!(
        map_error > 0.015,
        "the planned edge is only {:.1} mm off the true one",
        map_error * 1e3
    );

    // The estimate: every explored line within 1 cm and 5 deg of the true contact.
    let report = exploration_report(&statuses, &landings);
    let resteps = statuses.iter().map(|m| m.num_steps).max().unwrap_or(0) - planned.len() as i32;
    eprintln!(
        "map error {:.1} mm; {} explorations, {:.2} s each at most; line offset {:.1} mm, \
         angle {:.1} deg at most; {resteps} re-steps; {on_edges} landings on edges",
        map_error * 1e3,
        report.explored,
        report.max_time,
        report.max_offset * 1e3,
        report.max_angle,
    );
    ensure!(
        report.explored >= 5,
        "only {} explorations ended",
        report.explored
    );
    report.ensure_line_goals()?;
    ensure!(
        resteps >= 1,
        "the foot never stepped again onto the found edge"
    );
    Ok(())
}

/// Must-show (e): on `lines-unknown` the planner knows no terrain and expects the full sole
/// at every step, so the feet land on the blocks' edges unawares. Each foot is cut at the
/// edge it rolls about, rolls back about the same edge, and from then on stands on a
/// line; the line fit ends the exploration. Judged over the first two edges found (15 of
/// 15 runs, 9 of them beside two other sessions; 4 of 5 before swings off a found line
/// were made fast). How often the whole walk gets through is the benchmark's
/// `lines-unknown` row (about three runs in four until session 28, 8 of 8 in each of its
/// two sets).
#[test]
fn edges_nobody_knew_of_are_found_by_exploration() -> Result<()> {
    let (mut s, _, plan) = walk_to_the_goal("lines-unknown")?;
    let planned = plan["plan"]["steps"]
        .as_array()
        .context("the saved plan has steps")?;
    ensure!(
        planned
            .iter()
            .all(|st| st["expected_foothold"]["kind"] == foothold_t::KIND_UNKNOWN),
        "the plan expected some foothold"
    );

    // Count the explorations that end on a line, as the controller reports them.
    let lines_found = std::cell::Cell::new(0usize);
    let mut was = [foot_status_t::EXPLORE_NONE; 2];
    let count = |s: &mut Session| {
        if let Some(st) = &s.status {
            for (foot, f) in st.feet.iter().enumerate() {
                let done = f.exploration_phase == foot_status_t::EXPLORE_DONE;
                if done
                    && was[foot] != foot_status_t::EXPLORE_DONE
                    && f.current_foothold.kind == foothold_t::KIND_LINE
                {
                    lines_found.set(lines_found.get() + 1);
                }
                was[foot] = f.exploration_phase;
            }
        }
        Ok(())
    };
    let enough = |_: &[Landing]| lines_found.get() >= 2;
    let (landings, statuses) = walk_to_the_end(&mut s, 60.0, enough, count)?;
    let report = exploration_report(&statuses, &landings);
    eprintln!(
        "{} explorations, {} on edges found as lines in {:.2} s each at most; line offset \
         {:.1} mm, angle {:.1} deg at most",
        report.explored,
        report.lines_on_edges,
        report.max_line_time,
        report.max_offset * 1e3,
        report.max_angle,
    );
    ensure!(
        report.lines_on_edges >= 2,
        "only {} unknown edges were found as lines",
        report.lines_on_edges
    );
    // The issue's 1.5 s (the paper's 1 to 3 s): an edge cut and found by rocking takes
    // about 1.1 s; one never cut ends a round of the sole's 4 corners later, 1.45 s, as
    // a line fitted to the CoP. Until session 28 a right foot's crops were refused for
    // 1.2 s on later blocks (2.2 s in all).
    ensure!(
        report.max_line_time <= 1.5,
        "finding an edge took {:.2} s",
        report.max_line_time
    );
    ensure!(
        report.max_offset < 0.01,
        "line offset {:.1} mm",
        report.max_offset * 1e3
    );
    ensure!(
        report.max_angle < 5.0,
        "line angle {:.1} deg",
        report.max_angle
    );
    Ok(())
}

/// Must-show (d): on `lines`, in single support on an edge, a lateral push (150 N for
/// 0.15 s, or `FOOTHOLD_PUSH_N` and `FOOTHOLD_PUSH_S`); the robot recovers by lunging:
/// CONTROLLER_STATUS shows the desired CMP outside the support (the stance line) while it
/// does, and the walk goes on four more steps. Session 15 (lunging from the push, none
/// just after a landing on a line): 20 of 20 runs lunged and walked on; with lunging off
/// 3 of 4 fell and the fourth walked on without it. At 140 N 28 of 28 lunged and walked
/// on, but 4 of 4 did also with lunging off. Session 30, 0.042 s into the swing: 8 of 8
/// lunged, the ICP error peaking at 4.3 to 4.7 cm; 150 N for 0.15 s 14 of 14 (5.3 to
/// 6.0 cm), but 200 N for 0.15 s fell 2 of 2 and 250 N for 0.1 s 1 of 2. Session 32:
/// 0.1 s left the ICP error at 3.7 to 4.7 cm, about the 4 cm that starts a lunge
/// (`hinge_push_icp_error`), and 4 of 7 runs lunged (the rest walked on without); at
/// 0.15 s 4 of 4 lunged (4.9 to 5.9 cm).
#[test]
fn a_lateral_push_on_a_line_stance_is_recovered_by_lunging() -> Result<()> {
    let force: f64 = std::env::var("FOOTHOLD_PUSH_N").map_or(Ok(150.0), |v| v.parse())?;
    let duration: f64 = std::env::var("FOOTHOLD_PUSH_S").map_or(Ok(0.15), |v| v.parse())?;
    // Later in the 0.44 s swing the ICP error stays under the lunge threshold
    // (`hinge_push_icp_error`) until the landing, which alone recovers: at 0.15 s 2 of 4
    // runs lunged, at 0.2 s none of 4 (all 8 walked on).
    let delay: f64 = std::env::var("FOOTHOLD_PUSH_DELAY").map_or(Ok(0.04), |v| v.parse())?;
    let (mut s, _, _) = walk_to_the_goal("lines")?;

    // The sim pushes `delay` after a lift-off by its true contact, so the push lands at the
    // same phase of the swing however late this process reads the session (a push timed
    // from CONTROLLER_STATUS came late under the full suite's load, and then needed no
    // lunge). Armed in the swing of step 4 or later for the stance foot's next lift-off,
    // so the push comes in the next swing, with the foot now swinging on its new edge,
    // towards the side of the foot then swinging. Judged until four landings after the
    // push: the recovery, not the rest of the walk (the benchmark's `lines` row).
    let armed: std::cell::Cell<Option<usize>> = std::cell::Cell::new(None);
    let pushed: std::cell::Cell<Option<f64>> = std::cell::Cell::new(None);
    let recovered = |l: &[Landing]| {
        pushed
            .get()
            .is_some_and(|t| l.iter().filter(|l| l.time > t).count() >= 4)
    };
    let (landings, statuses) = walk_to_the_end(&mut s, 90.0, recovered, |s| {
        if pushed.get().is_none() {
            pushed.set(s.pushes.first().map(|span| span[0]));
        }
        let Some(st) = &s.status else { return Ok(()) };
        if armed.get().is_some() || st.state_name != "swing" || st.step_index < 4 {
            return Ok(());
        }
        let stance: Vec<usize> = (0..2).filter(|&k| st.feet[k].in_contact).collect();
        if let [k] = stance[..] {
            let towards_lifting_foot = if k == 0 { 1.0 } else { -1.0 };
            let push = [0.0, towards_lifting_foot * force, 0.0];
            s.push_after_lift_off(push, duration, k, delay)?;
            armed.set(Some(k));
        }
        Ok(())
    })?;
    let lifting = armed
        .get()
        .context("never in single support from step 4 on")?;
    let t_push = pushed
        .get()
        .context("armed, but no push in SIM_TRUTH: the foot never lifted off")?;
    let stance = 1 - lifting;
    // The push came in a swing of the armed foot, with the other foot on an explored edge.
    let at_push = statuses
        .iter()
        .find(|st| st.utime as f64 * 1e-6 >= t_push)
        .context("no CONTROLLER_STATUS at the push")?;
    let f = &at_push.feet[stance];
    ensure!(
        at_push.state_name == "swing"
            && f.in_contact
            && !at_push.feet[lifting].in_contact
            && f.current_foothold.kind == foothold_t::KIND_LINE
            && f.exploration_phase == foot_status_t::EXPLORE_DONE,
        "at the push ({t_push:.3} s) the controller was in `{}`, the stance foot's foothold \
         of kind {} (exploration phase {}): not single support on an explored edge",
        at_push.state_name,
        f.current_foothold.kind,
        f.exploration_phase
    );
    let swing_start = statuses
        .iter()
        .rev()
        .filter(|st| st.utime as f64 * 1e-6 <= t_push)
        .take_while(|st| st.state_name == "swing")
        .last()
        .map_or(t_push, |st| st.utime as f64 * 1e-6);
    let after = landings.iter().filter(|l| l.time > t_push).count();
    ensure!(after >= 4, "only {after} landings after the push");
    // The recovery in CONTROLLER_STATUS: lunging, the CMP outside the stance line.
    let mut outside_max: f64 = 0.0;
    let mut lunged = false;
    let mut icp_error_max: f64 = 0.0;
    for st in &statuses {
        let t = st.utime as f64 * 1e-6;
        if t >= t_push && t <= t_push + 1.0 && st.feet.iter().filter(|f| f.in_contact).count() == 1
        {
            let e = (st.icp[0] - st.icp_desired[0]).hypot(st.icp[1] - st.icp_desired[1]);
            icp_error_max = icp_error_max.max(e);
        }
        if t < t_push || t > t_push + 1.0 || !st.lunging {
            continue;
        }
        lunged = true;
        let f = &st.feet[stance];
        if st.feet[1 - stance].in_contact || !f.in_contact {
            continue;
        }
        let pose = foothold_tests::session::pose_from_msg(&f.sole_pose);
        let line: Vec<[f64; 2]> = f.current_foothold.vertices
            [..f.current_foothold.num_vertices as usize]
            .iter()
            .map(|v| {
                let w = pose * nalgebra::Point3::new(v[0], v[1], 0.0);
                [w.x, w.y]
            })
            .collect();
        outside_max = outside_max.max(distance_to_segment(st.cmp_desired, &line));
    }
    eprintln!(
        "push {force} N for {duration} s at {t_push:.3} s, {:.3} s into the swing, on the {} \
         stance: lunged {lunged}, \
         CMP up to {:.1} cm outside the stance line, ICP error up to {:.1} cm in single support \
         within 1 s",
        t_push - swing_start,
        ["left", "right"][stance],
        outside_max * 1e2,
        icp_error_max * 1e2
    );
    ensure!(lunged, "no lunging after the push");
    ensure!(
        outside_max > 0.01,
        "the desired CMP stayed within {:.1} cm of the stance line",
        outside_max * 1e2
    );
    Ok(())
}

/// Distance from `p` to the segment through `line`'s first and last points (a point when
/// it has one).
fn distance_to_segment(p: [f64; 2], line: &[[f64; 2]]) -> f64 {
    let (Some(a), Some(b)) = (line.first(), line.last()) else {
        return f64::INFINITY;
    };
    let ab = [b[0] - a[0], b[1] - a[1]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * ab[0]).hypot(p[1] - a[1] - t * ab[1])
}

/// Must-show (c): `point`, the left foot on 2 x 2 cm posts, the right on a flat strip:
/// the planner's plan to the goal alternates posts and full footholds. Judged over the
/// post section: three landings on posts (SIM_TRUTH's contact) with a full-foothold step
/// between each and one after the third (six steps), without a fall, each post explored
/// within 1.5 s and its foothold's area within 2 cm² of the true contact's (the hull of
/// it over the stance), and the pelvis never tipped more than 25° from upright; the rest
/// of the walk to the goal, on the end platform, is the benchmark's `point` row. Until
/// session 18 the pelvis tipped about 40° in every swing off a post (its roll and pitch
/// weights were a tenth on a point stance, as on a line), which pulled the stance knee
/// to its 0 rad limit; in about one run in eight the next swing left with that knee
/// locked and the foot caught the second post's edge (63 of 74 runs passed in session
/// 17). With the pelvis's weight kept on a point stance it tips about 20°.
#[test]
fn walks_on_two_centimetre_posts_alternating_with_full_footholds() -> Result<()> {
    let (mut s, _, plan) = walk_to_the_goal("point")?;
    let planned_points = plan["plan"]["steps"]
        .as_array()
        .context("the saved plan has steps")?
        .iter()
        .filter(|st| st["expected_foothold"]["kind"] == foothold_t::KIND_POINT)
        .count();
    ensure!(
        planned_points >= 3,
        "only {planned_points} point steps planned"
    );

    let through_the_posts = |l: &[Landing]| {
        let posts = posts_landed_on(l);
        posts.len() >= 3 && l.iter().any(|r| r.foot == 1 && r.time > posts[2].time)
    };
    let mut max_pelvis_tilt = 0.0f64;
    let (landings, statuses) = walk_to_the_end(&mut s, 70.0, through_the_posts, |s| {
        if let Some(truth) = &s.truth {
            max_pelvis_tilt = max_pelvis_tilt.max(tilt_from_upright(&truth.pelvis_pose));
        }
        Ok(())
    })?;
    for l in &landings {
        eprintln!(
            "{:.2} s {} foot at ({:.2}, {:.2}): contact {:?}, on a post: {}",
            l.time,
            ["left", "right"][l.foot],
            l.position[0],
            l.position[1],
            l.contact,
            l.on_a_post()
        );
    }
    let posts = posts_landed_on(&landings);
    let on_posts = posts.len();
    // right-foot landings between the first post and the last, and after the last
    let beside = |after: f64, before: f64| {
        landings
            .iter()
            .filter(|l| l.foot == 1 && l.time > after && l.time < before)
            .count()
    };
    ensure!(on_posts >= 3, "only {on_posts} landings on posts");
    let between = beside(posts[0].time, posts[on_posts - 1].time);
    ensure!(
        between + 1 >= on_posts,
        "only {between} full-foothold steps between {on_posts} posts"
    );
    ensure!(
        beside(posts[on_posts - 1].time, f64::INFINITY) >= 1,
        "no full-foothold step after the last post"
    );
    let report = exploration_report(&statuses, &landings);
    eprintln!(
        "{on_posts} steps on posts, {between} between them; {} explorations, {:.2} s each at \
         most; {} on posts, their area within {:.2} cm2 of the true contact's; CMP at most \
         {:.1} cm from the CoP",
        report.explored,
        report.max_time,
        report.points_on_posts,
        report.max_point_area_error * 1e4,
        report.cmp_cop_max * 1e2
    );
    // the issue's goals: exploration within 1.5 s, the foothold's area within 2 cm²
    ensure!(
        report.points_on_posts >= 3,
        "only {} posts explored",
        report.points_on_posts
    );
    ensure!(
        report.max_time <= 1.5,
        "exploration took {:.2} s",
        report.max_time
    );
    ensure!(
        report.max_point_area_error <= 2e-4,
        "a post's foothold area {:.2} cm2 off the true contact's",
        report.max_point_area_error * 1e4
    );
    // the rim of the pit under the first step: the sole's heel, sides and the pit's edge
    eprintln!(
        "{} partial footholds explored, their area within {:.2} cm2 of the true contact's",
        report.partials,
        report.max_partial_area_error * 1e4
    );
    ensure!(report.partials >= 1, "no partial foothold explored");
    ensure!(
        report.max_partial_area_error <= 2e-4,
        "a partial foothold's area {:.2} cm2 off the true contact's",
        report.max_partial_area_error * 1e4
    );
    eprintln!(
        "pelvis at most {:.1}° from upright",
        max_pelvis_tilt.to_degrees()
    );
    ensure!(
        max_pelvis_tilt <= 25f64.to_radians(),
        "the pelvis tipped {:.1}° from upright",
        max_pelvis_tilt.to_degrees()
    );
    Ok(())
}

/// Angle between a frame's z axis and the world's [rad].
fn tilt_from_upright(pose: &bot_core::position_3d_t) -> f64 {
    let up = nalgebra::Vector3::z();
    (foothold_tests::session::pose_from_msg(pose).rotation * up).angle(&up)
}

/// The left foot's landings on posts, a re-step onto the same post (within 10 cm)
/// counted once.
fn posts_landed_on(landings: &[Landing]) -> Vec<&Landing> {
    let mut posts: Vec<&Landing> = Vec::new();
    for l in landings.iter().filter(|l| l.foot == 0 && l.on_a_post()) {
        let same = |p: &&Landing| (p.position[0] - l.position[0]).abs() < 0.1;
        if !posts.iter().any(same) {
            posts.push(l);
        }
    }
    posts
}

/// Operator steps (side, x, y, z; yaw 0), checked and snapped by the planner, then
/// committed: what `foothold plan` showed.
fn plan_steps_and_commit(
    s: &Session,
    name: &str,
    steps: &[(&str, f64, f64, f64)],
) -> Result<String> {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("foothold-{name}-steps-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let json: Vec<String> = steps
        .iter()
        .map(|(side, x, y, z)| {
            format!(r#"{{"side": "{side}", "x": {x}, "y": {y}, "z": {z}, "yaw": 0}}"#)
        })
        .collect();
    let steps_file = dir.join("steps.json");
    std::fs::write(&steps_file, format!("[{}]", json.join(",")))?;
    let plan_file = dir.join("plan.json");
    let plan_arg = plan_file.to_str().context("temp path is UTF-8")?;
    let shown = s.operator(&[
        "plan",
        "--steps",
        steps_file.to_str().context("temp path is UTF-8")?,
        "--save",
        plan_arg,
    ])?;
    eprintln!("{shown}");
    ensure!(shown.contains("ok"), "plan not ok:\n{shown}");
    s.operator(&["commit", plan_arg])?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(shown)
}

/// Start a session on the embedded scenario `name` with the planner, plan to its goal and
/// commit the plan: the session, the goal and the plan as the operator tool saved it.
fn walk_to_the_goal(name: &str) -> Result<(Session, scenario::Goal, serde_json::Value)> {
    let goal = scenario::embedded(name)?
        .goal
        .with_context(|| format!("{name} has a goal"))?;
    let mut s = Session::start_with(name, 100.0, &[], true)?;
    s.wait_standing(1.0)?;
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("foothold-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let plan_file = dir.join("plan.json");
    let plan_arg = plan_file.to_str().context("temp path is UTF-8")?;
    let shown = s.operator(&[
        "plan",
        "--goal",
        &format!("{},{},{}", goal.x, goal.y, goal.yaw),
        "--save",
        plan_arg,
    ])?;
    eprintln!("{shown}");
    ensure!(shown.contains("ok"), "plan not ok:\n{shown}");
    let plan = serde_json::from_str(&std::fs::read_to_string(&plan_file)?)?;
    s.operator(&["commit", plan_arg])?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok((s, goal, plan))
}

/// A foothold's vertices (sole frame, JSON) in world x, y, from a plan step's sole pose.
fn world_line(pose: &serde_json::Value, vertices: &serde_json::Value) -> Result<Vec<[f64; 2]>> {
    let num = |v: &serde_json::Value| v.as_f64().context("a number");
    let t = &pose["translation"];
    let q = &pose["rotation"];
    let yaw = 2.0 * num(&q["z"])?.atan2(num(&q["w"])?);
    let (sin, cos) = yaw.sin_cos();
    let (x, y) = (num(&t["x"])?, num(&t["y"])?);
    vertices
        .as_array()
        .context("vertices")?
        .iter()
        .map(|v| {
            let (a, b) = (num(&v[0])?, num(&v[1])?);
            Ok([x + cos * a - sin * b, y + sin * a + cos * b])
        })
        .collect()
}

/// Follow a committed walk until the robot stands again with nothing left to explore, or
/// `enough` says so of the landings (at most `timeout` s of sim time): its landings from
/// SIM_TRUTH and every CONTROLLER_STATUS.
/// A landing is a foot loaded after being unloaded; its contact polygon is taken 0.3 s
/// later (after the touchdown transient). Fails on a fall.
fn walk_to_the_end(
    s: &mut Session,
    timeout: f64,
    enough: impl Fn(&[Landing]) -> bool,
    mut each: impl FnMut(&mut Session) -> Result<()>,
) -> Result<(Vec<Landing>, Vec<controller_status_t>)> {
    s.keep_statuses = true;
    let mut landings: Vec<Landing> = Vec::new();
    let mut unloaded = [false; 2];
    let mut pending: [Option<f64>; 2] = [None; 2];
    let mut walked = false;
    let t_end = s.time() + timeout;
    while s.time() < t_end {
        let t_chunk = s.time() + 0.5;
        s.run_until(t_chunk, |s| {
            let Some(truth) = &s.truth else {
                return Ok(());
            };
            let t = truth.utime as f64 * 1e-6;
            for foot in 0..2 {
                let f = &truth.feet[foot];
                if f.normal_force < 20.0 {
                    unloaded[foot] = true;
                    pending[foot] = None;
                } else if unloaded[foot] && f.normal_force > 150.0 {
                    unloaded[foot] = false;
                    pending[foot] = Some(t);
                }
                // a re-load of a foot that has not moved is not a new landing
                let moved = |l: &Landing| {
                    let p = &f.sole_pose.translation;
                    (l.position[0] - p.x).hypot(l.position[1] - p.y) > 0.01
                };
                if pending[foot].is_some_and(|t0| t - t0 > 0.3) {
                    pending[foot] = None;
                    if landings
                        .iter()
                        .rev()
                        .find(|l| l.foot == foot)
                        .is_none_or(moved)
                    {
                        let p = &f.sole_pose;
                        landings.push(Landing {
                            foot,
                            time: t,
                            position: [p.translation.x, p.translation.y],
                            sole_z: p.translation.z,
                            yaw: foothold_tests::session::yaw(
                                &foothold_tests::session::pose_from_msg(p),
                            ),
                            contact: f.vertices[..f.num_vertices as usize].to_vec(),
                            support: Vec::new(),
                        });
                    }
                }
                if f.normal_force > 150.0 {
                    if let Some(l) = landings.iter_mut().rev().find(|l| l.foot == foot) {
                        if !moved(l) {
                            l.support
                                .extend_from_slice(&f.vertices[..f.num_vertices as usize]);
                            l.support = convex_hull(&l.support);
                        }
                    }
                }
            }
            ensure!(
                !s.fell,
                "the robot fell at {t:.2} s after {} landings",
                landings.len()
            );
            each(s)
        })?;
        if enough(&landings) {
            return Ok((landings, std::mem::take(&mut s.statuses)));
        }
        if let Some(st) = &s.status {
            walked |= st.step_index >= 0;
            let exploring = st.feet.iter().any(|f| {
                f.exploration_phase == foot_status_t::EXPLORE_WAITING
                    || f.exploration_phase == foot_status_t::EXPLORE_RUNNING
            });
            if walked && st.state_name == "standing" && !exploring {
                break;
            }
        }
    }
    let st = s.status.clone().context("no status")?;
    ensure!(
        st.state_name == "standing",
        "not standing at the end: {}",
        st.state_name
    );
    Ok((landings, std::mem::take(&mut s.statuses)))
}

struct ExplorationReport {
    explored: usize,
    /// Explorations that ended on a line where the foot had landed on an edge, and the
    /// longest of them [s].
    lines_on_edges: usize,
    max_line_time: f64,
    max_time: f64,
    max_offset: f64,
    max_angle: f64,
    /// Explorations that ended on a point where the foot had landed on a post, and the
    /// largest difference between the detected area and the true contact's [m²].
    points_on_posts: usize,
    max_point_area_error: f64,
    /// Explorations that ended on a partial foothold, and the same largest difference.
    partials: usize,
    max_partial_area_error: f64,
    cop_rms: f64,
    cmp_cop_max: f64,
}

impl ExplorationReport {
    /// The issue's goals for lines: each exploration within 1.5 s (the paper's take 1 to
    /// 3 s), the fitted line within 1 cm and 5° of the true contact.
    fn ensure_line_goals(&self) -> Result<()> {
        ensure!(
            self.max_time <= 1.5,
            "exploration took {:.2} s",
            self.max_time
        );
        ensure!(
            self.max_offset < 0.01,
            "line offset {:.1} mm",
            self.max_offset * 1e3
        );
        ensure!(self.max_angle < 5.0, "line angle {:.1} deg", self.max_angle);
        Ok(())
    }
}

/// Each exploration's time and its fitted line against the true contact of the landing
/// it explored; the CoP tracking while exploring; how far the CMP left the CoP.
fn exploration_report(statuses: &[controller_status_t], landings: &[Landing]) -> ExplorationReport {
    let mut r = ExplorationReport {
        explored: 0,
        lines_on_edges: 0,
        max_line_time: 0.0,
        max_time: 0.0,
        max_offset: 0.0,
        max_angle: 0.0,
        points_on_posts: 0,
        max_point_area_error: 0.0,
        partials: 0,
        max_partial_area_error: 0.0,
        cop_rms: 0.0,
        cmp_cop_max: 0.0,
    };
    let (mut sum, mut count) = (0.0, 0usize);
    let mut was = [foot_status_t::EXPLORE_NONE; 2];
    for st in statuses {
        let t = st.utime as f64 * 1e-6;
        // the CoP means something only with the feet loaded
        if st.feet.iter().map(|f| f.fz).sum::<f64>() > 100.0 {
            r.cmp_cop_max = r
                .cmp_cop_max
                .max((st.cmp_desired[0] - st.cop[0]).hypot(st.cmp_desired[1] - st.cop[1]));
        }
        for (foot, f) in st.feet.iter().enumerate() {
            if f.exploration_phase == foot_status_t::EXPLORE_RUNNING && f.fz > 50.0 {
                sum +=
                    (f.cop[0] - f.cop_desired[0]).powi(2) + (f.cop[1] - f.cop_desired[1]).powi(2);
                count += 1;
            }
            let done = f.exploration_phase == foot_status_t::EXPLORE_DONE;
            if done && was[foot] != foot_status_t::EXPLORE_DONE {
                r.explored += 1;
                r.max_time = r.max_time.max(f.exploration_time);
                // the landing of this foot just before the end of the exploration
                let truth = landings.iter().rfind(|l| l.foot == foot && l.time <= t);
                let detected = &f.current_foothold;
                let area_error = |l: &Landing| {
                    let hull = convex_hull(&detected.vertices[..detected.num_vertices as usize]);
                    (area(&hull) - area(&l.support)).abs()
                };
                if let (Some(l), true) = (truth, detected.kind == foothold_t::KIND_POINT) {
                    if l.on_a_post() {
                        r.points_on_posts += 1;
                        r.max_point_area_error = r.max_point_area_error.max(area_error(l));
                    }
                }
                if let (Some(l), true) = (truth, detected.kind == foothold_t::KIND_PARTIAL) {
                    r.partials += 1;
                    r.max_partial_area_error = r.max_partial_area_error.max(area_error(l));
                }
                if let (Some(l), true) = (truth, detected.kind == foothold_t::KIND_LINE) {
                    if l.on_an_edge() {
                        r.lines_on_edges += 1;
                        r.max_line_time = r.max_line_time.max(f.exploration_time);
                    }
                    if let (Some((dc, dd, _)), Some((tc, td, _))) = (
                        principal_line(&detected.vertices[..detected.num_vertices as usize]),
                        principal_line(&l.contact),
                    ) {
                        let offset = ((tc[0] - dc[0]) * -dd[1] + (tc[1] - dc[1]) * dd[0]).abs();
                        let angle = (dd[0] * td[0] + dd[1] * td[1]).abs().min(1.0).acos();
                        r.max_offset = r.max_offset.max(offset);
                        r.max_angle = r.max_angle.max(angle.to_degrees());
                    }
                }
            }
            was[foot] = f.exploration_phase;
        }
    }
    r.cop_rms = if count > 0 {
        (sum / count as f64).sqrt()
    } else {
        f64::NAN
    };
    r
}
