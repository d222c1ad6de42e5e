//! Checks our fingerprints and encodings against Debian's lcm-gen: the test
//! runs `lcm-gen --python` on the same .lcm files and asks the generated
//! Python classes (via tests/py/lcm_peer.py) for fingerprints and bytes.

use lcmgen::sample::{random_value, Rng, SampleSettings};
use lcmgen::{Schema, TypeDb};
use std::path::{Path, PathBuf};
use std::process::Command;

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn project_lcm_files() -> Vec<PathBuf> {
    Schema::lcm_files_in(&manifest().join("../lcmtypes/lcm")).expect("project .lcm files")
}

fn edge_lcm_files() -> Vec<PathBuf> {
    Schema::lcm_files_in(&manifest().join("tests/data")).expect("edge-case .lcm files")
}

fn reference_dir() -> PathBuf {
    std::env::var_os("FOOTHOLD_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| manifest().join("../../shared/reference"))
}

/// Run lcm-gen --python into a fresh temp dir.
fn lcm_gen_python(files: &[PathBuf]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = Command::new("lcm-gen")
        .arg("--python")
        .arg("--ppath")
        .arg(dir.path())
        .args(files)
        .output()
        .unwrap_or_else(|e| panic!("cannot run lcm-gen ({e}): apt-get install liblcm-bin"));
    assert!(
        out.status.success(),
        "lcm-gen failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

fn peer(ppath: &Path, args: &[&str]) -> String {
    let out = Command::new("python3")
        .arg(manifest().join("tests/py/lcm_peer.py"))
        .arg(ppath)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 ({e}): apt-get install python3"));
    assert!(
        out.status.success(),
        "python peer failed for {args:?}:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

fn check_fingerprints(files: &[PathBuf]) -> usize {
    let schema = Schema::from_files(files).expect("parse");
    let ppath = lcm_gen_python(files);
    let names: Vec<String> = schema.structs().iter().map(|s| s.name.full()).collect();
    let args: Vec<&str> = std::iter::once("fingerprints")
        .chain(names.iter().map(|s| s.as_str()))
        .collect();
    let out = peer(ppath.path(), &args);
    let mut n = 0;
    for line in out.lines() {
        let (name, hex) = line.split_once(' ').expect("TYPE HEX");
        let theirs = u64::from_str_radix(hex, 16).expect("hex");
        let ours = schema.fingerprint_of(name).expect("known type");
        assert_eq!(
            ours, theirs,
            "{name}: ours {ours:016x}, lcm-gen {theirs:016x}"
        );
        n += 1;
    }
    assert_eq!(n, names.len(), "lcm-gen reported every type");
    n
}

#[test]
fn project_fingerprints_equal_lcm_gen() {
    let n = check_fingerprints(&project_lcm_files());
    assert!(n >= 20, "only {n} project types");
}

#[test]
fn edge_case_fingerprints_equal_lcm_gen() {
    let mut files = edge_lcm_files();
    files.extend(
        Schema::lcm_files_in(&manifest().join("tests/data/fingerprint_only"))
            .expect("hex-dim file"),
    );
    check_fingerprints(&files);
}

#[test]
fn reference_probe_fingerprints_equal_lcm_gen() {
    let files = Schema::lcm_files_in(&reference_dir().join("lcm"))
        .expect("reference dir: set FOOTHOLD_REFERENCE to ../shared/reference");
    check_fingerprints(&files);
}

/// Random values of every type, encoded by our TypeDb, must decode in the
/// official Python code to the same value and re-encode to the same bytes.
fn check_python_roundtrip(files: &[PathBuf], seeds: u64) {
    let db = TypeDb::from_files(files).expect("parse");
    let ppath = lcm_gen_python(files);
    let tmp = tempfile::tempdir().expect("temp dir");
    let set = SampleSettings::default();
    for s in db.schema().structs() {
        for seed in 0..seeds {
            let mut rng = Rng::new(seed * 7919 + 1);
            let value = random_value(db.schema(), s, &mut rng, &set);
            let name = s.name.full();
            let bytes = db.encode(&name, &value).expect("encode");
            let hexfile = tmp.path().join("msg.hex");
            std::fs::write(&hexfile, hex(&bytes)).expect("write");
            let out = peer(
                ppath.path(),
                &["roundtrip", &name, hexfile.to_str().expect("utf-8 path")],
            );
            let got: serde_json::Value = serde_json::from_str(&out).expect("peer JSON");
            assert_eq!(
                got["hex"].as_str(),
                Some(hex(&bytes).as_str()),
                "{name} seed {seed}: Python re-encoding differs"
            );
            assert_eq!(
                got["value"], value,
                "{name} seed {seed}: Python decoded a different value"
            );
            assert_eq!(
                db.decode_as(&name, &bytes).expect("decode"),
                value,
                "{name} seed {seed}"
            );
        }
    }
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

#[test]
fn edge_case_encodings_equal_lcm_gen_python() {
    check_python_roundtrip(&edge_lcm_files(), 4);
}

#[test]
fn project_encodings_equal_lcm_gen_python() {
    check_python_roundtrip(&project_lcm_files(), 2);
}
