//! The URDF loader: malformed files give errors naming the element; fixed joints are
//! merged with their frames kept; fixed and floating bases, prismatic and continuous
//! joints behave (checked through dynamics identities on a small test robot).

mod common;

use model::nalgebra::{DVector, Matrix3, Vector3};
use model::{BaseKind, JointKind, UrdfError};

fn link(name: &str, mass: f64, ixx: f64) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="{mass}"/>
        <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>"#
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
        <origin xyz="0 0.1 0.2" rpy="0.1 0.2 0.3"/><axis xyz="0 1 0"/>
        <limit lower="-1" upper="1" effort="10" velocity="3"/></joint>"#
    )
}

fn robot(parts: &[String]) -> String {
    format!("<robot name=\"t\">{}</robot>", parts.join("\n"))
}

#[test]
fn missing_inertial_names_the_link() {
    let text = robot(&[
        link("base", 1.0, 0.01),
        "<link name=\"arm\"/>".into(),
        joint("j1", "revolute", "base", "arm"),
    ]);
    let err = model::load_urdf_str(&text, BaseKind::Floating).unwrap_err();
    assert!(
        matches!(&err, UrdfError::MissingInertial { link } if link == "arm"),
        "{err}"
    );
    assert!(err.to_string().contains("'arm'"));
}

#[test]
fn non_positive_definite_inertia_names_the_link() {
    let text = robot(&[
        link("base", 1.0, 0.01),
        link("arm", 1.0, -0.01),
        joint("j1", "revolute", "base", "arm"),
    ]);
    let err = model::load_urdf_str(&text, BaseKind::Floating).unwrap_err();
    assert!(
        matches!(&err, UrdfError::InertiaNotPositiveDefinite { link, .. } if link == "arm"),
        "{err}"
    );
    let text = robot(&[
        link("base", 1.0, 0.01),
        link("arm", -2.0, 0.01),
        joint("j1", "revolute", "base", "arm"),
    ]);
    let err = model::load_urdf_str(&text, BaseKind::Floating).unwrap_err();
    assert!(
        matches!(&err, UrdfError::InvalidMass { link, .. } if link == "arm"),
        "{err}"
    );
}

#[test]
fn unknown_joint_type_names_the_joint() {
    let text = robot(&[
        link("base", 1.0, 0.01),
        link("arm", 1.0, 0.01),
        joint("elbow", "hinge", "base", "arm"),
    ]);
    let err = model::load_urdf_str(&text, BaseKind::Floating).unwrap_err();
    assert!(
        matches!(&err, UrdfError::UnsupportedJointType { joint, kind } if joint == "elbow" && kind == "hinge"),
        "{err}"
    );
    // A known URDF type this crate does not model is refused the same way.
    let text = robot(&[
        link("base", 1.0, 0.01),
        link("arm", 1.0, 0.01),
        joint("slide", "planar", "base", "arm"),
    ]);
    let err = model::load_urdf_str(&text, BaseKind::Floating).unwrap_err();
    assert!(
        matches!(&err, UrdfError::UnsupportedJointType { joint, .. } if joint == "slide"),
        "{err}"
    );
}

#[test]
fn cycles_and_broken_trees_are_refused() {
    // a -> b -> c -> a: no root.
    let text = robot(&[
        link("a", 1.0, 0.01),
        link("b", 1.0, 0.01),
        link("c", 1.0, 0.01),
        joint("ab", "revolute", "a", "b"),
        joint("bc", "revolute", "b", "c"),
        joint("ca", "revolute", "c", "a"),
    ]);
    let err = model::load_urdf_str(&text, BaseKind::Floating).unwrap_err();
    assert!(matches!(err, UrdfError::NotATree(_)), "{err}");
    // A root plus a detached cycle.
    let text = robot(&[
        link("root", 1.0, 0.01),
        link("b", 1.0, 0.01),
        link("c", 1.0, 0.01),
        joint("bc", "revolute", "b", "c"),
        joint("cb", "revolute", "c", "b"),
    ]);
    let err = model::load_urdf_str(&text, BaseKind::Floating).unwrap_err();
    assert!(
        matches!(&err, UrdfError::NotATree(m) if m.contains("'b'") || m.contains("'c'")),
        "{err}"
    );
    // A link with two parents.
    let text = robot(&[
        link("a", 1.0, 0.01),
        link("b", 1.0, 0.01),
        link("c", 1.0, 0.01),
        joint("ac", "revolute", "a", "c"),
        joint("bc", "revolute", "b", "c"),
    ]);
    let err = model::load_urdf_str(&text, BaseKind::Floating).unwrap_err();
    assert!(
        matches!(&err, UrdfError::TwoParents { link, .. } if link == "c"),
        "{err}"
    );
    // A joint to a link that does not exist.
    let text = robot(&[link("a", 1.0, 0.01), joint("ax", "revolute", "a", "ghost")]);
    let err = model::load_urdf_str(&text, BaseKind::Floating).unwrap_err();
    assert!(
        matches!(&err, UrdfError::UnknownLink { joint, link } if joint == "ax" && link == "ghost"),
        "{err}"
    );
    // Not XML at all.
    let err = model::load_urdf_str("<robot", BaseKind::Floating).unwrap_err();
    assert!(matches!(err, UrdfError::Parse(_)), "{err}");
    let err = model::load_urdf_file(
        std::path::Path::new("/nonexistent.urdf"),
        BaseKind::Floating,
    )
    .unwrap_err();
    assert!(err.to_string().contains("/nonexistent.urdf"));
}

#[test]
fn fixed_joints_merge_inertia_and_keep_frames() {
    // A body with a 2 kg point-like mass welded 0.5 m along x, versus the same body
    // given the combined inertial directly (parallel-axis theorem by hand).
    let welded = robot(&[
        link("base", 1.0, 0.01),
        r#"<link name="arm"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/>
           <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>"#.into(),
        r#"<link name="weight"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="2"/>
           <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>"#.into(),
        "<link name=\"tip\"/>".into(),
        joint("j1", "revolute", "base", "arm"),
        r#"<joint name="weld" type="fixed"><parent link="arm"/><child link="weight"/><origin xyz="0.5 0 0"/></joint>"#.into(),
        r#"<joint name="tip_joint" type="fixed"><parent link="weight"/><child link="tip"/><origin xyz="0.1 0 0"/></joint>"#.into(),
    ]);
    // Combined: m = 3, c = (1/3, 0, 0); I about c: arm 0.1 + 1·(1/3)² on y,z; weight 0.001 + 2·(1/6)² on y,z.
    let c = 1.0 / 3.0;
    let iyy = 0.1 + 1.0 * c * c + 0.001 + 2.0 * (0.5 - c) * (0.5 - c);
    let merged = robot(&[
        link("base", 1.0, 0.01),
        format!(
            r#"<link name="arm"><inertial><origin xyz="{c} 0 0" rpy="0 0 0"/><mass value="3"/>
           <inertia ixx="0.101" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{iyy}"/></inertial></link>"#
        ),
        joint("j1", "revolute", "base", "arm"),
    ]);
    let a = model::load_urdf_str(&welded, BaseKind::Floating).unwrap();
    let b = model::load_urdf_str(&merged, BaseKind::Floating).unwrap();
    assert_eq!(a.bodies.len(), 2, "the welded links are merged into 'arm'");
    assert_eq!((a.nq, a.nv), (8, 7));
    let n = (0.1f64 * 0.1 + 0.2 * 0.2 + 0.3 * 0.3 + 0.9 * 0.9).sqrt();
    let q = DVector::from_vec(vec![
        0.1,
        -0.2,
        0.3,
        0.1 / n,
        0.2 / n,
        0.3 / n,
        0.9 / n,
        0.4,
    ]);
    let mut da = model::Data::new(&a);
    let mut db = model::Data::new(&b);
    let ma = model::crba(&a, &mut da, &q).unwrap().clone();
    let mb = model::crba(&b, &mut db, &q).unwrap().clone();
    assert!((ma - mb).abs().max() < 1e-12);
    // The tip frame sits 0.6 m along the arm's x axis.
    let tip = a.frame_id("tip").expect("merged link keeps its frame");
    let f = &a.frames[tip];
    assert_eq!(a.bodies[f.body].name, "arm");
    assert!((f.placement.trans - Vector3::new(0.6, 0.0, 0.0)).norm() < 1e-15);
    assert_eq!(f.placement.rot, Matrix3::identity());
}

#[test]
fn fixed_base_with_prismatic_and_continuous_joints() {
    let text = robot(&[
        link("base", 1.0, 0.01),
        link("slider", 2.0, 0.01),
        link("wheel", 0.5, 0.01),
        joint("slide", "prismatic", "base", "slider"),
        r#"<joint name="spin" type="continuous"><parent link="slider"/><child link="wheel"/>
           <origin xyz="0 0 0.3" rpy="0 0.4 0"/><axis xyz="1 1 0"/></joint>"#
            .into(),
    ]);
    let m = model::load_urdf_str(&text, BaseKind::Fixed).unwrap();
    assert_eq!((m.nq, m.nv), (2, 2));
    assert!(matches!(m.bodies[1].joint, JointKind::Prismatic { .. }));
    assert!(matches!(m.bodies[2].joint, JointKind::Revolute { .. }));
    assert!(
        m.bodies[2].limits.upper.is_infinite(),
        "continuous joints have no position limit"
    );
    let mut d = model::Data::new(&m);
    let q = DVector::from_vec(vec![0.2, 1.3]);
    let v = DVector::from_vec(vec![-0.7, 2.0]);
    let tau = DVector::from_vec(vec![3.0, -0.4]);
    let ddq = model::aba(&m, &mut d, &q, &v, &tau, None).unwrap().clone();
    let back = model::rnea(&m, &mut d, &q, &v, &ddq, None).unwrap();
    assert!((back - &tau).norm() < 1e-12);
    // g(q) is the gradient of the potential energy, checked numerically.
    let g = model::gravity_torque(&m, &mut d, &q).unwrap().clone();
    let energy = |q: &DVector<f64>, d: &mut model::Data| {
        let c = model::center_of_mass(&m, d, q).unwrap();
        -m.total_mass() * m.gravity.dot(&c)
    };
    for k in 0..2 {
        let h = 1e-6;
        let mut qp = q.clone();
        qp[k] += h;
        let mut qm = q.clone();
        qm[k] -= h;
        let fd = (energy(&qp, &mut d) - energy(&qm, &mut d)) / (2.0 * h);
        assert!((fd - g[k]).abs() < 1e-7, "dV/dq[{k}] {fd} vs g {}", g[k]);
    }
}

#[test]
fn floating_base_uses_local_base_velocity() {
    // A single free body: v_base = [v; ω] in body axes, so the world CoM velocity of a
    // body whose CoM is at its origin is R v.
    let text = robot(&[
        r#"<link name="b"><inertial><origin xyz="0 0 0"/><mass value="2"/>
        <inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial></link>"#
            .into(),
    ]);
    let m = model::load_urdf_str(&text, BaseKind::Floating).unwrap();
    let mut d = model::Data::new(&m);
    // Rotated 90° about z: local x is world y.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let q = DVector::from_vec(vec![0.0, 0.0, 0.0, 0.0, 0.0, s, s]);
    let v = DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let (_, vcom) = model::center_of_mass_velocity(&m, &mut d, &q, &v).unwrap();
    assert!((vcom - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
}
