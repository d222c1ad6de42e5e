//! SIM_TRUTH's contact polygon for a whole Atlas with its left foot on a
//! 45° cinder-block edge, under a joint PD hold (the sim core, no sockets):
//! it must be the segment where the edge crosses the sole, within 5 mm.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use scenario::Scenario;
use sim::atlas;
use sim::pd_hold::{start_posture, PdGains, PdHold};
use sim::step::{Actuation, Sim, SimSettings};

const EDGE_HEIGHT: f64 = 0.06;

/// Left foot on an edge yawed 60° from the foot's x axis through the sole
/// point (0.02, 0); right foot on a flat platform at the same height.
fn one_foot_on_an_edge(yaw: f64) -> Scenario {
    let left_y = 0.5 * 0.223;
    Scenario::builder("edge-test")
        .ground(0.0)
        .line_block("edge", [0.02, left_y, EDGE_HEIGHT], yaw, 1.0)
        .platform("platform", [-0.3, 0.3], [-0.3, -0.03], EDGE_HEIGHT)
        .build()
        .expect("scenario builds")
}

fn iso(p: &lcmtypes::bot_core::position_3d_t) -> Isometry3<f64> {
    let t = &p.translation;
    let r = &p.rotation;
    Isometry3::from_parts(
        Translation3::new(t.x, t.y, t.z),
        UnitQuaternion::new_normalize(Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

/// Clips the line p + s d to the sole's main rectangle.
fn clip_to_sole(p: [f64; 2], d: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let bounds = [
        (atlas::SOLE_MAIN_X[0], atlas::SOLE_MAIN_X[1]),
        (-atlas::SOLE_MAIN_HALF_WIDTH, atlas::SOLE_MAIN_HALF_WIDTH),
    ];
    for k in 0..2 {
        if d[k].abs() > 1e-12 {
            let a = (bounds[k].0 - p[k]) / d[k];
            let b = (bounds[k].1 - p[k]) / d[k];
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
    }
    let at = |s: f64| [p[0] + s * d[0], p[1] + s * d[1]];
    (at(lo), at(hi))
}

#[test]
fn atlas_foot_on_a_45_degree_edge_reports_the_crossing_segment() {
    let yaw = 60f64.to_radians();
    let mut scenario = one_foot_on_an_edge(yaw);
    scenario.sensors.enabled = false;
    let mut sim = Sim::new(scenario.clone(), SimSettings::default()).expect("sim builds");
    let mut pd = PdHold::new(&PdGains::default(), &start_posture(&scenario));
    for _ in 0..2000 {
        let cmd = pd.answer(&sim.state).clone();
        sim.step(Actuation::Command(&cmd)).unwrap();
    }
    let truth = &sim.truth;
    assert!(!truth.fallen, "Atlas fell");
    let left = &truth.feet[0];
    eprintln!(
        "left foot on the edge after 2 s: {:?}, {:.1} N; right foot {} vertices, {:.1} N",
        left.vertices, left.normal_force, truth.feet[1].num_vertices, truth.feet[1].normal_force
    );
    assert_eq!(left.num_vertices, 2, "a line contact: {:?}", left.vertices);
    assert!(left.normal_force > 100.0);
    // The edge in the sole frame, from the block's placement.
    let sole = iso(&left.sole_pose);
    let to_sole = sole.inverse();
    let edge_point = to_sole * Point3::new(0.02, 0.5 * 0.223, EDGE_HEIGHT);
    let dir = to_sole.rotation * (UnitQuaternion::from_euler_angles(0.0, 0.0, yaw) * Vector3::x());
    // The sole must be flat on the edge's height (the plane holds the line).
    assert!(
        edge_point.z.abs() < 1e-3,
        "edge {:.2} mm off the sole plane",
        edge_point.z * 1e3
    );
    let (e0, e1) = clip_to_sole([edge_point.x, edge_point.y], [dir.x, dir.y]);
    let dist = |a: &[f64; 2], b: &[f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let (v0, v1) = (&left.vertices[0], &left.vertices[1]);
    let err = (dist(v0, &e0).max(dist(v1, &e1))).min(dist(v0, &e1).max(dist(v1, &e0)));
    eprintln!(
        "expected {e0:?} -> {e1:?}: worst end-point error {:.2} mm",
        err * 1e3
    );
    assert!(err < 5e-3, "polygon off the crossing segment by {err} m");
}
