//! Unit tests that need the internals.
