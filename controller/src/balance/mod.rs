//! Balance: the ICP reference from upcoming footsteps, the CMP feedback law (paper §IV;
//! DESIGN §4) and the CoM height set-point, capped where a support leg would stretch
//! straight.

pub mod cmp_law;
pub mod com_height;
pub mod icp_plan;
pub mod leg_stretch;
pub mod lunging;

pub use cmp_law::{CmpLaw, CmpLawSettings};
pub use com_height::{ComHeight, ComHeightSettings};
pub use icp_plan::{CmpSegment, IcpPlan, IcpReference};
pub use lunging::{Lunging, LungingSettings};
