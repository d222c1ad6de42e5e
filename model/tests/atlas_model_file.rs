//! The project's Atlas model file: generated from its parameter table (and not stale),
//! the same robot as the reference URDF, and consistent with the `atlas` constants.

mod common;

use model::atlas::{self, Side};
use model::nalgebra::Vector3;
use model::BaseKind;

#[test]
fn committed_urdf_is_generated_from_the_table() {
    let root = common::workspace().join("models/atlas");
    let table = std::fs::read_to_string(root.join("atlas.toml")).expect("models/atlas/atlas.toml");
    let generated = model::urdf_gen::generate_urdf(&table).expect("table generates");
    let committed =
        std::fs::read_to_string(root.join("atlas.urdf")).expect("models/atlas/atlas.urdf");
    assert!(
        generated == committed,
        "models/atlas/atlas.urdf is stale: run `cargo run -p model --bin gen-atlas-urdf`"
    );
}

#[test]
fn joint_order_limits_and_mass_match_design() {
    let m = atlas::model().unwrap();
    let names: Vec<&str> = m.joint_names().collect();
    assert_eq!(names, atlas::JOINT_NAMES);
    assert_eq!((m.nq, m.nv), (37, 36));
    assert!((m.total_mass() - 182.41684).abs() < 1e-9);
    let lim = atlas::joint_limits(&m);
    assert_eq!(lim.len(), atlas::NUM_JOINTS);
    // wry2 is effectively locked (DESIGN section 3).
    for n in ["l_arm_wry2", "r_arm_wry2"] {
        let k = atlas::JOINT_NAMES.iter().position(|x| *x == n).unwrap();
        assert_eq!((lim[k].lower, lim[k].upper), (-0.001, 0.001));
    }
    let k = atlas::JOINT_NAMES
        .iter()
        .position(|x| *x == "l_leg_kny")
        .unwrap();
    assert_eq!(
        (lim[k].lower, lim[k].upper, lim[k].velocity, lim[k].effort),
        (0.0, 2.35637, 12.0, 890.0)
    );
}

#[test]
fn sole_frames_and_contact_points_match_constants() {
    let m = atlas::model().unwrap();
    for side in Side::BOTH {
        let foot = m.frame_id(side.foot_frame()).unwrap();
        let sole = m.frame_id(side.sole_frame()).unwrap();
        assert_eq!(
            m.frames[foot].body, m.frames[sole].body,
            "sole is fixed to the ankle body"
        );
        let offset = m.frames[foot].placement.inv_mul(&m.frames[sole].placement);
        assert!((offset.trans - Vector3::new(0.0, 0.0, atlas::SOLE_Z_IN_FOOT)).norm() < 1e-15);
        for (k, name) in atlas::CONTACT_POINT_NAMES.iter().enumerate() {
            let id = m
                .frame_id(&format!("{}_{}", side.sole_frame(), name))
                .unwrap();
            let in_sole = m.frames[sole].placement.inv_mul(&m.frames[id].placement);
            assert!((in_sole.trans - atlas::contact_points_sole()[k]).norm() < 1e-15);
        }
    }
    // The corners are the sole outline of the foot boxes (DESIGN section 3).
    let [(main, mc), (toe, tc)] = atlas::FOOT_BOXES;
    assert!((mc[2] - main[2] / 2.0 - atlas::SOLE_Z_IN_FOOT).abs() < 1e-12);
    assert!((mc[0] - main[0] / 2.0 - atlas::CONTACT_POINTS_SOLE[1][0]).abs() < 1e-12);
    assert!((tc[0] + toe[0] / 2.0 - atlas::CONTACT_POINTS_SOLE[0][0]).abs() < 1e-12);
    assert!((main[1] / 2.0 - atlas::CONTACT_POINTS_SOLE[1][1]).abs() < 1e-12);
    assert!((toe[1] / 2.0 - atlas::CONTACT_POINTS_SOLE[0][1]).abs() < 1e-12);
}

/// Every link, joint and collision primitive of the reference URDF appears in the
/// project's file with the same numbers (sole and contact frames are extra).
#[test]
fn same_robot_as_the_reference_urdf() {
    let ours = urdf_rs::read_from_string(atlas::URDF).unwrap();
    let path = common::reference_urdf_path();
    let theirs = urdf_rs::read_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        ours.joints
            .iter()
            .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
            .count(),
        30
    );
    for tl in &theirs.links {
        let ol = ours
            .links
            .iter()
            .find(|l| l.name == tl.name)
            .unwrap_or_else(|| panic!("link {}", tl.name));
        let (a, b) = (&ol.inertial, &tl.inertial);
        assert_eq!(a.mass.value, b.mass.value, "{} mass", tl.name);
        assert_eq!(a.origin.xyz.0, b.origin.xyz.0, "{} com", tl.name);
        assert_eq!(a.origin.rpy.0, b.origin.rpy.0, "{} com rpy", tl.name);
        let ia = [
            a.inertia.ixx,
            a.inertia.ixy,
            a.inertia.ixz,
            a.inertia.iyy,
            a.inertia.iyz,
            a.inertia.izz,
        ];
        let ib = [
            b.inertia.ixx,
            b.inertia.ixy,
            b.inertia.ixz,
            b.inertia.iyy,
            b.inertia.iyz,
            b.inertia.izz,
        ];
        assert_eq!(ia, ib, "{} inertia", tl.name);
        assert_eq!(
            ol.collision.len(),
            tl.collision.len(),
            "{} collisions",
            tl.name
        );
        for (ca, cb) in ol.collision.iter().zip(&tl.collision) {
            assert_eq!(
                ca.origin.xyz.0, cb.origin.xyz.0,
                "{} collision origin",
                tl.name
            );
            assert_eq!(
                ca.origin.rpy.0, cb.origin.rpy.0,
                "{} collision rpy",
                tl.name
            );
            assert_eq!(
                format!("{:?}", ca.geometry),
                format!("{:?}", cb.geometry),
                "{} geometry",
                tl.name
            );
        }
    }
    for tj in &theirs.joints {
        let oj = ours
            .joints
            .iter()
            .find(|j| j.name == tj.name)
            .unwrap_or_else(|| panic!("joint {}", tj.name));
        assert_eq!(oj.joint_type, tj.joint_type);
        assert_eq!(
            (&oj.parent.link, &oj.child.link),
            (&tj.parent.link, &tj.child.link)
        );
        assert_eq!(oj.origin.xyz.0, tj.origin.xyz.0, "{} origin", tj.name);
        assert_eq!(oj.origin.rpy.0, tj.origin.rpy.0, "{} rpy", tj.name);
        assert_eq!(oj.axis.xyz.0, tj.axis.xyz.0, "{} axis", tj.name);
        assert_eq!(oj.limit, tj.limit, "{} limit", tj.name);
        let (da, db) = (oj.dynamics.as_ref().unwrap(), tj.dynamics.as_ref().unwrap());
        assert_eq!(
            (da.damping, da.friction),
            (db.damping, db.friction),
            "{} dynamics",
            tj.name
        );
    }
    // Loads identically as a fixed-base model too.
    let fixed = model::load_urdf_str(atlas::URDF, BaseKind::Fixed).unwrap();
    assert_eq!((fixed.nq, fixed.nv), (30, 30));
}

/// The foot collision boxes end up on the ankle bodies, as DESIGN section 3 gives them.
#[test]
fn foot_collision_boxes_are_on_the_foot_bodies() {
    let m = atlas::model().unwrap();
    let total: usize = urdf_rs::read_from_string(atlas::URDF)
        .unwrap()
        .links
        .iter()
        .map(|l| l.collision.len())
        .sum();
    assert_eq!(m.collisions.len(), total);
    for side in Side::BOTH {
        let body = m.frames[m.frame_id(side.foot_frame()).unwrap()].body;
        let boxes: Vec<_> = m.collisions.iter().filter(|c| c.body == body).collect();
        assert_eq!(boxes.len(), 2);
        for (c, (size, centre)) in boxes.iter().zip(atlas::FOOT_BOXES) {
            assert_eq!(
                c.shape,
                model::Shape::Box {
                    size: Vector3::from(size)
                }
            );
            assert!((c.placement.trans - Vector3::from(centre)).norm() < 1e-15);
        }
    }
}
