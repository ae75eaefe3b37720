//! Linear time-invariant models and their frequency-domain measures: the types every later stage
//! of idtool passes around (python-control's `tf`, `ss`, `frd`).
//!
//! Conventions: continuous time unless stated; frequencies in rad/s; phase in radians inside,
//! degrees only in fields whose name says `_deg`; polynomials in descending powers of s.
#![deny(missing_docs)]

pub mod error;
pub mod frd;
pub mod ss;
pub mod tf;

pub use error::LtiError;
pub use frd::Frd;
pub use num_complex::Complex64;
pub use ss::Ss;
pub use tf::Tf;
