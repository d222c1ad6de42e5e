//! Balance: the ICP reference from upcoming footsteps and the CMP feedback law
//! (paper §IV; DESIGN §4).

pub mod cmp_law;
pub mod icp_plan;
pub mod lunging;

pub use cmp_law::{CmpLaw, CmpLawSettings};
pub use icp_plan::{CmpSegment, IcpPlan, IcpReference};
pub use lunging::{Lunging, LungingSettings};
