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
