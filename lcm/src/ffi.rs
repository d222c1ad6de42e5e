//! Raw bindgen output for `<lcm/lcm.h>`. Everything here is `unsafe`; the
//! safe API in this crate is the only intended user.
#![allow(
    non_camel_case_types,
    non_upper_case_globals,
    non_snake_case,
    dead_code
)]
#![allow(clippy::all)]

include!(concat!(env!("OUT_DIR"), "/lcm_bindings.rs"));
