//! Tests of the WRFV against the digest oracles (being written).
