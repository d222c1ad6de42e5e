//! lcm (placeholder until its issue lands).
