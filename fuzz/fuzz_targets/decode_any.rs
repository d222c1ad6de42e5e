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
    DB.get_or_init(|| lcmgen::TypeDb::from_dir(std::path::Path::new(lcmtypes::LCM_DIR)).expect("project .lcm files"))
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, body)) = data.split_first() else { return };
    let types = lcmtypes::ALL_TYPES;
    let ti = types[pick as usize % types.len()];
    let mut msg = ti.fingerprint.to_be_bytes().to_vec();
    msg.extend_from_slice(body);
    let generated = (ti.decode_reencode)(&msg);
    let runtime = db().decode_as(ti.name, &msg);
    assert_eq!(generated.is_ok(), runtime.is_ok(), "{}: generated and TypeDb disagree", ti.name);
    if let (Ok(bytes), Ok(value)) = (generated, runtime) {
        // Re-encoding from JSON gives what the generated code re-encodes.
        assert_eq!(db().encode(ti.name, &value).ok(), Some(bytes));
    }
    // Raw bytes without a forced fingerprint, too.
    let _ = db().decode(data);
});
