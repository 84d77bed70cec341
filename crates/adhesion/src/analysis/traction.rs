//! Traction-coefficient identification for one wheelset: F = θ1·ẏ + θ2·ψ gives f22 two
//! ways, M = θ3·ψ̇ + θ4·(y − d) gives f11 two ways.

use super::{ColumnsOut, Table, median_of, window_samples};
use crate::bail;
use crate::error::{Error, Result, ResultExt as _};
use postproc::PostprocError;
use postproc::lsq::SingularPolicy;
use postproc::traction::{
    BandLimitedIntegrator, IntegratorParams, LateralInputs, LateralSeries, TractionIdentifier,
    TractionParams, YawInputs, YawSeries,
};

/// Where the speed V comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedSource {
    /// A known constant \[m/s\].
    Constant(f64),
    /// The mean of a column \[m/s\], which must stay within 2 % of it.
    Column(String),
}

/// The lateral fit (f22) and its input columns.
#[derive(Debug, Clone, PartialEq)]
pub enum LateralFit {
    /// Lateral force F \[N\], lateral velocity ẏ \[m/s\] and yaw angle ψ \[rad\] as given.
    Kinematic {
        /// F column.
        force: String,
        /// ẏ column.
        lateral_velocity: String,
        /// ψ column.
        yaw_angle: String,
    },
    /// ẏ and ψ by band-limited integration of the wheelset's accelerometer \[m/s²\] and
    /// yaw gyro \[rad/s\]; the force \[N\] goes through the matching high-pass.
    Sensors {
        /// F column.
        force: String,
        /// Lateral acceleration column.
        lateral_acceleration: String,
        /// Yaw-rate column.
        yaw_rate: String,
        /// High-pass corner \[Hz\], below a tenth of Nyquist.
        corner_hz: f64,
    },
}

/// The yaw fit (f11) and its input columns.
#[derive(Debug, Clone, PartialEq)]
pub struct YawFit {
    /// Yaw torque M column \[N·m\].
    pub torque: String,
    /// Yaw rate ψ̇ column \[rad/s\].
    pub yaw_rate: String,
    /// Lateral displacement y column \[m\].
    pub lateral_displacement: String,
    /// Alignment irregularity d at the wheelset column \[m\].
    pub irregularity: String,
}

/// What [`traction()`] computes.
#[derive(Debug, Clone, PartialEq)]
pub struct TractionConfig {
    /// The time column \[s\] (uniform).
    pub time_column: String,
    /// The speed V.
    pub speed: SpeedSource,
    /// The lateral fit, if run.
    pub lateral: Option<LateralFit>,
    /// The yaw fit, if run.
    pub yaw: Option<YawFit>,
    /// Equivalent conicity λ \[-\].
    pub conicity: f64,
    /// Rolling radius r0 \[m\].
    pub rolling_radius_m: f64,
    /// Contact semi-spacing l \[m\].
    pub contact_semi_spacing_m: f64,
    /// Regression window \[s\]: at least 2 samples and at most the record.
    pub window_s: f64,
    /// Singular windows: an error, or hold the previous estimate.
    pub singular: SingularPolicy,
}

impl TractionConfig {
    /// The input columns to read, in order: the time, the speed column, the lateral fit's
    /// force and two kinematic (or sensor) columns, the yaw fit's four columns.
    pub fn columns_to_read(&self) -> Vec<&str> {
        let mut w = vec![self.time_column.as_str()];
        if let SpeedSource::Column(c) = &self.speed {
            w.push(c);
        }
        match &self.lateral {
            Some(LateralFit::Kinematic {
                force,
                lateral_velocity,
                yaw_angle,
            }) => w.extend([force, lateral_velocity, yaw_angle].map(String::as_str)),
            Some(LateralFit::Sensors {
                force,
                lateral_acceleration,
                yaw_rate,
                ..
            }) => w.extend([force, lateral_acceleration, yaw_rate].map(String::as_str)),
            None => {}
        }
        if let Some(y) = &self.yaw {
            let cols = [
                &y.torque,
                &y.yaw_rate,
                &y.lateral_displacement,
                &y.irregularity,
            ];
            w.extend(cols.map(String::as_str));
        }
        w
    }
}

/// What [`traction()`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct TractionOut {
    /// The time \[s\]; `f22_a_n`, `f22_b_n` \[N\], `f22_consistency` \[-\] with the lateral
    /// fit; `f11_a_n`, `f11_b_n` \[N\], `f11_consistency` \[-\] with the yaw fit.
    pub columns: ColumnsOut,
    /// The speed V used \[m/s\].
    pub speed_mps: f64,
    /// The regression window actually used (whole samples) \[s\].
    pub window_s: f64,
    /// Medians of f22 from −θ1·V/2 and from θ2/2 \[N\] and of their consistency, from the
    /// first complete window on (lateral fit only).
    pub f22_medians: Option<[f64; 3]>,
    /// Medians of f11 from −θ3·V/(2l²) and from −θ4·r0/(2λl) \[N\] and of their
    /// consistency (yaw fit only).
    pub f11_medians: Option<[f64; 3]>,
}

/// The traction fits of `cfg` on one wheelset's columns.
///
/// # Errors
/// A missing column, a non-uniform time, a window out of range, a speed column that is not
/// positive or not constant within 2 %, a corner frequency too high for the sample rate, a
/// singular window under [`SingularPolicy::Error`], another `postproc` error (each naming
/// the line and time of the sample).
pub fn traction(table: &Table, cfg: &TractionConfig) -> Result<TractionOut> {
    let time = table.column(&cfg.time_column)?;
    let ts = table.interval(&cfg.time_column)?;
    let n = table.len();
    window_samples("--window", cfg.window_s, ts, n, 2, "a two-parameter fit")?;
    let speed = match &cfg.speed {
        SpeedSource::Constant(v) => *v,
        SpeedSource::Column(name) => constant_speed(table, name)?,
    };
    let params = TractionParams {
        window_s: cfg.window_s,
        singular: cfg.singular,
        ..TractionParams::new(
            speed,
            cfg.conicity,
            cfg.rolling_radius_m,
            cfg.contact_semi_spacing_m,
        )
    };
    let mut id = TractionIdentifier::new(&params, ts).context("traction")?;

    let mut columns = ColumnsOut::new();
    columns.push(cfg.time_column.clone(), time.to_vec());
    let mut f22_medians = None;
    if let Some(fit) = &cfg.lateral {
        let mut out = LateralSeries::zeros(n);
        let first = match fit {
            LateralFit::Sensors {
                force,
                lateral_acceleration,
                yaw_rate,
                corner_hz,
            } => {
                let integ =
                    BandLimitedIntegrator::new(&IntegratorParams { corner_hz: *corner_hz }, ts)
                        .map_err(|e| match e {
                            PostprocError::ParameterOutOfRange { value, .. } => crate::invalid!(
                                "--corner {value} Hz must be below a tenth of the Nyquist frequency ({} Hz at Ts = {ts} s)",
                                0.05 / ts
                            ),
                            other => Error::from(other),
                        })?;
                let (mut ydot, mut psi, mut f_hp) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                let (acc, gyro) = (table.column(lateral_acceleration)?, table.column(yaw_rate)?);
                integ
                    .kinematics_into(acc, gyro, &mut ydot, &mut psi)
                    .context("band-limited integration")?;
                integ
                    .high_pass_only(table.column(force)?, &mut f_hp)
                    .context("high-pass of the force")?;
                let inputs = LateralInputs {
                    lateral_force_n: &f_hp,
                    lateral_velocity_mps: &ydot,
                    yaw_angle_rad: &psi,
                };
                id.lateral_into(&inputs, &mut out)
            }
            LateralFit::Kinematic {
                force,
                lateral_velocity,
                yaw_angle,
            } => {
                let inputs = LateralInputs {
                    lateral_force_n: table.column(force)?,
                    lateral_velocity_mps: table.column(lateral_velocity)?,
                    yaw_angle_rad: table.column(yaw_angle)?,
                };
                id.lateral_into(&inputs, &mut out)
            }
        }
        .map_err(|e| table.explain(e, Some(time), "traction, lateral fit"))?;
        f22_medians = Some([
            median_of(&out.f22_from_velocity_n[first..]),
            median_of(&out.f22_from_yaw_n[first..]),
            median_of(&out.f22_consistency[first..]),
        ]);
        columns.push("f22_a_n", out.f22_from_velocity_n);
        columns.push("f22_b_n", out.f22_from_yaw_n);
        columns.push("f22_consistency", out.f22_consistency);
    }
    let mut f11_medians = None;
    if let Some(fit) = &cfg.yaw {
        let mut out = YawSeries::zeros(n);
        let inputs = YawInputs {
            yaw_torque_nm: table.column(&fit.torque)?,
            yaw_rate_radps: table.column(&fit.yaw_rate)?,
            lateral_displacement_m: table.column(&fit.lateral_displacement)?,
            irregularity_m: table.column(&fit.irregularity)?,
        };
        let first = id
            .yaw_into(&inputs, &mut out)
            .map_err(|e| table.explain(e, Some(time), "traction, yaw fit"))?;
        f11_medians = Some([
            median_of(&out.f11_from_yaw_rate_n[first..]),
            median_of(&out.f11_from_displacement_n[first..]),
            median_of(&out.f11_consistency[first..]),
        ]);
        columns.push("f11_a_n", out.f11_from_yaw_rate_n);
        columns.push("f11_b_n", out.f11_from_displacement_n);
        columns.push("f11_consistency", out.f11_consistency);
    }
    Ok(TractionOut {
        columns,
        speed_mps: speed,
        window_s: id.window_samples() as f64 * ts,
        f22_medians,
        f11_medians,
    })
}

/// The mean of the speed column `name`, refused unless positive and constant within 2 %.
fn constant_speed(table: &Table, name: &str) -> Result<f64> {
    let v = table.column(name)?;
    let mean = v.iter().sum::<f64>() / table.len() as f64;
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    if mean.is_nan() || mean <= 0.0 {
        bail!(
            "{}: column '{name}' has mean {mean} m/s; the traction fit needs a positive speed (or give --speed)",
            table.source()
        );
    }
    if (hi - mean).abs().max((mean - lo).abs()) > 0.02 * mean {
        bail!(
            "{}: column '{name}' runs from {lo} to {hi} m/s, more than 2 % about its mean {mean} m/s; the traction fit assumes a constant speed: cut the record or give --speed",
            table.source()
        );
    }
    Ok(mean)
}

impl TractionOut {
    /// The medians the command line prints, one indented line per fit (f11 "unavailable"
    /// without the yaw fit).
    pub fn summary(&self) -> String {
        let mut s = String::new();
        if let Some([a, b, c]) = self.f22_medians {
            s += &format!("  f22: median {a} N (−θ1·V/2), {b} N (θ2/2), consistency {c}\n");
        }
        match self.f11_medians {
            Some([a, b, c]) => {
                s += &format!(
                    "  f11: median {a} N (−θ3·V/(2l²)), {b} N (−θ4·r0/(2λl)), consistency {c}\n"
                );
            }
            None => {
                s += "  f11: unavailable (the yaw fit needs y − d; not run with --from-sensors or --fit lateral)\n"
            }
        }
        s
    }
}
