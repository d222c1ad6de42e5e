//! controller: the momentum-based whole-body QP controller of paper §II-IV.
//!
//! - `wbc`: the QP (decision variables v̇ and ρ), its clarabel solve paths and inverse dynamics;
//! - `balance`: the ICP plan through the footholds and the CMP feedback law;
//! - `walking`: footsteps, plan checks, swing trajectories and the walking state machine;
//! - `foothold`: exploration, rotation detection, crops, CoP hull and line fit;
//! - `polygon`: fixed-capacity convex polygons for all of the above;
//! - `tick_stats`: the allocation-free tick-time histogram behind the exit summary.

pub mod balance;
pub mod core;
pub mod foothold;
pub mod io;
pub mod messages;
pub mod polygon;
pub mod robot_state;
pub mod sole;
pub mod tick_stats;
pub mod walking;
pub mod wbc;
pub mod whole_body;
