//! lcmgen (placeholder until its issue lands).
