//! Hostile bytes: random data, truncations and forged length fields fed to
//! every generated decoder and to the TypeDb give errors, never panics. Also
//! cross-checks generated code against the TypeDb on random valid messages,
//! and round-trips a message far larger than one UDP datagram.

#[allow(dead_code)]
mod edge_types {
    include!(concat!(env!("OUT_DIR"), "/edge.rs"));
}

use lcm_codec::{Message, TypeInfo};
use lcmgen::sample::{random_value, Rng, SampleSettings};
use lcmgen::TypeDb;
use proptest::prelude::*;
use std::path::PathBuf;

/// (generated types, the TypeDb over the same .lcm files)
fn suites() -> Vec<(&'static [TypeInfo], TypeDb)> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    vec![
        (
            lcmtypes::ALL_TYPES,
            TypeDb::from_dir(&manifest.join("lcm")).expect("project types"),
        ),
        (
            edge_types::ALL_TYPES,
            TypeDb::from_dir(&manifest.join("../lcmgen/tests/data")).expect("edge types"),
        ),
    ]
}

/// Valid encodings of every type: random values through the TypeDb.
fn valid_messages(seeds: u64) -> Vec<(TypeInfo, Vec<u8>)> {
    let mut out = Vec::new();
    for (types, db) in suites() {
        for ti in types {
            let s = db.by_name(ti.name).expect("same types in both");
            for seed in 0..seeds {
                let v = random_value(
                    db.schema(),
                    s,
                    &mut Rng::new(seed + 11),
                    &SampleSettings::default(),
                );
                out.push((*ti, db.encode(ti.name, &v).expect("encode")));
            }
        }
    }
    out
}

#[test]
fn generated_code_agrees_with_typedb() {
    let suites = suites();
    for (types, db) in &suites {
        assert_eq!(types.len(), db.schema().structs().len());
        for ti in *types {
            assert_eq!(db.fingerprint(ti.name), Some(ti.fingerprint), "{}", ti.name);
            // Default values encode the same way through both.
            let def = (ti.encode_default)();
            let v = db
                .decode_as(ti.name, &def)
                .expect("TypeDb decodes the default");
            assert_eq!(db.encode(ti.name, &v).expect("re-encode"), def);
        }
    }
    for (ti, bytes) in valid_messages(8) {
        assert_eq!(
            (ti.decode_reencode)(&bytes).as_deref(),
            Ok(&bytes[..]),
            "{}",
            ti.name
        );
    }
}

#[test]
fn every_truncation_is_an_error() {
    let dbs = suites();
    for (ti, bytes) in valid_messages(3) {
        let db = &dbs
            .iter()
            .find(|(t, _)| t.iter().any(|x| x.name == ti.name))
            .expect("suite")
            .1;
        for cut in 0..bytes.len() {
            assert!(
                (ti.decode_reencode)(&bytes[..cut]).is_err(),
                "{} cut at {cut}",
                ti.name
            );
            assert!(
                db.decode_as(ti.name, &bytes[..cut]).is_err(),
                "{} cut at {cut}",
                ti.name
            );
        }
        // one extra byte is an error too
        let mut long = bytes.clone();
        long.push(0);
        assert!((ti.decode_reencode)(&long).is_err());
        assert!(db.decode(&long).is_err());
    }
}

#[test]
fn forged_lengths_are_errors() {
    use lcmtypes::bot_core::robot_state_t;
    let mut m = robot_state_t {
        num_joints: 2,
        joint_name: vec!["a".into(), "b".into()],
        joint_position: vec![1.0; 2],
        joint_velocity: vec![2.0; 2],
        joint_effort: vec![3.0; 2],
        ..Default::default()
    };
    let good = m.encode().expect("encode");
    let at = 8 + 8 + 56 + 48; // num_joints
    for forged in [i16::MAX, -1, i16::MIN, 3] {
        let mut b = good.clone();
        b[at..at + 2].copy_from_slice(&forged.to_be_bytes());
        let e = robot_state_t::decode(&b).unwrap_err().to_string();
        assert!(!e.is_empty());
    }
    // a string length field claiming 2 GB
    let mut b = good.clone();
    b[at + 2..at + 6].copy_from_slice(&i32::MAX.to_be_bytes());
    assert!(robot_state_t::decode(&b)
        .unwrap_err()
        .to_string()
        .contains("exceeds"));
    m.num_joints = 3;
    assert!(m.encode().is_err());
}

#[test]
fn message_over_64k_round_trips() {
    use lcmtypes::foothold::{terrain_map_t, terrain_object_t};
    let objects: Vec<terrain_object_t> = (0..1500)
        .map(|i| terrain_object_t {
            id: i,
            kind: terrain_object_t::KIND_BLOCK,
            size: [0.4, 0.2, 0.15 + i as f64 * 1e-3],
            ..Default::default()
        })
        .collect();
    let m = terrain_map_t {
        utime: 42,
        map_id: 7,
        num_objects: objects.len() as i32,
        objects,
        ..Default::default()
    };
    let bytes = m.encode().expect("encode");
    assert!(bytes.len() > 64 * 1024, "{} bytes", bytes.len());
    assert_eq!(bytes.len(), m.encoded_size());
    assert_eq!(terrain_map_t::decode(&bytes).expect("decode"), m);
    let db = &suites()[0].1;
    let v = db
        .decode_as("foothold.terrain_map_t", &bytes)
        .expect("TypeDb decode");
    assert_eq!(v["objects"][1499]["id"], 1499);
    assert_eq!(
        db.encode("foothold.terrain_map_t", &v)
            .expect("TypeDb encode"),
        bytes
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// Random bodies behind every type's own fingerprint.
    #[test]
    fn random_bodies_never_panic(body in proptest::collection::vec(any::<u8>(), 0..600), pick in any::<u16>()) {
        for (types, db) in suites() {
            let ti = types[pick as usize % types.len()];
            let mut b = ti.fingerprint.to_be_bytes().to_vec();
            b.extend_from_slice(&body);
            let generated = (ti.decode_reencode)(&b);
            let runtime = db.decode_as(ti.name, &b);
            prop_assert_eq!(generated.is_ok(), runtime.is_ok(), "{} disagree", ti.name);
            if let (Ok(bytes), Ok(value)) = (generated, runtime) {
                // Both read the same message: the JSON re-encodes to the same
                // bytes (NaN, which JSON holds as null, aside).
                let from_json = db.encode(ti.name, &value).expect("decoded value re-encodes");
                if !value.to_string().contains("null") {
                    prop_assert_eq!(from_json, bytes);
                }
            }
        }
    }

    /// Valid messages with bytes overwritten by huge or negative lengths.
    #[test]
    fn mutated_messages_never_panic(seed in 0u64..1000, pos in any::<u32>(), word in prop_oneof![
        Just(0x7fff_ffffu32), Just(0xffff_ffffu32), Just(0x8000_0000u32), Just(0x0000_ffffu32), any::<u32>()
    ]) {
        let suites = suites();
        for (types, db) in &suites {
            let ti = types[seed as usize % types.len()];
            let s = db.by_name(ti.name).expect("type");
            let v = random_value(db.schema(), s, &mut Rng::new(seed), &SampleSettings::default());
            let mut b = db.encode(ti.name, &v).expect("encode");
            if b.len() > 12 {
                let p = 8 + pos as usize % (b.len() - 11);
                b[p..p + 4].copy_from_slice(&word.to_be_bytes());
            }
            let gen = (ti.decode_reencode)(&b);
            let dbr = db.decode_as(ti.name, &b);
            prop_assert_eq!(gen.is_ok(), dbr.is_ok(), "{} disagree", ti.name);
        }
    }
}

#[test]
fn hostile_nesting_is_an_error_not_a_stack_overflow() {
    use edge_types::edge::tree_t;
    let mut b = tree_t::FINGERPRINT.to_be_bytes().to_vec();
    for _ in 0..100_000 {
        b.extend_from_slice(&[0, 0, 0, 1, 0]); // label ""
        b.extend_from_slice(&[0, 1]); // n = 1: one kid, one payload
    }
    let e = tree_t::decode(&b).unwrap_err();
    assert!(matches!(e, lcm_codec::DecodeError::TooDeep { .. }), "{e}");
    let db = &suites()[1].1;
    let e = db.decode_as("edge.tree_t", &b).unwrap_err().to_string();
    assert!(e.contains("deeper"), "{e}");
    // A legitimately nested tree within the limit decodes.
    let mut t = tree_t::default();
    for _ in 0..10 {
        t = tree_t {
            label: "node".into(),
            n: 1,
            kids: vec![t],
            payload: vec![Default::default()],
        };
    }
    let bytes = t.encode().expect("encode");
    assert_eq!(tree_t::decode(&bytes).expect("decode"), t);
    assert_eq!(
        db.encode(
            "edge.tree_t",
            &db.decode_as("edge.tree_t", &bytes).expect("db decode")
        )
        .expect("db encode"),
        bytes
    );
}
