//! controller: the momentum-based whole-body QP (paper §II), with the walking state machine
//! and process I/O to come.

pub mod wbc;
