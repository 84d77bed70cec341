//! Tick label formatting that stays readable from creepage (1e-3) to forces (1e4 N).

/// How the labels of one axis are written; chosen once per axis so that all labels of
/// an axis share one notation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct AxisFormat {
    span: f64,
    notation: Notation,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Notation {
    /// Plain decimals with this many digits after the point (trailing zeros trimmed).
    Fixed(usize),
    /// `1.5e-4`, with this many mantissa digits after the point (trailing zeros trimmed).
    Scientific(usize),
}

impl AxisFormat {
    /// The format for an axis from `min` to `max`.
    ///
    /// Plain decimals while the largest end is in `[1e-3, 1e6)`, scientific otherwise.
    /// The number of digits follows the span: ticks are about a tenth of the span apart
    /// and can be 2.5 × 10^k, so three digits below the span's leading digit always
    /// show the tick exactly; trailing zeros are then removed.
    pub fn new(min: f64, max: f64) -> Self {
        let span = (max - min).abs();
        let span = if span.is_finite() && span > 0.0 {
            span
        } else {
            1.0
        };
        let largest = min.abs().max(max.abs());
        let span_exp = span.log10().floor() as i32;
        let notation = if (1e-3..1e6).contains(&largest) {
            Notation::Fixed((3 - span_exp).clamp(0, 15) as usize)
        } else {
            let largest_exp = if largest > 0.0 && largest.is_finite() {
                largest.log10().floor() as i32
            } else {
                0
            };
            Notation::Scientific((largest_exp - span_exp + 2).clamp(0, 15) as usize)
        };
        AxisFormat { span, notation }
    }

    /// The label for one tick value.
    pub fn format(&self, value: f64) -> String {
        if !value.is_finite() {
            return value.to_string();
        }
        // Rounding noise around zero (3e-17 on an axis of span 1) prints as 0.
        if value.abs() <= self.span * 1e-9 {
            return "0".to_string();
        }
        match self.notation {
            Notation::Fixed(d) => trim_zeros(&format!("{value:.d$}")),
            Notation::Scientific(d) => {
                let text = format!("{value:.d$e}");
                match text.split_once('e') {
                    Some((mantissa, exp)) => format!("{}e{exp}", trim_zeros(mantissa)),
                    None => text,
                }
            }
        }
    }
}

/// Tick positions of a base-10 log axis, in data units, both ascending.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct LogTicks {
    /// Labelled ticks (with a grid line).
    pub major: Vec<f64>,
    /// Unlabelled minor ticks (light grid lines).
    pub minor: Vec<f64>,
}

/// Most labelled decades on one axis; beyond this every k-th decade is labelled.
const MAX_LOG_LABELS: usize = 8;

/// Ticks of a log axis from `lo` to `hi` (both > 0, `lo < hi`):
///
/// - two to eight decades inside the range: a labelled tick at every decade, minor ticks
///   at 2…9 × 10ᵏ;
/// - more than eight: every k-th decade labelled (k the smallest step giving at most
///   eight labels, labelled decades divisible by k), the other decades minor;
/// - fewer than two decades: 1, 2 and 5 × 10ᵏ labelled (if that gives at least two),
///   the other multiples 1…9 minor; otherwise every multiple 1…9 × 10ᵏ labelled.
///
/// Values are within a relative 1e-9 of the range ends to count as inside. Invalid
/// ranges give no ticks.
pub fn log_ticks(lo: f64, hi: f64) -> LogTicks {
    let mut ticks = LogTicks {
        major: Vec::new(),
        minor: Vec::new(),
    };
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return ticks;
    }
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let k0 = (lo.log10() - 1e-9).floor() as i32;
    let k1 = (hi.log10() + 1e-9).ceil() as i32;
    let decade = |k: i32| 10f64.powi(k);
    let decades: Vec<i32> = (k0..=k1).filter(|&k| inside(decade(k))).collect();
    let multiples = |set: &[u32]| -> Vec<f64> {
        (k0..=k1)
            .flat_map(|k| set.iter().map(move |&m| f64::from(m) * decade(k)))
            .filter(|&v| inside(v))
            .collect()
    };
    if decades.len() > MAX_LOG_LABELS {
        let step = decades.len().div_ceil(MAX_LOG_LABELS) as i32;
        for &k in &decades {
            if k.rem_euclid(step) == 0 {
                ticks.major.push(decade(k));
            } else {
                ticks.minor.push(decade(k));
            }
        }
    } else if decades.len() >= 2 {
        ticks.major = decades.iter().map(|&k| decade(k)).collect();
        ticks.minor = multiples(&[2, 3, 4, 5, 6, 7, 8, 9]);
    } else {
        let one_two_five = multiples(&[1, 2, 5]);
        if one_two_five.len() >= 2 {
            ticks.major = one_two_five;
            ticks.minor = multiples(&[3, 4, 6, 7, 8, 9]);
        } else {
            ticks.major = multiples(&[1, 2, 3, 4, 5, 6, 7, 8, 9]);
        }
    }
    ticks
}

/// The label of a log-axis tick `m × 10ᵏ` (m = 1…9): plain decimals when every labelled
/// tick of the axis is in [1e-3, 1e4] (`0.01`, `200`), otherwise `10⁷` and `2×10⁷`.
pub fn format_log_tick(value: f64, plain: bool) -> String {
    if !(value.is_finite() && value > 0.0) {
        return value.to_string();
    }
    let k = (value.log10() + 1e-9).floor() as i32;
    let m = (value / 10f64.powi(k)).round();
    if plain {
        // m × 10^k with k in -3..=4: print with exactly the digits needed.
        let digits = (-k).max(0) as usize;
        return trim_zeros(&format!("{:.digits$}", m * 10f64.powi(k)));
    }
    let power = format!("10{}", crate::units::superscript_int(i64::from(k)));
    if m == 1.0 {
        power
    } else {
        format!("{m}×{power}")
    }
}

/// Whether the labels of these log ticks are written as plain decimals (see
/// [`format_log_tick`]).
pub fn log_labels_plain(major: &[f64]) -> bool {
    major
        .iter()
        .all(|v| (1e-3 * (1.0 - 1e-9)..=1e4 * (1.0 + 1e-9)).contains(v))
}

/// Removes trailing zeros after a decimal point, and the point itself if nothing is left.
fn trim_zeros(text: &str) -> String {
    if !text.contains('.') {
        return text.to_string();
    }
    let trimmed = text.trim_end_matches('0').trim_end_matches('.');
    if trimmed == "-0" {
        "0".to_string()
    } else {
        trimmed.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn creepage_axis_uses_plain_decimals() {
        let f = AxisFormat::new(0.0, 0.02);
        assert_eq!(f.format(0.0), "0");
        assert_eq!(f.format(0.005), "0.005");
        assert_eq!(f.format(0.0025), "0.0025");
        assert_eq!(f.format(0.015000000000000001), "0.015");
    }

    #[test]
    fn force_axis_uses_whole_numbers() {
        let f = AxisFormat::new(-20_000.0, 20_000.0);
        assert_eq!(f.format(-15_000.0), "-15000");
        assert_eq!(f.format(5_000.0), "5000");
        assert_eq!(f.format(2.9e-12), "0");
    }

    #[test]
    fn tiny_and_huge_axes_use_scientific() {
        let f = AxisFormat::new(0.0, 5e-4);
        assert_eq!(f.format(2e-4), "2e-4");
        assert_eq!(f.format(2.5e-4), "2.5e-4");
        let f = AxisFormat::new(0.0, 3e7);
        assert_eq!(f.format(1.5e7), "1.5e7");
        assert_eq!(f.format(2e7), "2e7");
    }

    #[test]
    fn log_ticks_cover_decades_with_minor_ticks() {
        let t = log_ticks(1e3, 1e7);
        assert_eq!(t.major, vec![1e3, 1e4, 1e5, 1e6, 1e7]);
        assert_eq!(t.minor.len(), 4 * 8);
        assert!(t.minor.contains(&2e3) && t.minor.contains(&9e6));
        // Less than two decades: 1-2-5 labels.
        let t = log_ticks(1.5e7, 3e8);
        assert_eq!(t.major, vec![2e7, 5e7, 1e8, 2e8]);
        // Many decades: every second labelled.
        let t = log_ticks(1e-6, 1e6);
        assert_eq!(t.major.len(), 7);
        assert!(t.major.iter().all(|v| (v.log10().round() as i32) % 2 == 0));
        assert_eq!(t.minor.len(), 6);
        assert!(log_ticks(0.0, 1.0).major.is_empty());
        assert!(log_ticks(2.0, 1.0).major.is_empty());
    }

    #[test]
    fn log_tick_labels() {
        assert_eq!(format_log_tick(1e7, false), "10⁷");
        assert_eq!(format_log_tick(2e7, false), "2×10⁷");
        assert_eq!(format_log_tick(1e-5, false), "10⁻⁵");
        assert_eq!(format_log_tick(0.01, true), "0.01");
        assert_eq!(format_log_tick(200.0, true), "200");
        assert!(log_labels_plain(&[0.01, 0.1, 1.0, 10.0]));
        assert!(!log_labels_plain(&[1e4, 1e5]));
    }

    #[test]
    fn unit_axis_and_degenerate_inputs() {
        let f = AxisFormat::new(0.0, 1.0);
        assert_eq!(f.format(0.30000000000000004), "0.3");
        assert_eq!(f.format(1.0), "1");
        assert_eq!(f.format(-0.25), "-0.25");
        let f = AxisFormat::new(3.0, 3.0);
        assert_eq!(f.format(3.0), "3");
        assert_eq!(f.format(f64::NAN), "NaN");
    }
}
