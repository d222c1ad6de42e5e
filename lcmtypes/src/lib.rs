//! lcmtypes (placeholder until its issue lands).
