//! Shared by the integration tests: per-test URLs, message fixtures, and
//! finding the external tools (fail loudly with the install hint).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use lcmtypes::bot_core::robot_state_t;

/// A loopback-only URL on this test's own port (range 17200-17299).
pub fn url(port: u16) -> String {
    assert!(
        (17200..17300).contains(&port),
        "lcm tests own ports 17200-17299"
    );
    format!("udpm://239.255.76.67:{port}?ttl=0")
}

/// The workspace root (parent of this crate).
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("crate has a parent")
        .to_owned()
}

/// The project venv's Python, or `$FOOTHOLD_PYTHON`.
pub fn python() -> PathBuf {
    let p = std::env::var_os("FOOTHOLD_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join(".venv/bin/python"));
    assert!(
        p.exists(),
        "no Python at {} (set FOOTHOLD_PYTHON or run scripts/python-env.sh)",
        p.display()
    );
    let ok = Command::new(&p)
        .args(["-c", "import lcm"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    assert!(
        ok,
        "{} cannot `import lcm`: run scripts/python-env.sh",
        p.display()
    );
    p
}

/// A Debian LCM tool (lcm-gen, lcm-logger, lcm-logplayer).
pub fn tool(name: &str) -> PathBuf {
    let found = std::env::var_os("PATH").and_then(|path| {
        std::env::split_paths(&path)
            .map(|d| d.join(name))
            .find(|p| p.is_file())
    });
    found.unwrap_or_else(|| panic!("{name} not found on PATH: apt-get install liblcm-bin"))
}

/// The project's `.lcm` files.
pub fn lcm_files() -> Vec<PathBuf> {
    let v = lcmtypes::lcm_files().expect("read lcmtypes/lcm");
    assert!(!v.is_empty(), "no .lcm files in {}", lcmtypes::LCM_DIR);
    v
}

/// Generates lcm-gen's Python classes for the project types into `dir`.
pub fn lcm_gen_python(dir: &Path) {
    let out = Command::new(tool("lcm-gen"))
        .arg("--python")
        .arg("--ppath")
        .arg(dir)
        .args(lcm_files())
        .output()
        .expect("run lcm-gen");
    assert!(
        out.status.success(),
        "lcm-gen --python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        dir.join("bot_core/robot_state_t.py").exists(),
        "lcm-gen wrote no bot_core/robot_state_t.py"
    );
}

/// Atlas joint names in URDF order (DESIGN §3).
pub fn atlas_joint_names() -> Vec<String> {
    let arm = ["shz", "shx", "ely", "elx", "wry", "wrx", "wry2"];
    let leg = ["hpz", "hpx", "hpy", "kny", "aky", "akx"];
    let mut v: Vec<String> = ["back_bkz", "back_bky", "back_bkx"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    v.extend(arm.iter().map(|j| format!("l_arm_{j}")));
    v.push("neck_ry".into());
    v.extend(arm.iter().map(|j| format!("r_arm_{j}")));
    v.extend(leg.iter().map(|j| format!("l_leg_{j}")));
    v.extend(leg.iter().map(|j| format!("r_leg_{j}")));
    assert_eq!(v.len(), 30);
    v
}

/// A 30-joint robot state whose every field depends on `k`, so a swapped,
/// stale or mis-decoded field shows. The same formula is in the Python peer.
pub fn robot_state(k: i64) -> robot_state_t {
    let mut m = robot_state_t::default();
    let kf = k as f64;
    m.utime = 1_000_000 + 1000 * k;
    m.pose.translation.x = 0.1 * kf;
    m.pose.translation.y = -0.25 * kf;
    m.pose.translation.z = 0.93;
    m.pose.rotation.w = 1.0;
    m.pose.rotation.z = 1e-3 * kf;
    m.twist.linear_velocity.x = 0.5;
    m.twist.angular_velocity.z = -0.125 * kf;
    m.num_joints = 30;
    m.joint_name = atlas_joint_names();
    m.joint_position = (0..30).map(|j| (j as f32) * 0.01 + k as f32).collect();
    m.joint_velocity = (0..30).map(|j| -(j as f32) * 0.5).collect();
    m.joint_effort = (0..30).map(|j| (j * j) as f32 + 0.25).collect();
    m.force_torque.l_foot_force_z = 900.0 + k as f32;
    m.force_torque.r_foot_force_z = 880.0;
    m.force_torque.l_hand_force = [1.0, 2.0, 3.0];
    m.force_torque.r_hand_torque = [-1.0, -2.0, -3.0 - k as f32];
    m
}

/// Python source of the same fixture, for peers (`robot_state(k)`).
pub const PY_ROBOT_STATE: &str = r#"
def robot_state(k):
    from bot_core import robot_state_t
    m = robot_state_t()
    m.utime = 1000000 + 1000 * k
    m.pose.translation.x = 0.1 * k
    m.pose.translation.y = -0.25 * k
    m.pose.translation.z = 0.93
    m.pose.rotation.w = 1.0
    m.pose.rotation.z = 1e-3 * k
    m.twist.linear_velocity.x = 0.5
    m.twist.angular_velocity.z = -0.125 * k
    arm = ["shz", "shx", "ely", "elx", "wry", "wrx", "wry2"]
    leg = ["hpz", "hpx", "hpy", "kny", "aky", "akx"]
    names = ["back_bkz", "back_bky", "back_bkx"] + ["l_arm_" + j for j in arm] + ["neck_ry"] \
        + ["r_arm_" + j for j in arm] + ["l_leg_" + j for j in leg] + ["r_leg_" + j for j in leg]
    import numpy as np
    f32 = lambda x: float(np.float32(x))
    m.num_joints = 30
    m.joint_name = names
    # float32 arithmetic, as in Rust
    m.joint_position = [float(np.float32(j) * np.float32(0.01) + np.float32(k)) for j in range(30)]
    m.joint_velocity = [float(-np.float32(j) * np.float32(0.5)) for j in range(30)]
    m.joint_effort = [f32(j * j + 0.25) for j in range(30)]
    m.force_torque.l_foot_force_z = f32(900.0 + k)
    m.force_torque.r_foot_force_z = 880.0
    m.force_torque.l_hand_force = [1.0, 2.0, 3.0]
    m.force_torque.r_hand_torque = [-1.0, -2.0, f32(-3.0 - k)]
    return m
"#;

/// Repeats `step` until it returns true or `timeout` passes.
pub fn wait_until(timeout: Duration, mut step: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if step() {
            return true;
        }
    }
    false
}
