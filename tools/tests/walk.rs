//! End to end: `foothold run` starts the real sim, estimator, controller and
//! planner, walks the embedded default scenario to its goal, and writes the
//! log, the summary and the figures. The binaries come from
//! `$FOOTHOLD_BIN_DIR`, else from this test's target directory (where
//! `cargo test --workspace` or `cargo build -p sim -p estimator -p controller
//! -p planner` put them).

use std::path::PathBuf;
use std::process::Command;

fn bin_dir() -> PathBuf {
    let dir = std::env::var_os("FOOTHOLD_BIN_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            let exe = PathBuf::from(env!("CARGO_BIN_EXE_foothold"));
            exe.parent().unwrap().to_path_buf()
        });
    for b in ["sim", "estimator", "controller", "planner"] {
        assert!(
            dir.join(b).exists(),
            "{} is missing: build the processes with `cargo build -p sim -p estimator -p controller -p planner` \
             (same profile and target dir) or set FOOTHOLD_BIN_DIR",
            dir.join(b).display()
        );
    }
    dir
}

#[test]
fn run_walks_the_default_scenario_and_reports() {
    let bins = bin_dir();
    let run_dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("foothold-walk-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_foothold"))
        .args([
            "--lcm-url",
            "udpm://239.255.76.67:17860?ttl=0",
            "run",
            "--no-tui",
        ])
        .arg("--bin-dir")
        .arg(&bins)
        .arg("--run-dir")
        .arg(&run_dir)
        // A bound on wall time: the walk ends the session long before.
        .args(["--duration", "240", "--status-period", "10"])
        .output()
        .expect("foothold runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "run failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("walk ended: walked all"), "{stdout}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap())
            .unwrap();
    let planned = s["steps_planned"].as_i64().unwrap();
    assert!(planned > 0, "{s:#}");
    assert_eq!(s["steps_taken"], planned, "{s:#}");
    assert_eq!(s["falls"], 0);
    // The truth, not the controller, says where the feet ended.
    let d = s["distance_to_goal_m"].as_f64().unwrap();
    assert!(d < 0.10, "mid-feet {d} m from the goal");
    for f in [
        "session.lcmlog",
        "grp.png",
        "icp_error.png",
        "torques.png",
        "plan.png",
        "plan.json",
    ] {
        assert!(
            run_dir.join(f).exists(),
            "{f} missing from {}",
            run_dir.display()
        );
    }
    // `foothold log summary` says the same of the session's log.
    let scenario = s["scenario"]
        .as_str()
        .expect("the summary names its scenario");
    let again = Command::new(env!("CARGO_BIN_EXE_foothold"))
        .args(["log", "summary", "--json", "--scenario", scenario])
        .arg(run_dir.join("session.lcmlog"))
        .output()
        .expect("foothold log summary runs");
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let again: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    for key in [
        "steps_planned",
        "steps_taken",
        "falls",
        "distance_to_goal_m",
    ] {
        assert_eq!(again[key], s[key], "{key}");
    }
    let _ = std::fs::remove_dir_all(&run_dir);
}
