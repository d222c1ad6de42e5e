//! The official encodings in <reference>/lcm/vectors.json (made by lcm-gen's
//! Python code) are produced byte for byte by the Rust types our generator
//! emits for <reference>/lcm/*.lcm, and decode back to the same values.

#[allow(dead_code)]
mod probe_types {
    include!(concat!(env!("OUT_DIR"), "/probe.rs"));
}

use lcm_codec::Message;
use probe_types::probe::{point_t, sample_t};
use serde_json::Value;
use std::path::PathBuf;

fn vectors() -> Vec<Value> {
    let dir = std::env::var_os("FOOTHOLD_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference")
        });
    let path = dir.join("lcm/vectors.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; set FOOTHOLD_REFERENCE to the reference directory",
            path.display()
        )
    });
    let v: Value = serde_json::from_str(&text).expect("vectors.json is JSON");
    v["vectors"].as_array().expect("vectors array").clone()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex"))
        .collect()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn point(v: &Value) -> point_t {
    point_t {
        x: v["x"].as_f64().expect("x"),
        y: v["y"].as_f64().expect("y"),
    }
}

/// Build the typed value from the vector's JSON, field by field.
fn sample(v: &Value) -> sample_t {
    let gains = f64s(&v["gains"]);
    let tags: Vec<String> = v["tags"]
        .as_array()
        .expect("tags")
        .iter()
        .map(|t| t.as_str().expect("str").to_string())
        .collect();
    sample_t {
        utime: v["utime"].as_i64().expect("utime"),
        name: v["name"].as_str().expect("name").into(),
        npts: v["npts"].as_i64().expect("npts") as i32,
        pts: v["pts"]
            .as_array()
            .expect("pts")
            .iter()
            .map(point)
            .collect(),
        gains: [gains[0] as f32, gains[1] as f32, gains[2] as f32],
        nblob: v["nblob"].as_i64().expect("nblob") as i16,
        blob: v["blob"]
            .as_array()
            .expect("blob")
            .iter()
            .map(|b| b.as_u64().expect("byte") as u8)
            .collect(),
        ok: v["ok"].as_bool().expect("ok"),
        mode: v["mode"].as_i64().expect("mode") as i8,
        tags: [tags[0].clone(), tags[1].clone()],
        rows: v["rows"].as_i64().expect("rows") as i32,
        mat: v["mat"]
            .as_array()
            .expect("mat")
            .iter()
            .map(|r| {
                let r = f64s(r);
                [r[0], r[1]]
            })
            .collect(),
        origin: point(&v["origin"]),
    }
}

fn check<T: Message + PartialEq + std::fmt::Debug>(vector: &Value, msg: T) {
    let hex = unhex(vector["hex"].as_str().expect("hex"));
    let fp = u64::from_str_radix(vector["fingerprint"].as_str().expect("fingerprint"), 16)
        .expect("fp hex");
    assert_eq!(T::FINGERPRINT, fp, "{}", T::TYPE_NAME);
    assert_eq!(
        msg.encode().expect("encode"),
        hex,
        "{} encoding",
        T::TYPE_NAME
    );
    assert_eq!(msg.encoded_size(), hex.len());
    assert_eq!(
        T::decode(&hex).expect("decode"),
        msg,
        "{} decoding",
        T::TYPE_NAME
    );
    // Reusing a buffer appends exactly the same bytes.
    let mut buf = vec![0xAA];
    msg.encode_into(&mut buf).expect("encode_into");
    assert_eq!(&buf[1..], &hex[..]);
}

#[test]
fn every_reference_vector_encodes_and_decodes() {
    let vs = vectors();
    assert!(!vs.is_empty());
    for v in &vs {
        match v["type"].as_str().expect("type") {
            "probe.sample_t" => check(v, sample(&v["values"])),
            "probe.point_t" => check(v, point(&v["values"])),
            other => panic!("vector for a type the probe files do not declare: {other}"),
        }
    }
}

#[test]
fn inconsistent_length_field_is_an_encode_error() {
    let v = vectors();
    let mut s = sample(
        &v.iter()
            .find(|x| x["type"] == "probe.sample_t")
            .expect("sample vector")["values"],
    );
    s.npts += 1;
    let e = s.encode().unwrap_err();
    assert!(e.to_string().contains("probe.sample_t.pts"), "{e}");
    let mut buf = vec![1, 2, 3];
    assert!(s.encode_into(&mut buf).is_err());
    assert_eq!(
        buf,
        [1, 2, 3],
        "a failed encode leaves the buffer as it was"
    );
    s.npts = -1;
    s.pts.clear();
    assert!(s.encode().is_err());
}
