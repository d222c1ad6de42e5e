//! estimator (placeholder until its issue lands).
