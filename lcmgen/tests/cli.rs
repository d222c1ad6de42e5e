//! The `lcmgen` binary: --help, --fingerprints, --out, and errors naming file:line.

use std::path::PathBuf;
use std::process::Command;

fn lcmgen() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lcmgen"))
}

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

#[test]
fn help_describes_the_options() {
    let out = lcmgen().arg("--help").output().expect("run lcmgen");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for opt in ["--out", "--fingerprints", "--java-jar", "--codec-path"] {
        assert!(text.contains(opt), "--help lacks {opt}:\n{text}");
    }
}

#[test]
fn fingerprints_and_generation() {
    let schema = lcmgen::Schema::from_dir(&data()).expect("parse");
    let tmp = tempfile::tempdir().expect("temp dir");
    let out = lcmgen()
        .arg(data())
        .arg("--fingerprints")
        .arg("--out")
        .arg(tmp.path())
        .output()
        .expect("run lcmgen");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), schema.structs().len());
    for s in schema.structs() {
        let line = format!(
            "{:016x} {}",
            schema.fingerprint_of(&s.name.full()).unwrap_or_default(),
            s.name.full()
        );
        assert!(
            text.lines().any(|l| l == line),
            "missing '{line}' in\n{text}"
        );
    }
    let modrs = std::fs::read_to_string(tmp.path().join("mod.rs")).expect("mod.rs");
    assert!(
        modrs.contains("pub mod edge;")
            && modrs.contains("pub mod edgeb;")
            && modrs.contains("ALL_TYPES")
    );
    let edge = std::fs::read_to_string(tmp.path().join("edge.rs")).expect("edge.rs");
    assert!(edge.contains("pub struct all_t") && edge.contains("super::edgeb::leaf_t"));
    assert!(edge.contains("pub grid: ::std::vec::Vec<::std::vec::Vec<f64>>"));
    assert!(edge.contains("pub mixed: [::std::vec::Vec<i16>; 3]"));
}

#[test]
fn bad_file_reports_file_and_line() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let bad = tmp.path().join("bad.lcm");
    std::fs::write(&bad, "package p;\nstruct t\n{\n    double x[count];\n}\n").expect("write");
    let out = lcmgen()
        .arg(&bad)
        .arg("--fingerprints")
        .output()
        .expect("run lcmgen");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.lcm:4:") && err.contains("count"), "{err}");
    let out = lcmgen()
        .arg(data().join("edge_all.lcm"))
        .arg("--fingerprints")
        .output()
        .expect("run lcmgen");
    assert!(
        !out.status.success(),
        "edge_all.lcm alone lacks its nested types"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown type"));
}
