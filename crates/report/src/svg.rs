//! The few SVG pieces the plots and figures share: escaping, a colour
//! palette and compact coordinates.

use std::fmt::Write;

/// Escapes text for XML character data and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Ten colours that stay distinct on white and for common colour blindness
/// (the Okabe–Ito set, then darker tones).
pub const PALETTE: [&str; 10] = [
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#8c564b",
    "#7f7f7f", "#bcbd22",
];

/// The palette colour of series `i`.
pub fn colour(i: usize) -> &'static str {
    PALETTE[i % PALETTE.len()]
}

/// A pixel coordinate with two decimals, trailing zeros dropped.
pub fn px(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// A polyline's `points` attribute; non-finite points split the line, so
/// this returns one attribute per unbroken run of at least one point.
pub fn runs(points: impl IntoIterator<Item = (f64, f64)>) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            if !cur.is_empty() {
                cur.push(' ');
            }
            let _ = write!(cur, "{},{}", px(x), px(y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped() {
        assert_eq!(
            escape(r#"a<b & "c" 'd'>"#),
            "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;"
        );
    }

    #[test]
    fn coordinates_are_compact() {
        assert_eq!(px(12.0), "12");
        assert_eq!(px(12.345), "12.35");
        assert_eq!(px(-0.001), "0");
        assert_eq!(px(0.5), "0.5");
    }

    #[test]
    fn non_finite_points_break_the_line() {
        let r = runs([(0.0, 1.0), (1.0, 2.0), (f64::NAN, 0.0), (3.0, 4.0)]);
        assert_eq!(r, vec!["0,1 1,2".to_string(), "3,4".to_string()]);
        assert!(runs([(f64::INFINITY, 0.0)]).is_empty());
    }
}
