//! CONDUIT-style multi-phase tuning of a controller's design parameters against graded specs.
//!
//! A [`TuneProblem`] names its design parameters and, for a design x and a design margin, returns
//! one [`SpecScore`] per spec and axis. Scores follow the project's convention: n = 1 on the
//! Level 1/2 boundary, n = 2 on the Level 2/3 boundary, n < 1 inside Level 1 (continuous, no
//! floor); objective scores are costs to minimise. The tuner then runs CONDUIT's phases
//! (Tischler et al. 2017, ch. 6), each an SQP ([`idtool_optim`]) over the normalised design:
//!
//! 1. **hard**: min max of the hard scores, until every hard score ≤ 1;
//! 2. **soft**: min max of the soft scores subject to hard ≤ 1, until every soft score ≤ 1;
//! 3. **objectives**: min Σ wᵢ·objectiveᵢ subject to hard ≤ 1 and soft ≤ 1;
//!
//! then the design-margin search: the largest margin (every Level boundary pushed that fraction
//! deeper into Level 1) at which hard and soft specs can still all be brought to ≤ 1. Multi-start
//! is deterministic (the given start plus a seeded Latin hypercube), a [`MultiCase`] requires
//! every spec on every case (cases evaluated in parallel), and [`shard`] splits the starts into
//! slices whose merge equals the single run bit for bit.
//!
//! Outcomes are [`Status`] values from `idtool_optim` (converged, infeasible with the limiting
//! specs named, iteration limit, …); only malformed input is a [`TuneError`]. Results are
//! bit-identical on rerun provided `evaluate` is deterministic.
//!
//! ```
//! use idtool_tune::{DesignParameter, Role, SpecScore, Status, TuneError, TuneProblem, TuneSettings, Tuner};
//! // A proportional gain k on an integrator, crossover ω_c = k: the hard spec wants ω_c ≥ 2 rad/s
//! // (Level 2 from 1 rad/s), the cost is k itself, so the least-cost Level-1 design is k = 2.
//! struct Loop(Vec<DesignParameter>);
//! impl TuneProblem for Loop {
//!     fn parameters(&self) -> &[DesignParameter] { &self.0 }
//!     fn evaluate(&self, x: &[f64], margin: f64) -> Result<Vec<SpecScore>, TuneError> {
//!         let floor = 2.0 * (1.0 + margin);
//!         Ok(vec![
//!             SpecScore::new("CrsFloor", "roll", Role::Hard, idtool_tune::score::linear(x[0], floor, 0.5 * floor)),
//!             SpecScore::new("GainCost", "roll", Role::Objective, x[0]),
//!         ])
//!     }
//! }
//! let problem = Loop(vec![DesignParameter::new("k", "1/s", 0.5, 0.1, 10.0)]);
//! let settings = TuneSettings { starts: 2, ..TuneSettings::default() };
//! let out = Tuner::new(settings).tune(&problem, &|_| {}).unwrap();
//! assert_eq!(out.status, Status::Converged);
//! // (k sits the Level-1 tolerance, 1e-6 in score, inside the boundary.)
//! assert!(out.x[0] > 2.0 && out.x[0] - 2.0 < 1e-5);
//! // Boundaries can be pushed until k hits its bound: 2(1 + m) = 10 at m = 4 > the search's 100 %.
//! assert_eq!(out.design_margin.unwrap().margin, 1.0);
//! ```
#![deny(missing_docs)]

pub mod cases;
pub mod error;
pub mod history;
mod number;
pub mod parameter;
mod phase;
pub mod problem;
pub mod score;
pub mod shard;
pub mod starts;
pub mod tuner;

pub use cases::MultiCase;
pub use error::TuneError;
pub use history::{History, HistoryRow};
pub use idtool_optim::Status;
pub use parameter::DesignParameter;
pub use problem::TuneProblem;
pub use score::{Role, SpecScore};
pub use shard::{Shard, ShardResult};
pub use tuner::{DesignMargin, LimitingSpec, MarginSearch, Phase, PhaseRecord, Progress, StartOutcome, TuneOutcome, TuneSettings, Tuner};
