//! Feeds arbitrary bytes to every generated decoder and to the TypeDb.
//! The first input byte picks the type; the fingerprint is that type's own,
//! so the fuzzer reaches the field decoders. Decoders must return errors,
//! never panic; and generated code and TypeDb must agree on validity.
//!
//! RUSTC_BOOTSTRAP=1 cargo fuzz run decode_any   (from /work/main/fuzz)
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fn db() -> &'static lcmgen::TypeDb {
    static DB: OnceLock<lcmgen::TypeDb> = OnceLock::new();
    DB.get_or_init(|| {
        lcmgen::TypeDb::from_dir(std::path::Path::new(lcmtypes::LCM_DIR))
            .expect("project .lcm files")
    })
}

fn has_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => true,
        serde_json::Value::Array(a) => a.iter().any(has_null),
        serde_json::Value::Object(o) => o.values().any(has_null),
        _ => false,
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, body)) = data.split_first() else {
        return;
    };
    let types = lcmtypes::ALL_TYPES;
    let ti = types[pick as usize % types.len()];
    let mut msg = ti.fingerprint.to_be_bytes().to_vec();
    msg.extend_from_slice(body);
    let generated = (ti.decode_reencode)(&msg);
    let runtime = db().decode_as(ti.name, &msg);
    assert_eq!(
        generated.is_ok(),
        runtime.is_ok(),
        "{}: generated and TypeDb disagree",
        ti.name
    );
    if let (Ok(bytes), Ok(value)) = (generated, runtime) {
        let from_json = db()
            .encode(ti.name, &value)
            .expect("a decoded value re-encodes");
        if has_null(&value) {
            // NaN becomes JSON null and comes back as the canonical NaN, so
            // only require that the result is valid.
            assert!((ti.decode_reencode)(&from_json).is_ok());
        } else {
            // Re-encoding from JSON gives what the generated code re-encodes.
            assert_eq!(from_json, bytes, "{}", ti.name);
        }
    }
    // Raw bytes without a forced fingerprint, too.
    let _ = db().decode(data);
});
