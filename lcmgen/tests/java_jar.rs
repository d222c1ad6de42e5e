//! The lcm-spy jar builds from the project's .lcm files, and the
//! LCM_FINGERPRINT of every Java class in it (read by reflection) equals ours.

use lcmgen::Schema;
use std::path::PathBuf;
use std::process::Command;

const READER: &str = r#"
public class FingerprintReader {
    public static void main(String[] args) throws Exception {
        for (String name : args) {
            long fp = Class.forName(name).getField("LCM_FINGERPRINT").getLong(null);
            System.out.println(name + " " + Long.toHexString(fp));
        }
    }
}
"#;

fn tool(cmd: &mut Command, hint: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?} ({e}): {hint}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn spy_jar_builds_and_fingerprints_match() {
    let files =
        Schema::lcm_files_in(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../lcmtypes/lcm"))
            .expect("project .lcm files");
    let schema = Schema::from_files(&files).expect("parse");
    let tmp = tempfile::tempdir().expect("temp dir");
    let jar = tmp.path().join("foothold_types.jar");
    lcmgen::build_spy_jar(&files, &jar).unwrap_or_else(|e| {
        panic!("{e}\n(needs: apt-get install liblcm-bin liblcm-java default-jdk-headless)")
    });
    assert!(jar.is_file());

    let src = tmp.path().join("FingerprintReader.java");
    std::fs::write(&src, READER).expect("write reader");
    let lcm_jar = lcmgen::java::lcm_jar_path();
    assert!(
        lcm_jar.is_file(),
        "{} missing: apt-get install liblcm-java",
        lcm_jar.display()
    );
    let cp = format!(
        "{}:{}:{}",
        jar.display(),
        lcm_jar.display(),
        tmp.path().display()
    );
    tool(
        Command::new("javac")
            .arg("-cp")
            .arg(&cp)
            .arg("-d")
            .arg(tmp.path())
            .arg(&src),
        "apt-get install default-jdk-headless",
    );
    let names: Vec<String> = schema.structs().iter().map(|s| s.name.full()).collect();
    let out = tool(
        Command::new("java")
            .arg("-cp")
            .arg(&cp)
            .arg("FingerprintReader")
            .args(&names),
        "apt-get install default-jdk-headless",
    );
    let mut seen = 0;
    for line in out.lines() {
        let (name, hex) = line.split_once(' ').expect("NAME HEX");
        let theirs = u64::from_str_radix(hex, 16).expect("hex");
        assert_eq!(schema.fingerprint_of(name), Some(theirs), "{name}");
        seen += 1;
    }
    assert_eq!(seen, names.len());
}
