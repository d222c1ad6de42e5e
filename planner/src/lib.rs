//! Footstep planner with foothold expectations (DESIGN §7, issue 8).
//!
//! Weighted A* over flat sole poses (x, y, yaw), each snapped onto the
//! terrain under the sole. Every step carries the foothold it expects (the
//! sole polygon intersected with the terrain surface within a height
//! tolerance: full, partial, line or point, with a confidence), swing and
//! transfer times (faster swings off poor stances), a swing height and an
//! explore flag. Operator steps can be checked and snapped instead.
//!
//! The core is [`plan()`]: pure, no sockets. [`io`] declares the process's
//! channels and converts messages; the `planner` binary wires them to LCM.
//!
//! ```
//! let s = scenario::embedded("flat").unwrap();
//! let request = planner::request_for_scenario(&s, 1).unwrap();
//! let p = planner::plan(&request, &s.geometry(), &planner::PlannerParameters::default());
//! assert_eq!(p.status, planner::PlanStatus::Ok, "{}", p.reason);
//! ```

pub mod foothold_expectation;
pub mod footstep_search;
pub mod io;
pub mod line_alignment;
pub mod parameters;
pub mod plan;
pub mod step_reach;
pub mod step_timing;
pub mod types;

pub use parameters::{ParameterError, PlannerParameters};
pub use plan::plan;
pub use types::{
    FootPose, Foothold, FootholdPrior, OperatorStep, Plan, PlanRequest, PlanStatus, PlannedStep,
    Side, Task,
};

/// The goal request a scenario implies: its start feet (on the terrain),
/// its goal, and its foothold prior. None when it has no goal.
pub fn request_for_scenario(s: &scenario::Scenario, request_id: i64) -> Option<PlanRequest> {
    let g = s.goal?;
    let feet = s.start_feet();
    let pose = |i: usize| {
        let t = feet[i].translation.vector;
        let (_, _, yaw) = feet[i].rotation.euler_angles();
        FootPose::new(t.x, t.y, t.z, yaw)
    };
    Some(PlanRequest {
        request_id,
        start_feet: [pose(0), pose(1)],
        first_side: None,
        task: Task::Goal {
            x: g.x,
            y: g.y,
            yaw: g.yaw,
        },
        foothold_prior: match s.plan.footholds {
            scenario::FootholdPrior::Map => FootholdPrior::Terrain,
            scenario::FootholdPrior::Unknown => FootholdPrior::Unknown,
        },
    })
}
