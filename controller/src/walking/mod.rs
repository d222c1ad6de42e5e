//! Walking: swing trajectories and (later) the walking state machine.

pub mod swing;

pub use swing::{SwingSample, SwingTrajectory};
