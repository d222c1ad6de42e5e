//! Building scenarios in code: defaults first, then a few named overrides,
//! then one `build` that validates.

use crate::file::{validate, ScenarioError};
use crate::model::{
    tilted_block_pose, FootholdPrior, Goal, MapError, PlanHints, Push, RobotStart, Scenario,
    SensorNoise,
};
use crate::terrain::{ObjectKind, TerrainObject};

/// A standard cinder block: 0.40 x 0.20 x 0.15 m.
pub const CINDER_BLOCK: [f64; 3] = [0.40, 0.20, 0.15];
/// The top of a post for point footholds: 2 x 2 cm.
pub const POST_TOP: [f64; 2] = [0.02, 0.02];

/// Builder for [`Scenario`].
#[derive(Debug, Clone)]
pub struct ScenarioBuilder {
    s: Scenario,
}

impl Scenario {
    /// Starts a scenario with every default: no terrain, the robot at the
    /// origin, no goal, default sensor noise, no pushes, 30 s.
    pub fn builder(name: &str) -> ScenarioBuilder {
        ScenarioBuilder {
            s: Scenario {
                name: name.to_string(),
                description: String::new(),
                seed: 0,
                time_limit: 30.0,
                robot: RobotStart::default(),
                goal: None,
                sensors: SensorNoise::default(),
                pushes: Vec::new(),
                map_errors: Vec::new(),
                plan: PlanHints::default(),
                terrain: Vec::new(),
            },
        }
    }
}

impl ScenarioBuilder {
    pub fn description(mut self, d: &str) -> Self {
        self.s.description = d.to_string();
        self
    }

    pub fn seed(mut self, seed: u64) -> Self {
        self.s.seed = seed;
        self
    }

    pub fn time_limit(mut self, t: f64) -> Self {
        self.s.time_limit = t;
        self
    }

    /// The start mid-feet frame.
    pub fn start(mut self, x: f64, y: f64, yaw: f64) -> Self {
        self.s.robot.mid_feet = [x, y, yaw];
        self
    }

    pub fn robot(mut self, r: RobotStart) -> Self {
        self.s.robot = r;
        self
    }

    pub fn goal(mut self, x: f64, y: f64, yaw: f64) -> Self {
        self.s.goal = Some(Goal { x, y, yaw });
        self
    }

    pub fn sensors(mut self, n: SensorNoise) -> Self {
        self.s.sensors = n;
        self
    }

    pub fn push(
        mut self,
        time: f64,
        body: &str,
        force: [f64; 3],
        point: [f64; 3],
        duration: f64,
    ) -> Self {
        self.s.pushes.push(Push {
            time,
            body: body.to_string(),
            force,
            point,
            duration,
        });
        self
    }

    /// Publishes the named objects shifted by `offset` in the map.
    pub fn map_offset(mut self, objects: &[&str], offset: [f64; 3]) -> Self {
        self.s.map_errors.push(MapError {
            objects: objects.iter().map(|s| s.to_string()).collect(),
            offset,
            rpy: [0.0; 3],
            remove: false,
        });
        self
    }

    pub fn map_error(mut self, e: MapError) -> Self {
        self.s.map_errors.push(e);
        self
    }

    pub fn footholds(mut self, prior: FootholdPrior) -> Self {
        self.s.plan.footholds = prior;
        self
    }

    pub fn expected_steps(mut self, n: u32) -> Self {
        self.s.plan.expected_steps = n;
        self
    }

    /// Any terrain object.
    pub fn object(mut self, o: TerrainObject) -> Self {
        self.s.terrain.push(o);
        self
    }

    /// Flat ground whose top is at `top_z`, 40 x 40 m.
    pub fn ground(self, top_z: f64) -> Self {
        self.object(TerrainObject {
            name: "ground".into(),
            kind: ObjectKind::Ground,
            center: [0.0, 0.0, top_z - 0.5],
            rpy: [0.0; 3],
            size: [40.0, 40.0, 1.0],
        })
    }

    /// A flat axis-aligned platform with its top at `top_z`, 0.5 m deep.
    pub fn platform(self, name: &str, x: [f64; 2], y: [f64; 2], top_z: f64) -> Self {
        self.object(TerrainObject {
            name: name.into(),
            kind: ObjectKind::Box,
            center: [0.5 * (x[0] + x[1]), 0.5 * (y[0] + y[1]), top_z - 0.25],
            rpy: [0.0; 3],
            size: [x[1] - x[0], y[1] - y[0], 0.5],
        })
    }

    /// A cinder block tilted 45° about its long axis, its top edge through
    /// `edge_mid` along `yaw`: a line foothold. `tilt_sign` picks which way
    /// it leans (mirror the two rows).
    pub fn line_block(self, name: &str, edge_mid: [f64; 3], yaw: f64, tilt_sign: f64) -> Self {
        let tilt = tilt_sign.signum() * std::f64::consts::FRAC_PI_4;
        let pose = tilted_block_pose(edge_mid, yaw, tilt, CINDER_BLOCK);
        self.object(TerrainObject::from_pose(
            name,
            ObjectKind::Block,
            &pose,
            CINDER_BLOCK,
        ))
    }

    /// A post with a 2 x 2 cm top at `top` (world), 0.5 m tall.
    pub fn post(self, name: &str, top: [f64; 3]) -> Self {
        self.object(TerrainObject {
            name: name.into(),
            kind: ObjectKind::Post,
            center: [top[0], top[1], top[2] - 0.25],
            rpy: [0.0; 3],
            size: [POST_TOP[0], POST_TOP[1], 0.5],
        })
    }

    /// Validates and returns the scenario.
    pub fn build(self) -> Result<Scenario, ScenarioError> {
        validate(&self.s).map_err(|(field, message)| ScenarioError::Invalid {
            origin: Some(format!("scenario `{}`", self.s.name)),
            field,
            line: None,
            message,
        })?;
        Ok(self.s)
    }
}
