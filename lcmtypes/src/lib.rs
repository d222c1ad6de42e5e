//! The project's LCM message types, generated at build time by our `lcmgen`
//! from `lcm/*.lcm`: `lcmtypes::bot_core::*` (wire-identical to DRC-era
//! bot_core) and `lcmtypes::foothold::*`.
//!
//! ```
//! use lcmtypes::{bot_core::robot_state_t, Message};
//! let mut m = robot_state_t::default();
//! m.num_joints = 1;
//! m.joint_name = vec!["back_bkz".into()];
//! m.joint_position = vec![0.1];
//! m.joint_velocity = vec![0.0];
//! m.joint_effort = vec![0.0];
//! let bytes = m.encode().unwrap();
//! assert_eq!(robot_state_t::decode(&bytes).unwrap(), m);
//! ```

pub use lcm_codec::{DecodeError, EncodeError, Message, TypeInfo};

include!(concat!(env!("OUT_DIR"), "/lcmtypes.rs"));

/// Directory holding the `.lcm` files these types were generated from (for
/// the runtime type database and the lcm-spy jar).
pub const LCM_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/lcm");

/// The `.lcm` files these types were generated from, sorted.
pub fn lcm_files() -> std::io::Result<Vec<std::path::PathBuf>> {
    let mut v: Vec<_> = std::fs::read_dir(LCM_DIR)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "lcm"))
        .collect();
    v.sort();
    Ok(v)
}
