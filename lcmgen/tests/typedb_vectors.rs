//! The runtime type database turns the official vectors' JSON values into
//! exactly the official bytes, and the bytes back into the same JSON.

use lcmgen::TypeDb;
use serde_json::Value;
use std::path::PathBuf;

fn reference_dir() -> PathBuf {
    std::env::var_os("FOOTHOLD_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference"))
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex"))
        .collect()
}

#[test]
fn json_bytes_round_trip_of_official_vectors() {
    let dir = reference_dir();
    let db =
        TypeDb::from_dir(&dir.join("lcm")).expect("reference .lcm files (set FOOTHOLD_REFERENCE)");
    let text = std::fs::read_to_string(dir.join("lcm/vectors.json")).expect("vectors.json");
    let doc: Value = serde_json::from_str(&text).expect("JSON");
    let vectors = doc["vectors"].as_array().expect("vectors");
    assert!(!vectors.is_empty());
    for v in vectors {
        let name = v["type"].as_str().expect("type");
        let hex = unhex(v["hex"].as_str().expect("hex"));
        let fp = u64::from_str_radix(v["fingerprint"].as_str().expect("fp"), 16).expect("fp hex");
        assert_eq!(db.fingerprint(name), Some(fp), "{name}");
        assert_eq!(
            db.by_fingerprint(fp).map(|s| s.name.full()),
            Some(name.to_string())
        );
        assert_eq!(
            db.encode(name, &v["values"]).expect("encode"),
            hex,
            "{name}: JSON -> bytes"
        );
        let (s, value) = db.decode(&hex).expect("decode");
        assert_eq!(s.name.full(), name);
        assert_eq!(value, v["values"], "{name}: bytes -> JSON");
    }
}

#[test]
fn length_fields_may_be_omitted_but_must_agree() {
    let dir = reference_dir();
    let db = TypeDb::from_dir(&dir.join("lcm")).expect("reference .lcm files");
    let text = std::fs::read_to_string(dir.join("lcm/vectors.json")).expect("vectors.json");
    let doc: Value = serde_json::from_str(&text).expect("JSON");
    let v = doc["vectors"]
        .as_array()
        .expect("vectors")
        .iter()
        .find(|v| v["type"] == "probe.sample_t")
        .expect("sample");
    let full = db.encode("probe.sample_t", &v["values"]).expect("encode");
    let mut no_len = v["values"].clone();
    for k in ["npts", "nblob", "rows"] {
        no_len.as_object_mut().expect("object").remove(k);
    }
    assert_eq!(db.encode("probe.sample_t", &no_len).expect("encode"), full);
    let mut wrong = v["values"].clone();
    wrong["npts"] = Value::from(5);
    let e = db.encode("probe.sample_t", &wrong).unwrap_err().to_string();
    assert!(e.contains(".pts") && e.contains("size says 5"), "{e}");
    let mut bad = v["values"].clone();
    bad["mode"] = Value::from(300);
    assert!(db
        .encode("probe.sample_t", &bad)
        .unwrap_err()
        .to_string()
        .contains("mode"));
    assert!(db.encode("probe.nope_t", &v["values"]).is_err());
}
