//! Axis ranges and tick marks at "nice" numbers (1, 2 or 5 times a power of ten).

/// An axis: its range and the tick values inside it.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Lower end of the drawn range.
    pub lo: f64,
    /// Upper end of the drawn range.
    pub hi: f64,
    /// Tick values, ascending, inside `[lo, hi]`.
    pub ticks: Vec<f64>,
    /// Distance between ticks.
    pub step: f64,
}

/// The nice step (1, 2 or 5 × 10^k) closest above `span / target` ticks.
pub fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let power = 10f64.powf(raw.log10().floor());
    let mantissa = raw / power;
    let nice = if mantissa <= 1.0 {
        1.0
    } else if mantissa <= 2.0 {
        2.0
    } else if mantissa <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * power
}

impl Axis {
    /// An axis covering `[min, max]` (finite values of the data), widened to
    /// whole steps; a flat or empty range is opened around its value.
    pub fn covering(min: f64, max: f64, target: usize) -> Axis {
        let (mut min, mut max) = if min.is_finite() && max.is_finite() && min <= max {
            (min, max)
        } else {
            (0.0, 1.0)
        };
        if max - min <= 1e-12 * max.abs().max(min.abs()).max(1e-300) {
            let pad = if min == 0.0 { 1.0 } else { 0.1 * min.abs() };
            min -= pad;
            max += pad;
        }
        let step = nice_step(max - min, target);
        let lo = (min / step + 1e-9).floor() * step;
        let hi = (max / step - 1e-9).ceil() * step;
        let n = ((hi - lo) / step).round() as usize;
        let ticks = (0..=n)
            .map(|i| {
                let t = lo + i as f64 * step;
                // Snap round-off to zero so the label reads "0".
                if t.abs() < 1e-9 * step {
                    0.0
                } else {
                    t
                }
            })
            .collect();
        Axis {
            lo,
            hi,
            ticks,
            step,
        }
    }

    /// Maps `v` from the axis range to `[a, b]` (pixels).
    pub fn map(&self, v: f64, a: f64, b: f64) -> f64 {
        a + (v - self.lo) / (self.hi - self.lo) * (b - a)
    }
}

/// A tick label with as many decimals as the step needs; scientific notation
/// for very large or very small magnitudes.
pub fn label(v: f64, step: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let scale = v.abs().max(step.abs());
    if !(1e-3..1e5).contains(&scale) {
        let digits =
            ((scale.log10().floor() - step.abs().log10().floor()).max(0.0) as usize).min(6);
        return format!("{v:.digits$e}");
    }
    let decimals = (-step.abs().log10().floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// The labels of one axis's ticks, all in one notation: scientific when the
/// largest tick is very large or very small (with the mantissa digits the
/// step needs), else as many decimals as the step needs. A tiny step on a
/// large offset, which scientific notation could not tell apart, gets
/// decimals.
pub fn labels(ticks: &[f64], step: f64) -> Vec<String> {
    let scale = ticks.iter().fold(step.abs(), |m, t| m.max(t.abs()));
    let decimals = (-step.abs().log10().floor()).max(0.0) as usize;
    let digits = (scale.log10().floor() - step.abs().log10().floor()).max(0.0) as usize;
    let scientific = !(1e-3..1e5).contains(&scale) && digits <= 6;
    ticks
        .iter()
        .map(|&v| {
            if v == 0.0 {
                "0".to_string()
            } else if scientific {
                format!("{v:.digits$e}")
            } else {
                format!("{v:.decimals$}")
            }
        })
        .collect()
}

/// A number for tables and captions: 4 significant digits.
pub fn number(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(nice_step(10.0, 5), 2.0);
        assert_eq!(nice_step(1.0, 4), 0.5);
        assert_eq!(nice_step(7.3, 5), 2.0);
        assert!((nice_step(0.03, 3) - 0.01).abs() < 1e-15);
        assert_eq!(nice_step(900.0, 4), 500.0);
    }

    #[test]
    fn an_axis_covers_the_data_with_whole_steps() {
        let a = Axis::covering(-0.37, 1.52, 5);
        assert_eq!(a.step, 0.5);
        assert!((a.lo + 0.5).abs() < 1e-12 && (a.hi - 2.0).abs() < 1e-12);
        assert_eq!(a.ticks.len(), 6);
        assert_eq!(a.ticks[1], 0.0);
        assert!(a.lo <= -0.37 && a.hi >= 1.52);
        // Data exactly on a tick is not widened by a step.
        let b = Axis::covering(0.0, 1.0, 5);
        assert_eq!((b.lo, b.hi), (0.0, 1.0));
    }

    #[test]
    fn flat_and_empty_ranges_are_opened() {
        let a = Axis::covering(3.0, 3.0, 5);
        assert!(a.lo < 3.0 && a.hi > 3.0);
        let z = Axis::covering(0.0, 0.0, 5);
        assert!(z.lo < 0.0 && z.hi > 0.0);
        let e = Axis::covering(f64::INFINITY, f64::NEG_INFINITY, 5);
        assert_eq!((e.lo, e.hi), (0.0, 1.0));
    }

    #[test]
    fn mapping_is_affine_onto_the_pixels() {
        let a = Axis::covering(0.0, 10.0, 5);
        assert_eq!(a.map(0.0, 50.0, 450.0), 50.0);
        assert_eq!(a.map(10.0, 50.0, 450.0), 450.0);
        assert_eq!(a.map(5.0, 300.0, 100.0), 200.0);
    }

    #[test]
    fn an_axis_labels_its_ticks_in_one_notation() {
        let a = Axis::covering(-1e6, 1e6, 4);
        assert_eq!(
            labels(&a.ticks, a.step),
            ["-1.0e6", "-5.0e5", "0", "5.0e5", "1.0e6"]
        );
        let b = Axis::covering(0.0, 0.0012, 5);
        assert_eq!(
            labels(&b.ticks, b.step),
            ["0", "0.0005", "0.0010", "0.0015"]
        );
        // A tiny span on a large offset stays readable.
        let c = Axis::covering(1e6, 1e6 + 1e-3, 2);
        let l = labels(&c.ticks, c.step);
        let mut distinct = l.clone();
        distinct.dedup();
        assert_eq!(distinct.len(), l.len(), "{l:?}");
    }

    #[test]
    fn labels_carry_the_decimals_of_the_step() {
        assert_eq!(label(0.5, 0.5), "0.5");
        assert_eq!(label(2.0, 0.5), "2.0");
        assert_eq!(label(400.0, 100.0), "400");
        assert_eq!(label(0.0, 0.1), "0");
        assert_eq!(label(2e6, 1e6), "2e6");
        assert_eq!(label(2.5e-5, 5e-6), "2.5e-5");
        assert_eq!(number(13.247871), "13.25");
        assert_eq!(number(0.17551), "0.1755");
        assert_eq!(number(2.5695e7), "2.570e7");
    }
}
