//! The streaming classifier: indicators → class coordinates → fuzzy fusion → condition
//! and confidence, sample by sample (no allocation per sample).
//!
//! Inputs per sample are the estimator's yaw torques, the wheelset yaw-rate gyros, the
//! speed, optionally the track alignment at each wheelset (track-data mode) and
//! optionally the IMM mode probabilities. Methods whose input is missing are left out of
//! the fuzzy system when it is built, so the standalone mode never needs track data.
//!
//! Until the indicator windows hold data (the first `settle_s` of the calibration, or
//! while any used indicator is not finite) the output is the first class (best
//! adhesion, the non-alarming default) with confidence 0.

use std::sync::Arc;

use crate::FusionError;
use crate::calibration::{
    Calibration, Method, MethodCalibration, class_coordinate, expected_class,
};
use crate::fuzzy::{FuzzyOutput, FuzzySystem};
use crate::indicators::{IndicatorBank, Indicators, N_WHEELSETS};
use crate::modes::ModeOutput;

/// Number of methods (columns of [`Classification::coordinates`]).
pub const N_METHODS: usize = Method::ALL.len();

/// One sample's classification.
#[derive(Debug, Clone, PartialEq)]
pub struct Classification {
    /// Class index into the calibration's classes: the output term with the largest
    /// firing strength (first on ties).
    pub condition: usize,
    /// Confidence 0 … 1 (0 while settling).
    pub confidence: f64,
    /// Fuzzy centroid in class units (NaN while settling).
    pub crisp: f64,
    /// The raw indicators.
    pub indicators: Indicators,
    /// Class coordinate per method in [`Method::ALL`] order (NaN when unused).
    pub coordinates: [f64; N_METHODS],
    /// Whether the classifier has settled.
    pub settled: bool,
    /// The IMM's mode probabilities, one per class (NaN without the IMM).
    pub mode_probabilities: Vec<f64>,
}

impl Classification {
    /// The class each method alone would choose (nearest class to its coordinate).
    pub fn method_class(&self, m: usize) -> Option<usize> {
        let u = self.coordinates[m];
        u.is_finite().then(|| u.round().max(0.0) as usize)
    }
}

/// Streaming classifier for one vehicle.
#[derive(Debug, Clone)]
pub struct Classifier {
    cal: Arc<Calibration>,
    /// (index into Method::ALL, calibration) of the methods in use, in fuzzy input order.
    used: Vec<(usize, MethodCalibration)>,
    fuzzy: FuzzySystem,
    fuzzy_out: FuzzyOutput,
    bank: IndicatorBank,
    centres: Vec<f64>,
    inputs: Vec<f64>,
    samples: u64,
    settle_samples: u64,
    out: Classification,
    left_out: Vec<(Method, &'static str)>,
}

/// Which wheelset sensors are present, per wheelset (the classifier's view of a sensor
/// layout).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WheelsetSensors {
    /// Lateral accelerometer of wheelset 1…4.
    pub acc_lat: [bool; N_WHEELSETS],
    /// Yaw-rate gyro of wheelset 1…4.
    pub yaw_rate: [bool; N_WHEELSETS],
}

impl WheelsetSensors {
    /// Every wheelset sensor present.
    pub const ALL: Self = Self {
        acc_lat: [true; N_WHEELSETS],
        yaw_rate: [true; N_WHEELSETS],
    };
}

impl Classifier {
    /// A classifier for sample interval `dt_s`; `track` and `imm` say which optional
    /// inputs will be supplied.
    ///
    /// # Errors
    /// Indicator parameters invalid for `dt_s`; no usable method with nonzero weight.
    pub fn new(
        cal: Arc<Calibration>,
        dt_s: f64,
        track: bool,
        imm: bool,
    ) -> Result<Self, FusionError> {
        Self::with_sensors(cal, dt_s, track, imm, WheelsetSensors::ALL)
    }

    /// As [`Classifier::new`] for the wheelset sensors `present` (a sensor layout
    /// without some of them): the indicator sums run over the wheelsets present
    /// ([`IndicatorBank::set_present`]), and a method whose input is gone is left out
    /// ([`Classifier::methods_left_out`] says which and why).
    ///
    /// # Errors
    /// As [`Classifier::new`].
    pub fn with_sensors(
        cal: Arc<Calibration>,
        dt_s: f64,
        track: bool,
        imm: bool,
        present: WheelsetSensors,
    ) -> Result<Self, FusionError> {
        cal.check()?;
        let mut bank = IndicatorBank::new(&cal.indicators, dt_s)?;
        bank.set_present(present.acc_lat, present.yaw_rate);
        let (excitation, slip) = bank.usable();
        let mut left_out = Vec::new();
        let used: Vec<(usize, MethodCalibration)> = cal
            .methods
            .iter()
            .filter(|m| {
                let reason = if !track && m.method.needs_track() {
                    Some("needs track data")
                } else if !imm && m.method.is_model_based() {
                    Some("the multiple-model tracker is not running")
                } else if m.method == Method::Normalised && !excitation {
                    Some("needs a wheelset yaw-rate gyro")
                } else if m.method == Method::Slip && !slip {
                    Some("needs a wheelset with both a lateral accelerometer and a yaw-rate gyro")
                } else {
                    None
                };
                if let Some(r) = reason {
                    left_out.push((m.method, r));
                }
                reason.is_none()
            })
            .map(|m| (m.method.index(), m.clone()))
            .collect();
        if used.iter().all(|(_, m)| m.weight == 0.0) {
            return Err(FusionError::InvalidCalibration(format!(
                "no method with nonzero weight is usable {} track data{}",
                if track { "with" } else { "without" },
                if imm { "" } else { " and without the IMM" }
            )));
        }
        let refs: Vec<&MethodCalibration> = used.iter().map(|(_, m)| m).collect();
        let fuzzy = cal.fuzzy_system(&refs)?;
        let fuzzy_out = fuzzy.new_output();
        let k = cal.classes.len();
        let settle_samples = (cal.settle_s / dt_s).ceil() as u64;
        Ok(Self {
            inputs: vec![0.0; used.len()],
            used,
            fuzzy,
            fuzzy_out,
            bank,
            centres: vec![0.0; k],
            samples: 0,
            settle_samples,
            out: Classification {
                condition: 0,
                confidence: 0.0,
                crisp: f64::NAN,
                indicators: Indicators::default(),
                coordinates: [f64::NAN; N_METHODS],
                settled: false,
                mode_probabilities: vec![f64::NAN; k],
            },
            cal,
            left_out,
        })
    }

    /// The wheelset sensors present changed (a sensor found faulted mid-run): the
    /// indicator sums run over those left from now on ([`IndicatorBank::set_present`]).
    /// The methods in use stay; one whose input is now gone gives NaN, and the output
    /// holds the non-alarming default while a used indicator is not finite.
    pub fn set_wheelset_sensors(&mut self, present: WheelsetSensors) {
        self.bank.set_present(present.acc_lat, present.yaw_rate);
    }

    /// The calibration's methods not used, with the reason (no track data, no tracker,
    /// a sensor the method needs absent).
    pub fn methods_left_out(&self) -> &[(Method, &'static str)] {
        &self.left_out
    }

    /// The calibration.
    pub fn calibration(&self) -> &Calibration {
        &self.cal
    }

    /// The methods in use, in [`Method::ALL`] order of their indices.
    pub fn methods_used(&self) -> impl Iterator<Item = Method> + '_ {
        self.used.iter().map(|(_, m)| m.method)
    }

    /// Pushes one sample (estimated yaw torques, wheelset lateral accelerometers and
    /// gyros, speed). `modes` (the mode tracker's output for this sample, one probability
    /// per class) is used when the classifier was built with `imm`; `alignment_m` when
    /// built with `track`.
    pub fn push(
        &mut self,
        torque_nm: &[f64; N_WHEELSETS],
        acc_lat_mps2: &[f64; N_WHEELSETS],
        yaw_rate_radps: &[f64; N_WHEELSETS],
        speed_mps: f64,
        alignment_m: Option<&[f64; N_WHEELSETS]>,
        modes: Option<&ModeOutput>,
    ) -> &Classification {
        self.samples += 1;
        let ind = *self.bank.push(
            torque_nm,
            acc_lat_mps2,
            yaw_rate_radps,
            speed_mps,
            alignment_m,
        );
        self.out.indicators = ind;
        match modes {
            Some(o) if o.probabilities.len() == self.out.mode_probabilities.len() => self
                .out
                .mode_probabilities
                .copy_from_slice(&o.probabilities),
            _ => self.out.mode_probabilities.fill(f64::NAN),
        }
        let mut all_finite = true;
        for (slot, (mi, m)) in self.inputs.iter_mut().zip(&self.used) {
            let u = if m.method == Method::Imm {
                match modes {
                    Some(o) if o.probabilities.len() == self.centres.len() => {
                        expected_class(&o.probabilities)
                    }
                    _ => f64::NAN,
                }
            } else if m.method == Method::Bank {
                modes.map_or(f64::NAN, |o| o.bank_mode as f64)
            } else {
                let x = self.cal.method_value(m.method, &ind, speed_mps);
                m.centres_into(
                    &self.cal.speeds_mps,
                    speed_mps,
                    ind.excitation,
                    &mut self.centres,
                );
                if x.is_finite() {
                    class_coordinate(&self.centres, x)
                } else {
                    f64::NAN
                }
            };
            self.out.coordinates[*mi] = u;
            // A method outside the rules (weight 0) is reported but never holds up the
            // output; the fuzzy system still needs a finite input for it.
            all_finite &= u.is_finite() || m.weight == 0.0;
            *slot = if u.is_finite() { u } else { 0.0 };
        }
        let settled = self.samples > self.settle_samples && all_finite;
        self.out.settled = settled;
        if !settled {
            self.out.condition = 0;
            self.out.confidence = 0.0;
            self.out.crisp = f64::NAN;
            return &self.out;
        }
        match self
            .fuzzy
            .infer_into(&self.inputs, &mut self.fuzzy_out)
            .ok()
            .and(self.fuzzy_out.crisp)
        {
            Some(c) => {
                let top = (self.centres.len() - 1) as f64;
                // The class whose term fired hardest (see the calibration module docs:
                // not the class nearest the centroid, which is biased inwards at the ends).
                let k = match self.fuzzy_out.strongest_term() {
                    Some((k, _)) => k,
                    None => c.round().clamp(0.0, top) as usize,
                };
                self.out.condition = k;
                self.out.crisp = c;
                self.out.confidence = self.fuzzy_out.term_strengths[k].clamp(0.0, 1.0);
            }
            None => {
                // No rule fired (every used method has weight 0 for this input): keep
                // the previous condition with no confidence.
                self.out.confidence = 0.0;
                self.out.crisp = f64::NAN;
            }
        }
        &self.out
    }

    /// The latest classification.
    pub fn current(&self) -> &Classification {
        &self.out
    }
}
