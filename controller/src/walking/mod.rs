//! Walking: footsteps, swing trajectories and the walking state machine.

pub mod footstep;
pub mod plan_check;
pub mod state_machine;
pub mod swing;

pub use footstep::{FootholdKind, Footstep, Side};
pub use plan_check::{check_plan, PlanCheckSettings, PlanRejection};
pub use state_machine::{FootSense, Phase, Walking, WalkingOutput, WalkingSettings};
pub use swing::{SwingSample, SwingTrajectory};
