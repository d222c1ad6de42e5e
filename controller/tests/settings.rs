//! Controller settings from TOML: the defaults pass the number check, and a NaN, an
//! infinity or a negative value anywhere is refused by its path; the controller process
//! says so and exits instead of running with it.

use controller::core::ControllerSettings;
use std::process::Command;

#[test]
fn the_defaults_pass_and_bad_numbers_are_named() {
    ControllerSettings::default()
        .check()
        .expect("defaults are valid");
    for (toml, path) in [
        ("[walking]\nrestep_offset = nan\n", "walking.restep_offset"),
        (
            "[lunging]\nhinge_push_icp_error = -0.04\n",
            "lunging.hinge_push_icp_error",
        ),
        (
            "[walking]\nlift_off_icp_tolerance = inf\n",
            "walking.lift_off_icp_tolerance",
        ),
        (
            "[walking]\ncmp_ankle_box = [0.04, -0.02]\n",
            "walking.cmp_ankle_box[1]",
        ),
    ] {
        let s: ControllerSettings = toml::from_str(toml).expect("parses");
        let why = s.check().expect_err(toml);
        assert!(why.contains(path), "{why} does not name {path}");
    }
}

#[test]
fn the_ankle_rows_setting_takes_its_three_values_and_refuses_others() {
    use controller::core::AnkleTorqueRows;
    assert_eq!(
        ControllerSettings::default().safety.ankle_torque_in_qp,
        AnkleTorqueRows::OnHinges
    );
    for (name, value) in [
        ("off", AnkleTorqueRows::Off),
        ("on_hinges", AnkleTorqueRows::OnHinges),
        ("always", AnkleTorqueRows::Always),
    ] {
        let s: ControllerSettings =
            toml::from_str(&format!("[safety]\nankle_torque_in_qp = \"{name}\"\n")).unwrap();
        assert_eq!(s.safety.ankle_torque_in_qp, value);
    }
    let bad = toml::from_str::<ControllerSettings>("[safety]\nankle_torque_in_qp = true\n");
    assert!(bad.is_err(), "a bool is no longer a value");
    let negative: ControllerSettings =
        toml::from_str("[safety]\nankle_torque_qp_fraction = -1.0\n").unwrap();
    let why = negative.check().expect_err("a negative fraction");
    assert!(why.contains("safety.ankle_torque_qp_fraction"), "{why}");
}

#[test]
fn the_controller_refuses_a_config_with_a_nan() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("controller-settings-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, "[walking]\nrestep_offset = nan\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_controller"))
        .arg("--config")
        .arg(&path)
        .arg("--print-config")
        .output()
        .expect("the controller binary runs");
    let _ = std::fs::remove_dir_all(&dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "accepted a NaN: {stderr}");
    assert!(
        stderr.contains("walking.restep_offset") && !stderr.contains("panicked"),
        "{stderr}"
    );
}
