//! Scenarios for foothold: the terrain, the robot's start, the goal, sensor
//! noise, scheduled pushes, the error put into the published terrain map and
//! the time limit, read from TOML files or taken from the embedded set; plus
//! the terrain geometry the sim, the planner and the tests share (convex
//! boxes, height queries, the support region of a flat sole).
//!
//! ```
//! let s = scenario::embedded("lines").unwrap();
//! let terrain = s.geometry();
//! let [left, _right] = s.start_feet();
//! assert!(terrain.height_at(left.translation.x, left.translation.y).is_some());
//! ```

pub mod builder;
pub mod embedded;
pub mod file;
pub mod model;
pub mod polygon;
pub mod support_region;
pub mod terrain;
#[cfg(feature = "lcm")]
pub mod terrain_map;

pub use builder::ScenarioBuilder;
pub use embedded::{embedded, load, names};
pub use file::{from_file, from_toml_str, to_toml_string, ScenarioError};
pub use model::{
    Channel, FootholdPrior, Goal, MapError, PlanHints, Push, RobotStart, Scenario, SensorNoise,
};
pub use support_region::{
    highest_near, support_confidence, support_region, support_region_at, FootholdKind, SolePose2,
    SoleShape, SupportPiece, SupportRegion, SupportScratch, SupportSettings,
};
pub use terrain::{ObjectKind, TerrainBox, TerrainGeometry, TerrainObject};
