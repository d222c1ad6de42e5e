//! The generator of the project's Atlas URDF from its parameter table
//! (`models/atlas/atlas.toml`): one place holds the numbers, the URDF is derived.

use serde::Deserialize;
use std::fmt::Write;

#[derive(Debug, thiserror::Error)]
pub enum GenError {
    #[error("parameter table: {0}")]
    Toml(#[from] toml::de::Error),
    #[error("parameter table: {0}")]
    Invalid(String),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    robot: String,
    root: String,
    sole: Sole,
    link: Vec<LinkRow>,
    joint: Vec<JointRow>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Sole {
    z_in_foot: f64,
    frames: Vec<SoleFrame>,
    contact_points: Vec<ContactPoint>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SoleFrame {
    name: String,
    foot: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactPoint {
    name: String,
    xy: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkRow {
    name: String,
    mass: f64,
    com_xyz: [f64; 3],
    com_rpy: [f64; 3],
    /// ixx ixy ixz iyy iyz izz
    inertia: [f64; 6],
    collision: Vec<Collision>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Collision {
    #[serde(rename = "box")]
    box_size: Option<[f64; 3]>,
    /// radius, length
    cylinder: Option<[f64; 2]>,
    sphere: Option<f64>,
    xyz: [f64; 3],
    rpy: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointRow {
    name: String,
    parent: String,
    child: String,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    lower: f64,
    upper: f64,
    velocity: f64,
    effort: f64,
    damping: f64,
    friction: f64,
}

fn v3(v: &[f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

/// The URDF text for a parameter table.
pub fn generate_urdf(table_toml: &str) -> Result<String, GenError> {
    let t: Table = toml::from_str(table_toml)?;
    let names: std::collections::HashSet<&str> = t.link.iter().map(|l| l.name.as_str()).collect();
    if !names.contains(t.root.as_str()) {
        return Err(GenError::Invalid(format!(
            "root link '{}' is not in the table",
            t.root
        )));
    }
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        w,
        "<!-- Generated from models/atlas/atlas.toml by the model crate's gen-atlas-urdf binary. Do not edit. -->"
    );
    let _ = writeln!(w, "<robot name=\"{}\">", t.robot);
    for l in &t.link {
        let _ = writeln!(w, "  <link name=\"{}\">", l.name);
        let _ = writeln!(w, "    <inertial>");
        let _ = writeln!(
            w,
            "      <origin xyz=\"{}\" rpy=\"{}\"/>",
            v3(&l.com_xyz),
            v3(&l.com_rpy)
        );
        let _ = writeln!(w, "      <mass value=\"{}\"/>", l.mass);
        let i = &l.inertia;
        let _ = writeln!(
            w,
            "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
            i[0], i[1], i[2], i[3], i[4], i[5]
        );
        let _ = writeln!(w, "    </inertial>");
        for c in &l.collision {
            let geometry = match (c.box_size, c.cylinder, c.sphere) {
                (Some(b), None, None) => format!("<box size=\"{}\"/>", v3(&b)),
                (None, Some([r, len]), None) => {
                    format!("<cylinder radius=\"{r}\" length=\"{len}\"/>")
                }
                (None, None, Some(r)) => format!("<sphere radius=\"{r}\"/>"),
                _ => {
                    return Err(GenError::Invalid(format!(
                        "link '{}': each collision needs exactly one of box, cylinder, sphere",
                        l.name
                    )))
                }
            };
            let _ = writeln!(w, "    <collision>");
            let _ = writeln!(
                w,
                "      <origin xyz=\"{}\" rpy=\"{}\"/>",
                v3(&c.xyz),
                v3(&c.rpy)
            );
            let _ = writeln!(w, "      <geometry>{geometry}</geometry>");
            let _ = writeln!(w, "    </collision>");
        }
        let _ = writeln!(w, "  </link>");
    }
    for j in &t.joint {
        for end in [&j.parent, &j.child] {
            if !names.contains(end.as_str()) {
                return Err(GenError::Invalid(format!(
                    "joint '{}': link '{}' is not in the table",
                    j.name, end
                )));
            }
        }
        let _ = writeln!(w, "  <joint name=\"{}\" type=\"revolute\">", j.name);
        let _ = writeln!(w, "    <parent link=\"{}\"/>", j.parent);
        let _ = writeln!(w, "    <child link=\"{}\"/>", j.child);
        let _ = writeln!(
            w,
            "    <origin xyz=\"{}\" rpy=\"{}\"/>",
            v3(&j.xyz),
            v3(&j.rpy)
        );
        let _ = writeln!(w, "    <axis xyz=\"{}\"/>", v3(&j.axis));
        let _ = writeln!(
            w,
            "    <limit lower=\"{}\" upper=\"{}\" velocity=\"{}\" effort=\"{}\"/>",
            j.lower, j.upper, j.velocity, j.effort
        );
        let _ = writeln!(
            w,
            "    <dynamics damping=\"{}\" friction=\"{}\"/>",
            j.damping, j.friction
        );
        let _ = writeln!(w, "  </joint>");
    }
    let _ = writeln!(
        w,
        "  <!-- Sole frames (ankle frame moved to the sole plane) and foot contact points: massless frames on fixed joints. -->"
    );
    for sf in &t.sole.frames {
        if !names.contains(sf.foot.as_str()) {
            return Err(GenError::Invalid(format!(
                "sole frame '{}': foot link '{}' is not in the table",
                sf.name, sf.foot
            )));
        }
        frame_link(w, &sf.name, &sf.foot, [0.0, 0.0, t.sole.z_in_foot]);
        for cp in &t.sole.contact_points {
            frame_link(
                w,
                &format!("{}_{}", sf.name, cp.name),
                &sf.name,
                [cp.xy[0], cp.xy[1], 0.0],
            );
        }
    }
    let _ = writeln!(w, "</robot>");
    Ok(s)
}

fn frame_link(w: &mut String, name: &str, parent: &str, xyz: [f64; 3]) {
    let _ = writeln!(w, "  <link name=\"{name}\"/>");
    let _ = writeln!(w, "  <joint name=\"{name}_joint\" type=\"fixed\">");
    let _ = writeln!(w, "    <parent link=\"{parent}\"/>");
    let _ = writeln!(w, "    <child link=\"{name}\"/>");
    let _ = writeln!(w, "    <origin xyz=\"{}\" rpy=\"0 0 0\"/>", v3(&xyz));
    let _ = writeln!(w, "  </joint>");
}
