//! Continuous wavelet transform (CWT) by FFT, and the moving variance of one scale.
//!
//! # Definition and normalisation
//! With the signal `x[k]` sampled at interval `Ts`, the scale `s` expressed **in
//! samples** (as PyWavelets does: `scales` are independent of `sampling_period`), and the
//! wavelet `ψ`, the coefficient at scale `s` and sample `n` is the correlation
//!
//! ```text
//! W[s, n] = c(s) · Σ_k x[k] · conj(ψ((k − n)/s)),   |k − n| ≤ B·s
//! ```
//!
//! with `c(s) = 1/√s` for [`Normalisation::L2`] (PyWavelets' convention, energy
//! preserving) or `c(s) = 1/s` for [`Normalisation::L1`] (amplitude preserving: a complex
//! Morlet at its centre frequency returns `A/2` for a real sinusoid `A·sin(ωt)`). `B` is the support
//! half-width in wavelet units ([`CwtParams::support_half_width`], default 8, the bound
//! PyWavelets uses for both Morlets). The sum carries no `Ts` factor, as in PyWavelets.
//!
//! # Kernel sampling and PyWavelets
//! [`KernelSampling::Point`] (default) samples `ψ` at the integer offsets as above.
//! PyWavelets instead convolves with the *integrated* wavelet `Ψ(u) = ∫₋₈ᵘ ψ`, tabulated
//! on 2¹² points over [−8, 8] and indexed by `⌊i/(s·Δu)⌋`, then takes `−√s` times the first
//! difference and crops the middle; the exact relation is
//! `pywt[i] = Σ_k x[k]·D[i + o + 1 − k]` with `D[m] = −√s·(Ψ_s[m] − Ψ_s[m−1])`, `Ψ_s` the
//! reversed index-sampled table of length `L = ⌈16·s + 1⌉` and `o = ⌊(L − 2)/2⌋`. That
//! kernel is one-sample cell averages of `ψ/√s` centred **half a sample earlier**
//! (`pywt[i] ≈ W[s, i − ½]`), which matters at small scales (a phase error of `π·f_c/s`
//! rad). [`KernelSampling::PyWavelets`] builds exactly that kernel (`support_half_width`
//! is then ignored: PyWavelets' bounds are ±8 for both Morlets), so with
//! [`EdgeMode::Zero`] the plan reproduces `pywt.cwt(x, scales, 'morl' | 'cmorB-C')` to
//! rounding; with [`Normalisation::L1`] the result is further divided by `√s`.
//!
//! # Wavelets
//! * [`Wavelet::Morlet`] (PyWavelets `'morl'`): `ψ(t) = exp(−t²/2)·cos(5t)`, real.
//! * [`Wavelet::ComplexMorlet`] (PyWavelets `'cmorB-C'`):
//!   `ψ(t) = (π·B)^(−1/2)·exp(−t²/B)·exp(i·2π·C·t)` with bandwidth `B` and centre
//!   frequency `C`.
//!
//! # Scale ↔ pseudo-frequency
//! `f = f_c/(s·Ts)` in Hz, exactly PyWavelets' `scale2frequency(w, s)/Ts`, with `f_c` the
//! wavelet centre frequency in cycles per unit of `t`: `C` for the complex Morlet and
//! 0.8125 for `'morl'` (the value PyWavelets computes from the peak of its sampled
//! wavelet's spectrum; the analytic `5/(2π)` = 0.7958 differs by 2 %). With `L2`
//! normalisation the response `√s·|ψ̂(s·ω)|` to a sinusoid of angular frequency `ω` (rad
//! per sample) peaks at a slightly larger scale than the mapping predicts: at
//! `s·ω = π·C + √(π²·C² + 1/B)` instead of `2π·C` for the complex Morlet (1.66 % larger for
//! `cmor1.5-1.0`), and at `s·ω = (5 + √27)/2 = 5.098` for `'morl'` (whose mapping uses
//! `2π·0.8125 = 5.105`, so there the peak reads 0.14 % high). With `L1` the complex
//! Morlet peaks exactly at the mapping and `|W|` is the amplitude of the analytic part:
//! `A/2` for a real sinusoid `A·sin(ωt)`.
//!
//! # Default scale set
//! [`ScaleSet::Geometric`] with 20 scales whose pseudo-frequencies run geometrically from
//! 10 Hz down to 0.2 Hz (scales ascending, as in PyWavelets/MATLAB, so index 0 is the
//! smallest scale = highest frequency). At 200 Hz with `'morl'` the scales run from 16.25
//! to 812.5 samples, a ratio of 50^(1/19) = 1.229 between neighbours, and the 16th scale
//! (index 15) sits at 10·0.02^(15/19) = 0.456 Hz.
//!
//! # Edges
//! The record is extended on both sides by `P` samples (the longest kernel reach,
//! `⌈B·s_max⌉` for point sampling) before the FFT
//! correlation: [`EdgeMode::Zero`] pads with zeros (what PyWavelets' `np.convolve` does),
//! [`EdgeMode::Symmetric`] mirrors the record about its ends (`… c b a | a b c …`,
//! repeated if the record is shorter than the pad). Coefficients within `B·s` samples of
//! either end depend on the padding (the cone of influence); the rest are exact.
//!
//! # Computation
//! [`CwtPlan`] is built once for a record length: it samples each scale's kernel, takes its
//! FFT once, and owns every buffer; a transform is one forward FFT of the padded record and
//! one inverse FFT per scale, with no allocation. The paper applies the CWT to moving
//! windows of data; build a plan for the window length and call it per window, or run it
//! over the whole record (the coefficient at a sample is then centred, non-causal, with a
//! look-ahead of `B·s` samples). For a live signal, [`CwtStream`] computes one scale sample
//! by sample, causally, delayed by the kernel's half-length.
//!
//! # References
//! * PyWavelets `pywt.cwt`, `pywt.scale2frequency` (Lee et al., JOSS 4(36), 1237, 2019).
//! * C. Torrence, G. P. Compo, "A practical guide to wavelet analysis", BAMS 79(1), 1998.

use std::sync::Arc;

use num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use crate::error::{PostprocError, Result, check_finite, check_len, check_sample_interval};
use crate::moving::{MovingStats, MovingStatsParams};

/// The mother wavelet.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Wavelet {
    /// Real Morlet, PyWavelets `'morl'`: `exp(−t²/2)·cos(5t)`, centre frequency 0.8125.
    Morlet,
    /// Complex Morlet, PyWavelets `'cmorB-C'`.
    ComplexMorlet {
        /// Bandwidth `B` (> 0, dimensionless).
        bandwidth: f64,
        /// Centre frequency `C` (> 0, cycles per unit of the wavelet's argument).
        centre_frequency: f64,
    },
}

impl Wavelet {
    /// PyWavelets' centre frequency of `'morl'`.
    pub const MORLET_CENTRE_FREQUENCY: f64 = 0.8125;

    /// The wavelet at `t` (dimensionless).
    pub fn psi(&self, t: f64) -> Complex64 {
        match *self {
            Wavelet::Morlet => Complex64::new((-0.5 * t * t).exp() * (5.0 * t).cos(), 0.0),
            Wavelet::ComplexMorlet {
                bandwidth,
                centre_frequency,
            } => {
                let env = (-(t * t) / bandwidth).exp() / (std::f64::consts::PI * bandwidth).sqrt();
                let ph = 2.0 * std::f64::consts::PI * centre_frequency * t;
                Complex64::new(env * ph.cos(), env * ph.sin())
            }
        }
    }

    /// Centre frequency `f_c` used in the scale ↔ frequency mapping.
    pub fn centre_frequency(&self) -> f64 {
        match *self {
            Wavelet::Morlet => Self::MORLET_CENTRE_FREQUENCY,
            Wavelet::ComplexMorlet {
                centre_frequency, ..
            } => centre_frequency,
        }
    }

    /// True for complex-valued wavelets.
    pub fn is_complex(&self) -> bool {
        matches!(self, Wavelet::ComplexMorlet { .. })
    }

    fn check(&self) -> Result<()> {
        if let Wavelet::ComplexMorlet {
            bandwidth,
            centre_frequency,
        } = *self
        {
            if !(bandwidth.is_finite() && bandwidth > 0.0) {
                return Err(PostprocError::ParameterOutOfRange {
                    parameter: "bandwidth",
                    value: bandwidth,
                    expected: "finite and > 0",
                });
            }
            if !(centre_frequency.is_finite() && centre_frequency > 0.0) {
                return Err(PostprocError::ParameterOutOfRange {
                    parameter: "centre_frequency",
                    value: centre_frequency,
                    expected: "finite and > 0",
                });
            }
        }
        Ok(())
    }
}

/// Scale normalisation `c(s)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Normalisation {
    /// `1/√s` (PyWavelets). Default.
    #[default]
    L2,
    /// `1/s` (amplitude preserving).
    L1,
}

/// How the record is extended beyond its ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum EdgeMode {
    /// Zeros outside the record (PyWavelets).
    Zero,
    /// Mirror about the ends (half-sample symmetric). Default.
    #[default]
    Symmetric,
}

/// How the wavelet is turned into a discrete kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum KernelSampling {
    /// `ψ` sampled at integer sample offsets. Default.
    #[default]
    Point,
    /// PyWavelets' integrated-and-differentiated kernel (see the module docs).
    PyWavelets,
}

/// Which real quantity of a coefficient feeds the moving variance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum CoefficientPart {
    /// Real part (the coefficient itself for the real Morlet). Default.
    #[default]
    Real,
    /// Modulus `|W|` (the envelope for a complex wavelet).
    Magnitude,
}

/// The set of scales.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ScaleSet {
    /// `count` scales with pseudo-frequencies geometric from `max_frequency_hz` (index 0)
    /// down to `min_frequency_hz` (last index).
    Geometric {
        /// Number of scales (≥ 1).
        count: usize,
        /// Lowest pseudo-frequency, Hz (> 0).
        min_frequency_hz: f64,
        /// Highest pseudo-frequency, Hz (≥ min, ≤ Nyquist).
        max_frequency_hz: f64,
    },
    /// Scales in samples, as given (each ≥ 0.1 sample, finite).
    Samples(Vec<f64>),
}

impl Default for ScaleSet {
    fn default() -> Self {
        ScaleSet::Geometric {
            count: 20,
            min_frequency_hz: 0.2,
            max_frequency_hz: 10.0,
        }
    }
}

/// CWT parameters.
///
/// | field | unit | default | range |
/// |---|---|---|---|
/// | `wavelet` | — | `Morlet` | `ComplexMorlet` needs `B > 0`, `C > 0` |
/// | `scales` | — | 20 geometric, 10 → 0.2 Hz | non-empty, frequencies ≤ Nyquist |
/// | `normalisation` | — | `L2` (PyWavelets) | — |
/// | `edge` | — | `Symmetric` | — |
/// | `support_half_width` | wavelet units | 8.0 | 1 ..= 64 |
/// | `sampling` | — | `Point` | — |
#[derive(Debug, Clone, PartialEq)]
pub struct CwtParams {
    /// Mother wavelet.
    pub wavelet: Wavelet,
    /// Scale set.
    pub scales: ScaleSet,
    /// Scale normalisation.
    pub normalisation: Normalisation,
    /// Edge treatment.
    pub edge: EdgeMode,
    /// Kernel truncation `B`: the kernel covers `|t| ≤ B` wavelet units.
    pub support_half_width: f64,
    /// Kernel construction.
    pub sampling: KernelSampling,
}

impl Default for CwtParams {
    fn default() -> Self {
        Self {
            wavelet: Wavelet::Morlet,
            scales: ScaleSet::default(),
            normalisation: Normalisation::L2,
            edge: EdgeMode::Symmetric,
            support_half_width: 8.0,
            sampling: KernelSampling::Point,
        }
    }
}

impl CwtParams {
    /// Validates the parameters on their own.
    pub fn check(&self) -> Result<()> {
        self.wavelet.check()?;
        if !(self.support_half_width.is_finite() && (1.0..=64.0).contains(&self.support_half_width))
        {
            return Err(PostprocError::ParameterOutOfRange {
                parameter: "support_half_width",
                value: self.support_half_width,
                expected: "1 ..= 64 wavelet units",
            });
        }
        match &self.scales {
            ScaleSet::Geometric {
                count,
                min_frequency_hz,
                max_frequency_hz,
            } => {
                if *count == 0 {
                    return Err(PostprocError::ParameterOutOfRange {
                        parameter: "count",
                        value: 0.0,
                        expected: "at least 1 scale",
                    });
                }
                if !(min_frequency_hz.is_finite() && *min_frequency_hz > 0.0) {
                    return Err(PostprocError::ParameterOutOfRange {
                        parameter: "min_frequency_hz",
                        value: *min_frequency_hz,
                        expected: "finite and > 0 Hz",
                    });
                }
                if !(max_frequency_hz.is_finite() && *max_frequency_hz >= *min_frequency_hz) {
                    return Err(PostprocError::ParameterOutOfRange {
                        parameter: "max_frequency_hz",
                        value: *max_frequency_hz,
                        expected: "finite and >= min_frequency_hz",
                    });
                }
            }
            ScaleSet::Samples(s) => {
                if s.is_empty() {
                    return Err(PostprocError::ParameterOutOfRange {
                        parameter: "scales",
                        value: 0.0,
                        expected: "at least 1 scale",
                    });
                }
                if let Some(bad) = s.iter().find(|v| !(v.is_finite() && **v >= 0.1)) {
                    return Err(PostprocError::ParameterOutOfRange {
                        parameter: "scales",
                        value: *bad,
                        expected: "finite scales >= 0.1 sample",
                    });
                }
            }
        }
        Ok(())
    }

    /// Scales in samples for a sample interval.
    pub fn scales_samples(&self, sample_interval_s: f64) -> Result<Vec<f64>> {
        self.check()?;
        let ts = check_sample_interval(sample_interval_s)?;
        let fc = self.wavelet.centre_frequency();
        match &self.scales {
            ScaleSet::Geometric {
                count,
                min_frequency_hz,
                max_frequency_hz,
            } => {
                let nyquist = 0.5 / ts;
                if *max_frequency_hz > nyquist {
                    return Err(PostprocError::ParameterOutOfRange {
                        parameter: "max_frequency_hz",
                        value: *max_frequency_hz,
                        expected: "at most the Nyquist frequency 1/(2·Ts)",
                    });
                }
                let n = *count;
                Ok((0..n)
                    .map(|k| {
                        let frac = if n > 1 {
                            k as f64 / (n - 1) as f64
                        } else {
                            0.0
                        };
                        let f = max_frequency_hz * (min_frequency_hz / max_frequency_hz).powf(frac);
                        fc / (f * ts)
                    })
                    .collect())
            }
            ScaleSet::Samples(s) => Ok(s.clone()),
        }
    }
}

/// Pseudo-frequency in Hz of a scale in samples: `f = f_c/(s·Ts)`.
pub fn scale_to_frequency_hz(wavelet: &Wavelet, scale_samples: f64, sample_interval_s: f64) -> f64 {
    wavelet.centre_frequency() / (scale_samples * sample_interval_s)
}

/// Scale in samples of a pseudo-frequency in Hz: `s = f_c/(f·Ts)`.
pub fn frequency_to_scale_samples(
    wavelet: &Wavelet,
    frequency_hz: f64,
    sample_interval_s: f64,
) -> f64 {
    wavelet.centre_frequency() / (frequency_hz * sample_interval_s)
}

/// A correlation kernel: `W[n] = Σ_m x[n + m]·taps[m − first_offset]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel {
    /// Offset `m` of `taps[0]`, samples (negative: before `n`).
    pub first_offset: i64,
    /// Kernel taps.
    pub taps: Vec<Complex64>,
}

impl Kernel {
    /// Largest `|m|` the kernel reaches.
    pub fn reach(&self) -> usize {
        let last = self.first_offset + self.taps.len() as i64 - 1;
        self.first_offset.unsigned_abs().max(last.unsigned_abs()) as usize
    }
}

/// PyWavelets' grid: 2¹² points over [−8, 8] (`precision = 12`, its default).
const PYWT_POINTS: usize = 4096;
const PYWT_BOUND: f64 = 8.0;

/// The correlation kernel [`CwtPlan`] transforms for one scale (in samples). Exposed so a
/// direct convolution can be checked against the FFT path.
///
/// * [`KernelSampling::Point`]: `taps = c(s)·conj(ψ(m/s))`, `m = −⌈B·s⌉ ..= ⌈B·s⌉`.
/// * [`KernelSampling::PyWavelets`]: the kernel of the module docs.
pub fn kernel(params: &CwtParams, scale_samples: f64) -> Kernel {
    let s = scale_samples;
    let c = match params.normalisation {
        Normalisation::L2 => 1.0 / s.sqrt(),
        Normalisation::L1 => 1.0 / s,
    };
    match params.sampling {
        KernelSampling::Point => {
            let half = (params.support_half_width * s).ceil() as i64;
            let taps = (-half..=half)
                .map(|m| {
                    let t = m as f64 / s;
                    if t.abs() <= params.support_half_width {
                        params.wavelet.psi(t).conj() * c
                    } else {
                        Complex64::new(0.0, 0.0)
                    }
                })
                .collect();
            Kernel {
                first_offset: -half,
                taps,
            }
        }
        KernelSampling::PyWavelets => {
            // Grid exactly as numpy.linspace(-8, 8, 4096): x_k = k·Δ + (−8), last = 8.
            let delta = 2.0 * PYWT_BOUND / (PYWT_POINTS - 1) as f64;
            let step = (delta + -PYWT_BOUND) - -PYWT_BOUND; // x[1] − x[0] as numpy computes it
            let mut acc = Complex64::new(0.0, 0.0);
            let int_psi: Vec<Complex64> = (0..PYWT_POINTS)
                .map(|k| {
                    let x = if k == PYWT_POINTS - 1 {
                        PYWT_BOUND
                    } else {
                        k as f64 * delta + -PYWT_BOUND
                    };
                    acc += params.wavelet.psi(x);
                    // cumsum(ψ)·step, conjugated for complex wavelets as pywt does.
                    (acc * step).conj()
                })
                .collect();
            let len = (s * (2.0 * PYWT_BOUND) + 1.0).ceil() as usize; // np.arange length
            let filt: Vec<Complex64> = {
                let mut f: Vec<Complex64> = (0..len)
                    .map(|i| (i as f64 / (s * step)).floor() as usize)
                    .take_while(|&j| j < PYWT_POINTS)
                    .map(|j| int_psi[j])
                    .collect();
                f.reverse();
                f
            };
            let l = filt.len();
            // D[m] = −√s·(filt[m] − filt[m − 1]), m = 0 ..= L, filt zero outside [0, L).
            let g = -s.sqrt() * c * s.sqrt();
            let d: Vec<Complex64> = (0..=l)
                .map(|m| {
                    let a = if m < l {
                        filt[m]
                    } else {
                        Complex64::new(0.0, 0.0)
                    };
                    let b = if m >= 1 {
                        filt[m - 1]
                    } else {
                        Complex64::new(0.0, 0.0)
                    };
                    (a - b) * g
                })
                .collect();
            // pywt[i] = Σ_k x[k]·D[i + o + 1 − k]; with k = i + m: taps at m = o + 1 − q for
            // q = L ..= 0, i.e. ascending m from o + 1 − L to o + 1.
            let o = (l as i64 - 2).div_euclid(2);
            let taps: Vec<Complex64> = (0..=l).rev().map(|q| d[q]).collect();
            Kernel {
                first_offset: o + 1 - l as i64,
                taps,
            }
        }
    }
}

fn fast_len(n: usize) -> usize {
    let mut m = n.max(1);
    loop {
        let mut r = m;
        for p in [2, 3, 5] {
            // rem_euclid rather than is_multiple_of: the workspace MSRV is 1.85.
            while r.rem_euclid(p) == 0 {
                r /= p;
            }
        }
        if r == 1 {
            return m;
        }
        m += 1;
    }
}

/// Index into a half-sample symmetric extension of a record of length `n`.
fn reflect(i: i64, n: usize) -> usize {
    let n = n as i64;
    let r = i.rem_euclid(2 * n);
    (if r < n { r } else { 2 * n - 1 - r }) as usize
}

/// A CWT plan for one record length, sample interval and parameter set.
pub struct CwtPlan {
    params: CwtParams,
    sample_interval_s: f64,
    len: usize,
    pad: usize,
    scales: Vec<f64>,
    /// FFT of each scale's circularly placed kernel, `n_fft` each.
    kernels: Vec<Vec<Complex64>>,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    spectrum: Vec<Complex64>,
    work: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl std::fmt::Debug for CwtPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CwtPlan")
            .field("params", &self.params)
            .field("sample_interval_s", &self.sample_interval_s)
            .field("len", &self.len)
            .field("pad", &self.pad)
            .field("n_fft", &self.spectrum.len())
            .finish()
    }
}

impl CwtPlan {
    /// Plans the transform of records of `record_len` samples.
    pub fn new(params: &CwtParams, sample_interval_s: f64, record_len: usize) -> Result<Self> {
        let scales = params.scales_samples(sample_interval_s)?;
        if record_len < 2 {
            return Err(PostprocError::SignalTooShort {
                what: "record",
                len: record_len,
                min: 2,
            });
        }
        let kernels_t: Vec<Kernel> = scales.iter().map(|&s| kernel(params, s)).collect();
        let pad = kernels_t.iter().map(Kernel::reach).max().unwrap_or(0);
        let n_fft = fast_len(record_len + 2 * pad);
        let mut planner = FftPlanner::<f64>::new();
        let forward = planner.plan_fft_forward(n_fft);
        let inverse = planner.plan_fft_inverse(n_fft);
        let scratch_len = forward
            .get_inplace_scratch_len()
            .max(inverse.get_inplace_scratch_len());
        let mut scratch = vec![Complex64::new(0.0, 0.0); scratch_len];
        let inv_n = 1.0 / n_fft as f64;
        let kernels = kernels_t
            .iter()
            .map(|h| {
                let mut g = vec![Complex64::new(0.0, 0.0); n_fft];
                // Correlation W[n] = Σ_m x[n+m]·h[m] is convolution with g[i] = h[−i].
                for (idx, v) in h.taps.iter().enumerate() {
                    let m = idx as i64 + h.first_offset;
                    let pos = (-m).rem_euclid(n_fft as i64) as usize;
                    g[pos] += *v * inv_n; // fold the inverse-FFT 1/N in here
                }
                forward.process_with_scratch(&mut g, &mut scratch);
                g
            })
            .collect();
        Ok(Self {
            params: params.clone(),
            sample_interval_s,
            len: record_len,
            pad,
            scales,
            kernels,
            forward,
            inverse,
            spectrum: vec![Complex64::new(0.0, 0.0); n_fft],
            work: vec![Complex64::new(0.0, 0.0); n_fft],
            scratch,
        })
    }

    /// The parameters the plan was built with.
    pub fn params(&self) -> &CwtParams {
        &self.params
    }

    /// Record length the plan accepts.
    pub fn record_len(&self) -> usize {
        self.len
    }

    /// Scales in samples, index order.
    pub fn scales_samples(&self) -> &[f64] {
        &self.scales
    }

    /// Pseudo-frequency of each scale, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.scales
            .iter()
            .map(|&s| scale_to_frequency_hz(&self.params.wavelet, s, self.sample_interval_s))
            .collect()
    }

    /// Number of scales.
    pub fn n_scales(&self) -> usize {
        self.scales.len()
    }

    fn load(&mut self, x: &[f64]) -> Result<()> {
        check_len("signal", self.len, x.len())?;
        check_finite("signal", x)?;
        let n = self.len;
        let pad = self.pad as i64;
        for (i, v) in self.spectrum.iter_mut().enumerate() {
            let j = i as i64 - pad; // position in the record
            let val = if (0..n as i64).contains(&j) {
                x[j as usize]
            } else {
                match self.params.edge {
                    EdgeMode::Zero => 0.0,
                    EdgeMode::Symmetric => {
                        // Only the first n + 2·pad entries are the extension; beyond is zero.
                        if j < n as i64 + pad {
                            x[reflect(j, n)]
                        } else {
                            0.0
                        }
                    }
                }
            };
            *v = Complex64::new(val, 0.0);
        }
        self.forward
            .process_with_scratch(&mut self.spectrum, &mut self.scratch);
        Ok(())
    }

    fn one_scale(&mut self, k: usize) {
        for ((w, s), g) in self
            .work
            .iter_mut()
            .zip(self.spectrum.iter())
            .zip(self.kernels[k].iter())
        {
            *w = s * g;
        }
        self.inverse
            .process_with_scratch(&mut self.work, &mut self.scratch);
    }

    /// All scales: `out[k·N + n] = W[s_k, n]` (row-major, `n_scales × N`).
    pub fn transform_into(&mut self, x: &[f64], out: &mut [Complex64]) -> Result<()> {
        check_len("cwt output", self.len * self.scales.len(), out.len())?;
        self.load(x)?;
        let (n, pad) = (self.len, self.pad);
        for k in 0..self.scales.len() {
            self.one_scale(k);
            out[k * n..(k + 1) * n].copy_from_slice(&self.work[pad..pad + n]);
        }
        Ok(())
    }

    /// One scale only: `out[n] = W[s_k, n]`.
    pub fn scale_into(
        &mut self,
        x: &[f64],
        scale_index: usize,
        out: &mut [Complex64],
    ) -> Result<()> {
        if scale_index >= self.scales.len() {
            return Err(PostprocError::ScaleIndexOutOfRange {
                index: scale_index,
                count: self.scales.len(),
            });
        }
        check_len("cwt scale output", self.len, out.len())?;
        self.load(x)?;
        self.one_scale(scale_index);
        out.copy_from_slice(&self.work[self.pad..self.pad + self.len]);
        Ok(())
    }

    /// Allocating convenience for [`CwtPlan::transform_into`].
    pub fn transform(&mut self, x: &[f64]) -> Result<Vec<Complex64>> {
        let mut out = vec![Complex64::new(0.0, 0.0); self.len * self.scales.len()];
        self.transform_into(x, &mut out)?;
        Ok(out)
    }
}

/// Parameters of the paper's wavelet indicator: one scale's coefficient, optionally divided
/// by a known irregularity rms, then its trailing moving variance.
///
/// | field | unit | default | range |
/// |---|---|---|---|
/// | `cwt` | — | [`CwtParams::default`] | see there |
/// | `scale_index` | — | 15 (the paper's 16th scale) | `< number of scales` |
/// | `part` | — | `Real` | — |
/// | `variance_window_s` | s | 3.0 | ≥ 2 samples |
/// | `irregularity_rms` | unit of the irregularity (m) | `None` | finite, > 0 |
#[derive(Debug, Clone, PartialEq)]
pub struct WaveletVarianceParams {
    /// The transform.
    pub cwt: CwtParams,
    /// Zero-based index into the scale set.
    pub scale_index: usize,
    /// Real part or modulus of the coefficient.
    pub part: CoefficientPart,
    /// Trailing variance window, s.
    pub variance_window_s: f64,
    /// If set, the coefficient is divided by this rms before the variance (the paper's
    /// Figure 6 scaling by a known irregularity level); the variance is then in
    /// (signal unit / irregularity unit)².
    pub irregularity_rms: Option<f64>,
}

impl Default for WaveletVarianceParams {
    fn default() -> Self {
        Self {
            cwt: CwtParams::default(),
            scale_index: 15,
            part: CoefficientPart::Real,
            variance_window_s: 3.0,
            irregularity_rms: None,
        }
    }
}

impl WaveletVarianceParams {
    /// Validates the parameters on their own.
    pub fn check(&self) -> Result<()> {
        self.cwt.check()?;
        if let Some(r) = self
            .irregularity_rms
            .filter(|r| !(r.is_finite() && *r > 0.0))
        {
            return Err(PostprocError::ParameterOutOfRange {
                parameter: "irregularity_rms",
                value: r,
                expected: "finite and > 0",
            });
        }
        MovingStatsParams {
            window_s: self.variance_window_s,
            ..MovingStatsParams::default()
        }
        .check()
    }
}

/// The wavelet-variance indicator, planned for a record length.
///
/// The variance at sample `n` covers coefficients `n−W+1 ..= n` (trailing, causal with
/// respect to the coefficient; delay `(W−1)/2` samples, 1.5 s for the paper's 3 s). For
/// the first `W−1` samples it covers the samples so far (see [`crate::moving`]).
#[derive(Debug)]
pub struct WaveletVariance {
    plan: CwtPlan,
    stats: MovingStats,
    scale_index: usize,
    part: CoefficientPart,
    inv_rms: f64,
    coef: Vec<Complex64>,
}

impl WaveletVariance {
    /// Plans the indicator for records of `record_len` samples.
    pub fn new(
        params: &WaveletVarianceParams,
        sample_interval_s: f64,
        record_len: usize,
    ) -> Result<Self> {
        params.check()?;
        let plan = CwtPlan::new(&params.cwt, sample_interval_s, record_len)?;
        if params.scale_index >= plan.n_scales() {
            return Err(PostprocError::ScaleIndexOutOfRange {
                index: params.scale_index,
                count: plan.n_scales(),
            });
        }
        let w = crate::error::window_samples(
            "variance_window_s",
            params.variance_window_s,
            sample_interval_s,
            2,
        )?;
        Ok(Self {
            plan,
            stats: MovingStats::with_window_samples(
                w,
                crate::moving::VarianceNormalisation::Population,
            ),
            scale_index: params.scale_index,
            part: params.part,
            inv_rms: params.irregularity_rms.map_or(1.0, |r| 1.0 / r),
            coef: vec![Complex64::new(0.0, 0.0); record_len],
        })
    }

    /// Pseudo-frequency of the chosen scale, Hz.
    pub fn frequency_hz(&self) -> f64 {
        self.plan.frequencies_hz()[self.scale_index]
    }

    /// The underlying CWT plan.
    pub fn plan(&self) -> &CwtPlan {
        &self.plan
    }

    /// Writes the (scaled) coefficient and its trailing variance.
    pub fn process_into(
        &mut self,
        x: &[f64],
        coefficient: &mut [f64],
        variance: &mut [f64],
    ) -> Result<()> {
        check_len("coefficient", self.plan.record_len(), coefficient.len())?;
        check_len("variance", self.plan.record_len(), variance.len())?;
        self.plan.scale_into(x, self.scale_index, &mut self.coef)?;
        self.stats.reset();
        for ((c, out_c), out_v) in self
            .coef
            .iter()
            .zip(coefficient.iter_mut())
            .zip(variance.iter_mut())
        {
            let v = match self.part {
                CoefficientPart::Real => c.re,
                CoefficientPart::Magnitude => c.norm(),
            } * self.inv_rms;
            *out_c = v;
            *out_v = self.stats.push(v).variance;
        }
        Ok(())
    }

    /// Allocating convenience: `(coefficient, variance)`.
    pub fn process(&mut self, x: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = self.plan.record_len();
        let (mut c, mut v) = (vec![0.0; n], vec![0.0; n]);
        self.process_into(x, &mut c, &mut v)?;
        Ok((c, v))
    }
}

/// Per-sample (streaming) CWT of one scale, for a live signal.
///
/// A direct FIR correlation with the scale's [`kernel`] over a ring buffer: pushing sample
/// `n` returns the coefficient `W[s, n − D]` centred `D = −first_offset` samples in the past
/// (`D = ⌈B·s⌉` for point sampling), so the output is causal with a **delay of `D`
/// samples** (`B·s·Ts` seconds: 14 s for the default 16th scale with `B = 8`; `B = 4` halves
/// it at a truncation of `exp(−8)` ≈ 3e-4 of the Morlet envelope). Before the record start
/// the signal is taken as zero, so the values equal [`CwtPlan`] with [`EdgeMode::Zero`]
/// shifted by `D`. Cost O(kernel length) per sample, no allocation after construction.
#[derive(Debug, Clone)]
pub struct CwtStream {
    taps: Vec<Complex64>,
    buf: Vec<f64>,
    head: usize,
    delay: usize,
}

impl CwtStream {
    /// A stream for scale `scale_index` of the parameter set.
    pub fn new(params: &CwtParams, sample_interval_s: f64, scale_index: usize) -> Result<Self> {
        let scales = params.scales_samples(sample_interval_s)?;
        let s = *scales
            .get(scale_index)
            .ok_or(PostprocError::ScaleIndexOutOfRange {
                index: scale_index,
                count: scales.len(),
            })?;
        let k = kernel(params, s);
        let last = k.first_offset + k.taps.len() as i64 - 1;
        // The newest sample is x[n]; taps reach x[n − D + m] for m up to `last`, so a
        // causal output needs D ≥ last (true for both samplings: kernels end at m ≥ 0).
        let delay = last.max(0) as usize;
        Ok(Self {
            buf: vec![0.0; k.taps.len()],
            taps: k.taps,
            head: 0,
            delay,
        })
    }

    /// Output delay in samples.
    pub fn delay_samples(&self) -> usize {
        self.delay
    }

    /// Forgets the past (back to zeros).
    pub fn reset(&mut self) {
        self.buf.iter_mut().for_each(|v| *v = 0.0);
        self.head = 0;
    }

    /// Pushes sample `x[n]`; returns `W[s, n − D]`.
    pub fn push(&mut self, x: f64) -> Complex64 {
        let l = self.buf.len();
        self.buf[self.head] = x;
        self.head = (self.head + 1) % l;
        // buf[head] is now the oldest sample x[n − l + 1], which pairs with taps[0].
        let (older, newer) = self.buf.split_at(self.head);
        let mut acc = Complex64::new(0.0, 0.0);
        for (t, v) in self.taps.iter().zip(newer.iter().chain(older.iter())) {
            acc += t * v;
        }
        acc
    }
}
