//! End-to-end tests of the idtool binary.
