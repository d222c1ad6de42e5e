//! foothold operator tools: one CLI (`foothold`) to run a session, watch
//! LCM traffic, plan and commit footsteps, push the robot, and record and
//! plot logs. The binary is a thin layer over these modules; each keeps its
//! state apart from its drawing so tests drive it without a terminal.

pub mod bus;
pub mod cli;
pub mod geometry;
pub mod log;
pub mod operator;
pub mod plot;
pub mod run;
pub mod session;
pub mod spy;
pub mod stand_in;
pub mod summary;
pub mod types;
pub mod util;
pub mod walk;
