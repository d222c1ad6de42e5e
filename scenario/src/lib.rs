//! scenario (placeholder until its issue lands).
