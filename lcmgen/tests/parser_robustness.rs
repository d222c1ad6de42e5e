//! The parser and schema builder return errors on any text, never panic.

use proptest::prelude::*;

fn edge_sources() -> Vec<String> {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    lcmgen::Schema::lcm_files_in(&dir)
        .expect("edge files")
        .iter()
        .map(|p| std::fs::read_to_string(p).expect("read"))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(s in "\\PC{0,200}") {
        let _ = lcmgen::Schema::from_sources(&[("fuzz.lcm", s.as_str())]);
    }

    #[test]
    fn token_soup_never_panics(toks in proptest::collection::vec(prop_oneof![
        Just("package"), Just("struct"), Just("const"), Just("{"), Just("}"), Just("["), Just("]"),
        Just(";"), Just(","), Just("="), Just("int32_t"), Just("double"), Just("string"), Just("x"),
        Just("n"), Just("p.t"), Just("0x10"), Just("-1"), Just("1e-3"), Just("//c\n"), Just("/*"), Just("*/"),
    ], 0..60)) {
        let _ = lcmgen::Schema::from_sources(&[("soup.lcm", toks.join(" "))]);
    }

    /// Real files with a random range deleted.
    #[test]
    fn damaged_files_never_panic(file in 0usize..4, start in 0usize..2000, len in 0usize..40) {
        let srcs = edge_sources();
        let s = &srcs[file % srcs.len()];
        let chars: Vec<char> = s.chars().collect();
        let a = start.min(chars.len());
        let b = (a + len).min(chars.len());
        let damaged: String = chars[..a].iter().chain(&chars[b..]).collect();
        let mut all: Vec<(String, String)> = srcs.iter().enumerate().map(|(i, t)| (format!("f{i}.lcm"), t.clone())).collect();
        all[file % srcs.len()].1 = damaged;
        let _ = lcmgen::Schema::from_sources(&all);
    }
}
