//! What the planner takes and gives, in plain Rust (the LCM messages are
//! converted in `io`).

use scenario::polygon::Point2;
use scenario::FootholdKind;

/// Which foot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// +1 for left, -1 for right: the sign of this foot's lateral offset
    /// from the mid-feet frame.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    /// Index into [left, right] arrays and `footstep_t.LEFT/RIGHT`.
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }

    pub fn from_index(i: i8) -> Option<Side> {
        match i {
            0 => Some(Side::Left),
            1 => Some(Side::Right),
            _ => None,
        }
    }
}

/// A flat sole pose in world: the sole frame origin and its yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootPose {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub yaw: f64,
}

impl FootPose {
    pub fn new(x: f64, y: f64, z: f64, yaw: f64) -> Self {
        FootPose { x, y, z, yaw }
    }

    pub fn plane(&self) -> scenario::SolePose2 {
        scenario::SolePose2::new(self.x, self.y, self.yaw)
    }

    /// This pose moved by (dx, dy) in its own frame and turned by dyaw.
    pub fn offset(&self, dx: f64, dy: f64, dyaw: f64) -> FootPose {
        let (s, c) = self.yaw.sin_cos();
        FootPose::new(
            self.x + c * dx - s * dy,
            self.y + s * dx + c * dy,
            self.z,
            wrap_angle(self.yaw + dyaw),
        )
    }

    /// `other` expressed in this pose's frame: (dx, dy, dyaw).
    pub fn relative(&self, other: &FootPose) -> (f64, f64, f64) {
        let (s, c) = self.yaw.sin_cos();
        let dx = other.x - self.x;
        let dy = other.y - self.y;
        (
            c * dx + s * dy,
            -s * dx + c * dy,
            wrap_angle(other.yaw - self.yaw),
        )
    }

    pub fn distance_xy(&self, other: &FootPose) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite() && self.yaw.is_finite()
    }
}

/// Angle in (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

/// The foothold a step is expected to get, in its sole frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Foothold {
    pub kind: FootholdKind,
    /// 0..1
    pub confidence: f64,
    /// Counter-clockwise polygon; a line is its two end points.
    pub vertices_sole: Vec<Point2>,
}

/// One step of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedStep {
    pub side: Side,
    pub pose: FootPose,
    /// [s]
    pub swing_time: f64,
    /// [s]
    pub transfer_time: f64,
    /// [m]
    pub swing_height: f64,
    pub foothold: Foothold,
    pub explore: bool,
    pub feasible: bool,
    /// Why the step is infeasible (empty when feasible).
    pub reason: String,
}

/// The outcome of a planning request (matches `footstep_plan_t.STATUS_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanStatus {
    Ok,
    /// The search stopped at `max_steps`; the plan is the best partial one.
    Partial,
    /// No sequence of steps reaches the goal; the plan is the best partial one.
    NoPath,
    GoalOffTerrain,
    StartOffTerrain,
    BadParameters,
    /// The time budget ran out; the plan is the best partial one.
    Timeout,
    /// Some operator steps are infeasible (each says why).
    InfeasibleSteps,
    BadRequest,
}

impl PlanStatus {
    pub fn code(self) -> i8 {
        match self {
            PlanStatus::Ok => 0,
            PlanStatus::Partial => 1,
            PlanStatus::NoPath => 2,
            PlanStatus::GoalOffTerrain => 3,
            PlanStatus::StartOffTerrain => 4,
            PlanStatus::BadParameters => 5,
            PlanStatus::Timeout => 6,
            PlanStatus::InfeasibleSteps => 7,
            PlanStatus::BadRequest => 8,
        }
    }
}

/// A planner answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub status: PlanStatus,
    pub reason: String,
    /// [left, right] as the plan starts.
    pub start_feet: [FootPose; 2],
    pub steps: Vec<PlannedStep>,
    /// [s]
    pub planning_time: f64,
    pub cost: f64,
    /// Search nodes expanded.
    pub expansions: usize,
}

impl Plan {
    pub fn failure(
        status: PlanStatus,
        reason: impl Into<String>,
        start_feet: [FootPose; 2],
    ) -> Plan {
        Plan {
            status,
            reason: reason.into(),
            start_feet,
            steps: Vec::new(),
            planning_time: 0.0,
            cost: 0.0,
            expansions: 0,
        }
    }
}

/// One step given by the operator, to be checked and snapped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatorStep {
    pub side: Side,
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

/// What to plan.
#[derive(Debug, Clone, PartialEq)]
pub enum Task {
    /// Walk the mid-feet frame to (x, y, yaw).
    Goal { x: f64, y: f64, yaw: f64 },
    /// Check and snap these steps.
    CheckSteps(Vec<OperatorStep>),
}

/// Whether expected footholds come from the terrain or are left unknown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FootholdPrior {
    #[default]
    Terrain,
    /// Every step expects the full sole with kind UNKNOWN and explores.
    Unknown,
}

/// A planning request.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    pub request_id: i64,
    /// [left, right]
    pub start_feet: [FootPose; 2],
    /// The side of the first step, or let the planner choose.
    pub first_side: Option<Side>,
    pub task: Task,
    pub foothold_prior: FootholdPrior,
}
