//! optcon's pictures, from plain data: no solver, model or file format is
//! known here.
//!
//! - [`plot`]: line plots, stacked areas and paths in the plane as SVG;
//! - [`stick`]: the stick figure of a planar chain, as a still of
//!   superposed poses (the thesis' "movement pattern") and as an animation
//!   with a time slider and play/pause;
//! - [`html`]: one self-contained HTML page (no network, no CDN) of
//!   sections holding text, tables, plots and animations.
//!
//! ```
//! use report::plot::{Plot, Series};
//! let t: Vec<f64> = (0..=10).map(|i| i as f64 / 10.0).collect();
//! let q: Vec<f64> = t.iter().map(|t| t * t).collect();
//! let svg = Plot::lines("shoulder", "t [s]", "q [rad]", vec![Series::new("q1", t, q)]).svg();
//! assert!(svg.starts_with("<svg") && svg.contains("shoulder"));
//! ```
#![warn(missing_docs)]

pub mod html;
pub mod plot;
pub mod stick;
pub mod svg;
pub mod ticks;
