//! The creep-force estimator: from the inertial sensors of a rail vehicle, the combined
//! creep + gravitational-stiffness lateral force and yaw torque at each wheelset, by a
//! static-gain Kalman filter on the vehicle model without its wheel/rail terms; and its
//! numerical core, the continuous algebraic Riccati equation (CARE), the matrix
//! exponential and exact discretisation.
//!
//! # What is modelled
//!
//! * [`design`]: the design model — `vehicle_dynamics::Vehicle::suspension_state_space`
//!   in deflection coordinates (the unobservable rigid-body lateral position, velocity
//!   and heading removed exactly), 25 states, plus one Gauss–Markov (or band-pass)
//!   lateral-force and yaw-torque state per wheelset; the 14 default sensors; PBH
//!   observability check. Never the wheel/rail terms, the adhesion label or the creep
//!   law.
//! * [`tuning`]: [`EstimatorTuning`] (TOML, validated): sensor noise, force prior.
//! * [`filter`]: [`EstimatorGains`] (CARE, exact discretisation, steady-state discrete
//!   filter from the DARE, computed once), the per-sample [`Estimator`] (no allocation,
//!   NaN policy: skip the update and keep predicting), the [`FixedLagSmoother`] for
//!   offline use, and [`r_squared`].
//! * [`schedule`]: speed scheduling — [`SpeedSchedule`] (TOML, design speed → force
//!   prior), [`ScheduledGains`] (one [`EstimatorGains`] per design speed, computed once)
//!   and [`ScheduledEstimator::update_at_speed`] (the filter of the nearest design speed,
//!   state kept across switches).
//! * [`plan`]: the planner — [`EstimatorDesign`] (vehicle + tuning + layout +
//!   [`PriorChoice`] `Fixed | Bundled | Schedule`, gains computed once) hands out
//!   [`CreepForceFilter`]s and [`CreepForceSmoother`]s that take the speed with each
//!   sample, one prior or a schedule alike; [`PriorChoice::resolve`] is the toolkit's
//!   prior rule.
//! * [`dare`]: the filter-form discrete Riccati equation by structured doubling.
//! * [`modes`]: one linear model per adhesion condition (the linearised vehicle with its
//!   creep coefficients plus an ERRI alignment prior, 36 states), discretised exactly,
//!   with its steady-state filter — the models of `fusion::modes`.
//!
//! * [`riccati`]: stabilising solution of the control-form CARE
//!   `AᵀX + XA − XBR⁻¹BᵀX + Q = 0` and of the filter (dual) form
//!   `AP + PAᵀ − PCᵀR⁻¹CP + GQGᵀ = 0` with the Kalman gain `K = PCᵀR⁻¹`, by the scaled
//!   matrix-sign-function iteration on the Hamiltonian, with diagonal state scaling for
//!   badly scaled models and solver statistics (iterations, relative residual,
//!   closed-loop eigenvalues).
//! * [`mod@expm`]: `e^A` by scaling and squaring with Padé approximants (Higham 2005),
//!   zero-order-hold discretisation `(Φ, Γ)` and Van Loan's discrete process-noise
//!   covariance `Q_d`.
//!
//! # Assumptions
//!
//! * Linear time-invariant models; dense matrices (`nalgebra::DMatrix<f64>`), sizes up
//!   to about 60 states (Hamiltonian 120 × 120).
//! * `R` is symmetric positive definite; `Q` (and `GQGᵀ`) symmetric, normally positive
//!   semidefinite. A *stabilising* solution is returned or a typed error.
//! * Design-time routines allocate and run once; the per-sample filter reuses their
//!   results and does not allocate.
//! * The estimator assumes the sensor model of `vehicle_dynamics` (white noise per sample,
//!   no bias) and a vehicle whose suspension has the plan-view layout of `vehicle_dynamics`.
//!
//! # Conventions
//!
//! Textbook symbols: `A` state matrix, `B` input matrix, `C` measurement matrix, `G`
//! process-noise input matrix, `Q` state weight / process-noise intensity, `R` input
//! weight / measurement-noise intensity, `K` gain, `X` control-form solution, `P` filter
//! solution (steady-state error covariance), `Ts` sample interval \[s\], `Φ`, `Γ`, `Q_d`
//! discrete matrices. Time in seconds; the matrices carry whatever SI units the model's
//! states have. State scale factors `d_i` are *typical magnitudes* of state `i` in its
//! own unit (`x = D x̃`).
//!
//! Estimator conventions: channels `[F_1..F_4, M_1..M_4]` (N, N·m; forces and torques of
//! the rail on the wheelset, wheelsets numbered from the front), sensors in
//! `vehicle_dynamics::sensor_column_names()` order.
//!
//! Not covered: cross-weighting terms (`S`/`N` in `xᵀNu`), descriptor systems, sensor
//! bias states, scheduling with the irregularity level. (The multiple-model bank and IMM
//! over [`modes`] live in the `fusion` crate.)
//!
//! # Example
//!
//! Steady-state Kalman–Bucy gain of a scalar random walk seen directly, then its
//! discretisation at 200 Hz:
//!
//! ```
//! use estimator::{
//!     CareOptions, FilterCareProblem, discrete_process_noise, discretise_zoh,
//!     solve_filter_care,
//! };
//! use nalgebra::DMatrix;
//!
//! let a = DMatrix::from_element(1, 1, 0.0); // ẋ = w
//! let g = DMatrix::from_element(1, 1, 1.0);
//! let c = DMatrix::from_element(1, 1, 1.0); // y = x + v
//! let q = DMatrix::from_element(1, 1, 4.0); // E[w wᵀ] = 4 δ
//! let r = DMatrix::from_element(1, 1, 1.0); // E[v vᵀ] = 1 δ
//! let sol = solve_filter_care(&FilterCareProblem { a: &a, g: &g, c: &c, q: &q, r: &r },
//!                             &CareOptions::default())?;
//! // P = √(q r) = 2, K = P/r = 2, closed-loop pole −2 1/s.
//! assert!((sol.gain[(0, 0)] - 2.0).abs() < 1e-12);
//! assert!((sol.statistics.max_real_part + 2.0).abs() < 1e-12);
//!
//! let zoh = discretise_zoh(&a, &g, 0.005)?;
//! let noise = discrete_process_noise(&a, &g, &q, 0.005)?;
//! assert!((zoh.phi[(0, 0)] - 1.0).abs() < 1e-15);
//! assert!((noise.qd[(0, 0)] - 4.0 * 0.005).abs() < 1e-15);
//! # Ok::<(), estimator::EstimatorError>(())
//! ```
//!
//! The estimator: gains once, then one sample at a time (14 sensors in CSV column
//! order):
//!
//! ```
//! use std::sync::Arc;
//! use estimator::{Estimator, EstimatorGains, EstimatorTuning, SensorLayout};
//!
//! let tuning = EstimatorTuning::bundled_default()?;
//! let gains = Arc::new(EstimatorGains::new(
//!     &vehicle_dynamics::Vehicle::mk3(),
//!     &tuning,
//!     &SensorLayout::all(),
//! )?);
//! let mut est = Estimator::new(gains.clone());
//! let e = est.update(&[0.0; 14]); // at rest: zero forces
//! assert_eq!(e.force_lat_n, [0.0; 4]);
//! let mut missing = [0.0; 14];
//! missing[3] = f64::NAN; // update skipped, prediction returned
//! est.update(&missing);
//! assert_eq!(est.skipped_updates(), 1);
//! # Ok::<(), estimator::EstimatorError>(())
//! ```
//!
//! ## References
//!
//! * R. Byers, "Solving the algebraic Riccati equation with the matrix sign function",
//!   Linear Algebra Appl. 85 (1987) 267–279.
//! * J. D. Gardiner, A. J. Laub, "A generalization of the matrix-sign-function solution for
//!   algebraic Riccati equations", Int. J. Control 44 (1986) 823–832.
//! * P. Benner, "Symplectic balancing of Hamiltonian matrices", SIAM J. Sci. Comput. 22
//!   (2001) 1885–1904 (technical report 1997).
//! * N. J. Higham, "The scaling and squaring method for the matrix exponential
//!   revisited", SIAM J. Matrix Anal. Appl. 26 (2005) 1179–1193.
//! * C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE Trans.
//!   Automatic Control 23 (1978) 395–404.
//! * E. K.-W. Chu, H.-Y. Fan, W.-W. Lin, C.-S. Wang, "Structure-preserving algorithms for
//!   periodic discrete-time algebraic Riccati equations", Int. J. Control 77 (2004)
//!   767–788 (the doubling algorithm).
//! * H. E. Rauch, F. Tung, C. T. Striebel, "Maximum likelihood estimates of linear
//!   dynamic systems", AIAA J. 3 (1965) 1445–1450 (the smoother).
//! * C. P. Ward, R. M. Goodall, R. Dixon, "Contact force estimation in the railway
//!   vehicle wheel-rail interface", IFAC World Congress 2011.
//! * A. J. Laub, "A Schur method for solving algebraic Riccati equations", IEEE Trans.
//!   Automatic Control 24 (1979) 913–921 (the eigenvector/Schur approach used for the
//!   optional LAPACK cross-check).

pub mod dare;
pub mod design;
pub mod error;
pub mod expm;
pub mod filter;
pub mod modes;
pub mod plan;
pub mod prior;
pub mod riccati;
pub mod schedule;
pub mod tuning;
mod validate;

pub use dare::{DareSolution, solve_filter_dare};
pub use design::{DesignModel, ModeObservability, N_CHANNELS, N_SENSORS, SensorLayout};
pub use error::EstimatorError;
pub use expm::{DiscreteNoise, ZohModel, discrete_process_noise, discretise_zoh, expm, logm};
pub use filter::{
    Discretisation, Estimate, Estimator, EstimatorGains, FixedLagSmoother, r_squared,
    standstill_mean,
};
pub use modes::{AdhesionModel, ContinuousAdhesionModel, ModeDesign};
pub use plan::{CreepForceFilter, CreepForceSmoother, EstimatorDesign, PriorChoice};
pub use prior::{
    CoupledPrior, CoupledPriorFit, DEFAULT_LAG_DISTANCE_M, PriorFitOptions, RunWeighting,
    fit_coupled_prior,
};
pub use riccati::{
    CareOptions, CareProblem, CareSolution, CareStatistics, FilterCareProblem, FilterCareSolution,
    SignScaling, StateScaling, solve_care, solve_filter_care,
};
pub use schedule::{
    SchedulePoint, ScheduledEstimator, ScheduledGains, ScheduledSmoother, SpeedSchedule,
};
pub use tuning::{EstimatorTuning, SensorBias};
