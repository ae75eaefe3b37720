//! Frequency-domain identification as CIFER does it: the cost J, NAVFIT transfer-function /
//! LOES fits, DERIVID state-space fits with Cramér–Rao bounds and insensitivities, structure
//! reduction, and VERIFY time-domain checks.
//!
//! Frequency responses come from `idtool-freqresp`; this crate fits models to them. Loading logs
//! and writing files belong to the binary.
#![deny(missing_docs)]

pub mod accuracy;
pub mod case;
pub mod cost;
pub mod derivid;
pub mod error;
pub mod expr;
pub mod lm;
pub mod loes;
pub mod verify;

pub use error::IdentError;
pub use lm::Status;
