//! Axis labels from a quantity and a unit: `"variance"` + `"(N m)^2 sample"` →
//! `"variance [(N·m)²·sample]"`.
//!
//! The unit is written in plain ASCII in the spec (or directly in Unicode) and rendered
//! with proper typography by [`format_unit`]:
//!
//! | written | drawn | rule |
//! |---|---|---|
//! | `N^2/Hz` | `N²/Hz` | `^` followed by an optional `-` and digits becomes superscripts |
//! | `m s^-2` | `m·s⁻²` | a space (or `*`) between two factors becomes a middle dot |
//! | `N*m` | `N·m` | |
//! | `sqrt(sample)` | `√sample` | `sqrt(x)` becomes `√x` (`√(a b)` if `x` holds a space or an operator) |
//! | `-` | `-` | dimensionless |
//!
//! Anything else is kept as written (so `kN m` → `kN·m`, `1/s` → `1/s`, `Re(s)` is not
//! a unit and belongs in the quantity).

/// The superscript form of a character of an exponent, if there is one.
fn superscript(c: char) -> Option<char> {
    Some(match c {
        '0' => '⁰',
        '1' => '¹',
        '2' => '²',
        '3' => '³',
        '4' => '⁴',
        '5' => '⁵',
        '6' => '⁶',
        '7' => '⁷',
        '8' => '⁸',
        '9' => '⁹',
        '-' => '⁻',
        _ => return None,
    })
}

/// An integer written in superscript digits (`-7` → `⁻⁷`).
pub fn superscript_int(value: i64) -> String {
    value
        .to_string()
        .chars()
        .map(|c| superscript(c).unwrap_or(c))
        .collect()
}

/// Renders a unit written in the spec's ASCII notation (see the module docs).
pub fn format_unit(unit: &str) -> String {
    let unit = unit.trim();
    let with_roots = replace_sqrt(unit);
    let chars: Vec<char> = with_roots.chars().collect();
    let mut out = String::with_capacity(unit.len() + 4);
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        match c {
            '^' => {
                // `^-12` → `⁻¹²`; a `^` not followed by an exponent is kept.
                let mut j = i + 1;
                if j < chars.len() && chars[j] == '-' {
                    j += 1;
                }
                let digits_start = j;
                while j < chars.len() && chars[j].is_ascii_digit() {
                    j += 1;
                }
                if j > digits_start {
                    out.extend(chars[i + 1..j].iter().filter_map(|&d| superscript(d)));
                    i = j;
                    continue;
                }
                out.push('^');
            }
            '*' => out.push('·'),
            ' ' => {
                // Runs of spaces between two factors become one dot; spaces next to an
                // operator are dropped.
                while i + 1 < chars.len() && chars[i + 1] == ' ' {
                    i += 1;
                }
                let prev = out.chars().last();
                let next = chars.get(i + 1).copied();
                let operator = |c: Option<char>| matches!(c, Some('/' | '·' | '(' | '*') | None);
                let closing = |c: Option<char>| matches!(c, Some('/' | '·' | ')' | '*') | None);
                if !operator(prev) && !closing(next) {
                    out.push('·');
                }
            }
            _ => out.push(c),
        }
        i += 1;
    }
    out
}

/// `sqrt(x)` → `√x`, or `√(x)` when `x` is more than one factor.
fn replace_sqrt(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("sqrt(") {
        out.push_str(&rest[..at]);
        let inner_start = at + "sqrt(".len();
        // Find the matching parenthesis.
        let mut depth = 1;
        let mut end = None;
        for (k, c) in rest[inner_start..].char_indices() {
            match c {
                '(' => depth += 1,
                ')' => {
                    depth -= 1;
                    if depth == 0 {
                        end = Some(inner_start + k);
                        break;
                    }
                }
                _ => {}
            }
        }
        let Some(end) = end else {
            // Unbalanced: keep the rest as written.
            out.push_str(&rest[at..]);
            return out;
        };
        let inner = &rest[inner_start..end];
        let simple = inner.chars().all(|c| c.is_alphanumeric() || c == '_');
        out.push('√');
        if simple {
            out.push_str(inner);
        } else {
            out.push('(');
            out.push_str(inner);
            out.push(')');
        }
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    out
}

/// The axis label as drawn: `quantity [unit]` with the unit formatted, or the quantity
/// alone when there is no unit.
pub fn axis_label(quantity: &str, unit: Option<&str>) -> String {
    match unit {
        Some(u) => format!("{} [{}]", quantity.trim(), format_unit(u)),
        None => quantity.trim().to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_render_with_superscripts_and_dots() {
        assert_eq!(format_unit("N^2/Hz"), "N²/Hz");
        assert_eq!(format_unit("m s^-2"), "m·s⁻²");
        assert_eq!(format_unit("N*m"), "N·m");
        assert_eq!(format_unit("kN m"), "kN·m");
        assert_eq!(format_unit("(N m)^2 sample"), "(N·m)²·sample");
        assert_eq!(format_unit("N m sqrt(sample)"), "N·m·√sample");
        assert_eq!(format_unit("sqrt(a b)"), "√(a·b)");
        assert_eq!(format_unit("1/s"), "1/s");
        assert_eq!(format_unit("N / m"), "N/m");
        assert_eq!(format_unit("-"), "-");
        assert_eq!(format_unit("x^"), "x^");
        assert_eq!(format_unit("sqrt(x"), "sqrt(x");
        assert_eq!(format_unit("N²/Hz"), "N²/Hz");
    }

    #[test]
    fn labels_join_quantity_and_unit() {
        assert_eq!(axis_label("time", Some("s")), "time [s]");
        assert_eq!(axis_label(" PSD ", Some("N^2/Hz")), "PSD [N²/Hz]");
        assert_eq!(axis_label("condition", None), "condition");
        assert_eq!(superscript_int(-7), "⁻⁷");
        assert_eq!(superscript_int(12), "¹²");
    }
}
