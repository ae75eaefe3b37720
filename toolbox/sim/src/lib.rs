//! The vehicle simulation framework: the [`Vehicle`] interface every nonlinear model implements,
//! integrators, trim, numerical linearisation with static condensation, actuator and sensor models
//! and the CSV log writer. The vehicles themselves live in `idtool-vehicles`.
#![deny(missing_docs)]

pub mod vehicle;

pub use vehicle::{Event, Signal, Vehicle};
