//! The integration tests of `vehicle-dynamics` in one test binary (issue #17: one link instead of
//! 5, and the tests of every file share the test harness's threads). Each file is a
//! module: `cargo test -p vehicle-dynamics --test integration <file>::` runs one file's tests.

mod curving;
mod model;
mod prop_energy;
mod sensor_errors;
mod simulation;
