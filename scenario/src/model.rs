//! The scenario description: what the sim builds and what the planner and
//! the tests are told. Every section has defaults, so a file only names
//! what differs (DESIGN §6, issue 4 item 2).

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::support_region::SolePose2;
use crate::terrain::{ObjectKind, TerrainBox, TerrainGeometry, TerrainObject};

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Seeds the sensor noise (and, for generated terrain, the layout).
    #[serde(default)]
    pub seed: u64,
    /// A run stops after this much sim time [s].
    #[serde(default = "default_time_limit")]
    pub time_limit: f64,
    #[serde(default)]
    pub robot: RobotStart,
    /// Goal of the mid-feet frame, or none (stand / push tests).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<Goal>,
    #[serde(default)]
    pub sensors: SensorNoise,
    #[serde(default, rename = "push", skip_serializing_if = "Vec::is_empty")]
    pub pushes: Vec<Push>,
    #[serde(default, rename = "map_error", skip_serializing_if = "Vec::is_empty")]
    pub map_errors: Vec<MapError>,
    #[serde(default)]
    pub plan: PlanHints,
    #[serde(default, rename = "terrain")]
    pub terrain: Vec<TerrainObject>,
}

fn default_time_limit() -> f64 {
    30.0
}

/// Where and how the robot starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotStart {
    /// The mid-feet frame: x, y [m] and yaw [rad].
    pub mid_feet: [f64; 3],
    /// Distance between the two sole frame origins [m]. Atlas' hips are
    /// 0.223 m apart, so this stands with zero hip roll.
    pub stance_width: f64,
    /// Pelvis link origin above the sole plane [m] (0.93 with slightly bent knees).
    pub pelvis_height: f64,
    /// Sole plane height; if absent, the terrain height under each foot.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sole_z: Option<f64>,
    /// Joint angles of the standing pose that differ from zero [rad].
    pub joints: BTreeMap<String, f64>,
}

impl Default for RobotStart {
    fn default() -> Self {
        let mut joints = BTreeMap::new();
        for side in ["l", "r"] {
            joints.insert(format!("{side}_leg_hpy"), -0.15);
            joints.insert(format!("{side}_leg_kny"), 0.3);
            joints.insert(format!("{side}_leg_aky"), -0.15);
        }
        joints.insert("l_arm_shx".into(), -1.3);
        joints.insert("r_arm_shx".into(), 1.3);
        RobotStart {
            mid_feet: [0.0, 0.0, 0.0],
            stance_width: 0.223,
            pelvis_height: 0.9347,
            sole_z: None,
            joints,
        }
    }
}

/// Goal of the mid-feet frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    pub x: f64,
    pub y: f64,
    #[serde(default)]
    pub yaw: f64,
}

/// Noise, bias and delay of one sensor channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    /// Standard deviation of white noise per sample.
    #[serde(default)]
    pub std: f64,
    /// Constant bias added to every sample.
    #[serde(default)]
    pub bias: f64,
    /// Delay of the measurement [s].
    #[serde(default)]
    pub delay: f64,
}

impl Channel {
    pub const fn new(std: f64, bias: f64, delay: f64) -> Self {
        Channel { std, bias, delay }
    }
}

/// Sensor models for ATLAS_STATE. Defaults are of the order of Atlas'
/// hardware (encoders after the actuator, a KVH-class IMU, 6-axis foot F/T).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorNoise {
    /// Switches all noise, bias and delay on or off.
    pub enabled: bool,
    /// Joint position [rad].
    pub joint_position: Channel,
    /// Joint velocity [rad/s].
    pub joint_velocity: Channel,
    /// Joint effort [N m].
    pub joint_effort: Channel,
    /// IMU orientation, per axis [rad].
    pub imu_orientation: Channel,
    /// IMU angular velocity, per axis [rad/s].
    pub imu_angular_velocity: Channel,
    /// IMU linear acceleration, per axis [m/s^2].
    pub imu_linear_acceleration: Channel,
    /// Foot force, per axis [N].
    pub foot_force: Channel,
    /// Foot torque, per axis [N m].
    pub foot_torque: Channel,
}

impl Default for SensorNoise {
    fn default() -> Self {
        SensorNoise {
            enabled: true,
            joint_position: Channel::new(2e-4, 0.0, 0.0),
            joint_velocity: Channel::new(0.02, 0.0, 0.0),
            joint_effort: Channel::new(1.0, 0.0, 0.0),
            imu_orientation: Channel::new(1e-3, 0.0, 0.001),
            imu_angular_velocity: Channel::new(2e-3, 5e-4, 0.001),
            imu_linear_acceleration: Channel::new(0.02, 0.01, 0.001),
            foot_force: Channel::new(3.0, 1.0, 0.001),
            foot_torque: Channel::new(0.3, 0.05, 0.001),
        }
    }
}

/// A scheduled push.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Start time [s of sim time].
    pub time: f64,
    /// Link name, e.g. "pelvis" or "utorso".
    pub body: String,
    /// Force in world [N].
    pub force: [f64; 3],
    /// Application point in the body frame [m].
    #[serde(default)]
    pub point: [f64; 3],
    /// [s]
    pub duration: f64,
}

/// An error put into the published TERRAIN_MAP (perception error).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapError {
    /// Names of the affected objects; empty means every object but the ground.
    #[serde(default)]
    pub objects: Vec<String>,
    /// Translation added to the object's centre in world [m].
    #[serde(default)]
    pub offset: [f64; 3],
    /// Rotation about the object's centre, roll/pitch/yaw about world axes [rad].
    #[serde(default)]
    pub rpy: [f64; 3],
    /// Drop the objects from the map altogether.
    #[serde(default)]
    pub remove: bool,
}

/// What the plan for this scenario should assume about footholds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum FootholdPrior {
    /// Expected footholds come from the map.
    #[default]
    Map,
    /// The plan expects full footholds (the map's shape is not trusted), so
    /// the controller must find lines and points by exploration.
    Unknown,
}

/// Hints for whoever plans in this scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct PlanHints {
    pub footholds: FootholdPrior,
    /// Number of steps the embedded layout is made for (0: not fixed).
    pub expected_steps: u32,
}

impl Scenario {
    /// The terrain as boxes with a lookup grid.
    pub fn geometry(&self) -> TerrainGeometry {
        TerrainGeometry::new(&self.terrain)
    }

    pub fn object(&self, name: &str) -> Option<&TerrainObject> {
        self.terrain.iter().find(|o| o.name == name)
    }

    /// The start sole poses [left, right] in world, flat, at the terrain
    /// height under each foot (or `robot.sole_z`).
    pub fn start_feet(&self) -> [Isometry3<f64>; 2] {
        let geometry = self.geometry();
        let feet = self.start_feet_2d();
        feet.map(|f| {
            let z = self.robot.sole_z.unwrap_or_else(|| {
                let sole = crate::support_region::SoleShape::atlas();
                let fp = crate::support_region::sole_to_world(&f, &sole.footprint_sole);
                geometry
                    .max_height_under(&fp, &mut Vec::new())
                    .map_or(0.0, |(z, _)| z)
            });
            flat_pose(f.x, f.y, z, f.yaw)
        })
    }

    /// The start sole poses [left, right] in the plane.
    pub fn start_feet_2d(&self) -> [SolePose2; 2] {
        let [x, y, yaw] = self.robot.mid_feet;
        let h = 0.5 * self.robot.stance_width;
        let (s, c) = yaw.sin_cos();
        [
            SolePose2::new(x - s * h, y + c * h, yaw),
            SolePose2::new(x + s * h, y - c * h, yaw),
        ]
    }

    /// The start pelvis pose: above the mid-feet point by `pelvis_height`.
    pub fn start_pelvis(&self) -> Isometry3<f64> {
        let feet = self.start_feet();
        let mid = (feet[0].translation.vector + feet[1].translation.vector) * 0.5;
        flat_pose(
            mid.x,
            mid.y,
            mid.z + self.robot.pelvis_height,
            self.robot.mid_feet[2],
        )
    }

    /// The terrain as the map publishes it: the truth with the scenario's map
    /// errors applied.
    pub fn published_terrain(&self) -> Vec<TerrainObject> {
        let mut out = Vec::with_capacity(self.terrain.len());
        'objects: for o in &self.terrain {
            let mut o = o.clone();
            for e in &self.map_errors {
                let hit = if e.objects.is_empty() {
                    o.kind != ObjectKind::Ground
                } else {
                    e.objects.contains(&o.name)
                };
                if !hit {
                    continue;
                }
                if e.remove {
                    continue 'objects;
                }
                let pose = o.pose();
                let rot = UnitQuaternion::from_euler_angles(e.rpy[0], e.rpy[1], e.rpy[2]);
                let moved = Isometry3::from_parts(
                    Translation3::from(pose.translation.vector + Vector3::from(e.offset)),
                    rot * pose.rotation,
                );
                o = TerrainObject::from_pose(&o.name, o.kind, &moved, o.size);
            }
            out.push(o);
        }
        out
    }
}

/// A flat pose (yaw only).
pub fn flat_pose(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
    )
}

/// The pose of a cinder block tilted about its long axis by `tilt` so that
/// its top edge runs through `edge_mid` (world) along direction `yaw`.
/// With `tilt` = 45° both faces next to the edge slope at 45°, so a flat
/// sole only touches the edge: a line contact.
pub fn tilted_block_pose(
    edge_mid: [f64; 3],
    yaw: f64,
    tilt: f64,
    size: [f64; 3],
) -> Isometry3<f64> {
    let rot = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw)
        * UnitQuaternion::from_euler_angles(tilt, 0.0, 0.0);
    let unplaced = Isometry3::from_parts(Translation3::identity(), rot);
    let b = TerrainBox::new(unplaced, size);
    // The top edge is the pair of highest vertices; its midpoint is what
    // we place at `edge_mid`.
    let mut idx: Vec<usize> = (0..8).collect();
    idx.sort_by(|&i, &j| b.vertices[j].z.total_cmp(&b.vertices[i].z));
    let top_mid = (b.vertices[idx[0]].coords + b.vertices[idx[1]].coords) * 0.5;
    Isometry3::from_parts(Translation3::from(Vector3::from(edge_mid) - top_mid), rot)
}
