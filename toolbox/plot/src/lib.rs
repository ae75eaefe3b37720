//! SVG figures for idtool: Bode plots with coherence, Nichols charts with the 6 dB / 45°
//! exclusion zone, stacked time histories, x–y plots, colour maps and ADS-33 Level charts.
//!
//! Every function returns the SVG document as a `String` so the caller writes it atomically; the
//! same input gives byte-identical output (the font is embedded, DejaVu Sans, registered once).
//! Frequencies are in rad/s and drawn on logarithmic axes with decade ticks computed here
//! (plotters 0.3.7 drops decades); phase is in degrees, unwrapped per trace. Non-finite points are
//! skipped; nothing to draw at all is a [`PlotError`].
//!
//! Where things are: `freq` (Bode, Nichols, [`BodeTrace`], [`Marks`]), `lines` (time histories,
//! x–y plots), `map` (colour maps, ADS-33 Level charts), `axis` (tick computation, public as
//! [`Axis`], [`log_decades`]), `draw` (font, palette, panels, clipping, legends), `error`.
//! Figure sizes: Bode 900×760 (900×1000 with coherence), Nichols 860×680, time history 900 wide
//! and 200–260 px per panel, x–y 860×620, map 900×640, spec chart 820×620.
//!
//! ```
//! use idtool_plot::{BodeTrace, Marks, TraceKind, bode_svg};
//! use idtool_lti::{Complex64, Tf};
//!
//! let omega: Vec<f64> = (0..200).map(|k| 10f64.powf(-1.0 + 3.0 * k as f64 / 199.0)).collect();
//! let plant = Tf::new(vec![4.0], vec![1.0, 1.2, 4.0]).unwrap();
//! let trace = BodeTrace {
//!     label: "model".into(),
//!     omega: omega.clone(),
//!     response: omega.iter().map(|w| plant.eval(*w)).collect::<Vec<Complex64>>(),
//!     coherence: None,
//!     kind: TraceKind::Model,
//! };
//! let svg = bode_svg("pitch attitude", &[trace], &Marks::default()).unwrap();
//! assert!(svg.starts_with("<svg"));
//! ```
#![deny(missing_docs)]

mod axis;
mod bars;
mod draw;
mod error;
mod freq;
mod level_chart;
mod lines;
mod map;

pub use axis::{Axis, log_decades, log_minor};
pub use bars::bar_svg;
pub use error::PlotError;
pub use freq::{BodeTrace, Marks, TraceKind, bode_svg, nichols_svg};
pub use level_chart::{LevelArea, LevelAxis, LevelChart, LevelPoint, level_chart_svg};
pub use lines::{Line, Panel, XyLine, time_history_svg, xy_svg};
pub use map::{Region, SpecPoint, map_svg, spec_chart_svg, viridis};
