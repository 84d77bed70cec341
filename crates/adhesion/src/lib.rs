//! The low-adhesion detection toolkit as a library (as ripgrep's `grep` crate is
//! ripgrep's): the one simulate → estimate → classify chain and everything built on it —
//! sweeps, classifier training, scores and reports, the CSV schema, input checks — so that
//! a Rust program, a notebook or the Python package runs exactly what the command line
//! runs. `adhesion-cli` is a thin front end over this crate (args → config → library call
//! → print).
//!
//! | module | what |
//! |---|---|
//! | [`analysis`] | the signal methods (PSD, wavelet, regressor, traction, compare, PCA) on CSV columns |
//! | [`chain`] | the one per-sample [`Chain`] and the driver [`run_scenario`] with its [`Observer`]s |
//! | [`design`] | the estimator design a chain runs (one prior or a speed schedule) |
//! | [`scenarios`] | the main job, sweep cases, training runs |
//! | [`scores`] | R² and classification scores ([`scores::Scorer`], [`scores::evaluate_csv`]) |
//! | [`report`] | reports and tables as values |
//! | [`stream`] | estimate and classify CSV input row by row |
//! | [`sweep`] | grids of cases in parallel, summary rows, resume, merge |
//! | [`train`] | calibration from training runs |
//! | [`schema`] | every CSV layout |
//! | [`input`] | plausibility and uniform-time checks shared by every reader |
//! | [`io`] | the CSV reader, atomic output, TOML loaders (the only module touching files) |
//! | [`error`] | the one error type |
//!
//! The shortest use — simulate the main job, run the chain sample by sample, score it —
//! is `examples/pipeline.rs` (`cargo run --release -p adhesion --example pipeline`; the
//! test `the_example_classifies_the_main_job_like_run` runs it):
//!
//! ```no_run
#![doc = include_str!("../examples/pipeline.rs")]
//! ```

pub mod analysis;
pub mod chain;
pub mod design;
pub mod error;
pub mod input;
pub mod io;
pub mod report;
pub mod scenarios;
pub mod schema;
pub mod scores;
pub mod stream;
pub mod sweep;
pub mod train;

pub use chain::{Chain, ChainOutput, Feed, Observer, run_scenario};
pub use design::{CreepForceFilter, CreepForceSmoother, EstimatorDesign, PriorChoice};
pub use error::{Error, Result, ResultExt};
