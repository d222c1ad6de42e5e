//! Arbitrary text through the .lcm parser and schema builder: errors, never panics.
//!
//! RUSTC_BOOTSTRAP=1 cargo fuzz run parse_lcm   (from /work/main/fuzz)
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = lcmgen::Schema::from_sources(&[("fuzz.lcm", text)]);
    }
});
