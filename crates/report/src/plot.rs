//! Plots as SVG: curves against time, stacked areas (shares of a total) and
//! paths in the plane drawn to scale.

use crate::svg::{colour, escape, px, runs};
use crate::ticks::{labels, Axis};
use std::fmt::Write;

/// One curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, as many as `x`.
    pub y: Vec<f64>,
    /// Drawn dashed (e.g. a second backend over the first).
    pub dashed: bool,
    /// A dot at every point (e.g. the control stations).
    pub markers: bool,
    /// Palette index of its colour (default: its place in the plot), so
    /// that curves of one kind share a colour across plots.
    pub colour: Option<usize>,
}

impl Series {
    /// A solid curve without markers.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Series {
        Series {
            label: label.into(),
            x,
            y,
            dashed: false,
            markers: false,
            colour: None,
        }
    }

    /// The same curve in palette colour `i`.
    pub fn coloured(mut self, i: usize) -> Series {
        self.colour = Some(i);
        self
    }

    fn colour_of(&self, place: usize) -> &'static str {
        colour(self.colour.unwrap_or(place))
    }

    /// The same curve, dashed.
    pub fn dashed(mut self) -> Series {
        self.dashed = true;
        self
    }

    /// The same curve, with a dot at every point.
    pub fn with_markers(mut self) -> Series {
        self.markers = true;
        self
    }

    fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.x.iter().copied().zip(self.y.iter().copied())
    }
}

/// How the series are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Curves y(x).
    Lines,
    /// Areas stacked in series order; every series shares the first one's x.
    Stacked,
    /// Paths (x, y) in the plane with equal scales on both axes; a dot marks
    /// each path's start and a square its end.
    Path,
}

/// A plot and its data.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// Title above the plot.
    pub title: String,
    /// Label of the horizontal axis, with its unit.
    pub x_label: String,
    /// Label of the vertical axis, with its unit.
    pub y_label: String,
    /// How to draw.
    pub kind: Kind,
    /// The data.
    pub series: Vec<Series>,
    /// Width in pixels (the page scales it to its column).
    pub width: f64,
    /// Height in pixels.
    pub height: f64,
}

/// Where the plot area lies in the picture and the axes it shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// Left edge of the plot area (px).
    pub left: f64,
    /// Right edge (px).
    pub right: f64,
    /// Top edge (px).
    pub top: f64,
    /// Bottom edge (px).
    pub bottom: f64,
}

impl Layout {
    /// The pixel position of a data point.
    pub fn to_px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            self.x.map(x, self.left, self.right),
            self.y.map(y, self.bottom, self.top),
        )
    }
}

/// Cumulative sums of the series' ordinates: row `i` is the upper boundary
/// of area `i` (the sum of series 0..=i); points a series lacks count as 0.
pub fn stack(series: &[Series]) -> Vec<Vec<f64>> {
    let n = series.first().map_or(0, |s| s.x.len());
    let mut sum = vec![0.0; n];
    series
        .iter()
        .map(|s| {
            for (k, acc) in sum.iter_mut().enumerate() {
                let v = s.y.get(k).copied().unwrap_or(0.0);
                if v.is_finite() {
                    *acc += v;
                }
            }
            sum.clone()
        })
        .collect()
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
}

impl Plot {
    /// Curves y(x).
    pub fn lines(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Plot {
        Plot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            kind: Kind::Lines,
            series,
            width: 560.0,
            height: 300.0,
        }
    }

    /// Stacked areas.
    pub fn stacked(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Plot {
        Plot {
            kind: Kind::Stacked,
            ..Plot::lines(title, x_label, y_label, series)
        }
    }

    /// Paths in the plane, to scale.
    pub fn path(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Plot {
        Plot {
            kind: Kind::Path,
            height: 360.0,
            ..Plot::lines(title, x_label, y_label, series)
        }
    }

    fn legend_width(&self) -> f64 {
        if self.series.len() < 2 && self.kind != Kind::Stacked {
            return 0.0;
        }
        let chars = self
            .series
            .iter()
            .map(|s| s.label.chars().count())
            .max()
            .unwrap_or(0);
        (chars as f64 * 6.6 + 34.0).min(230.0)
    }

    /// The picture's height: enough for the legend's rows.
    fn full_height(&self) -> f64 {
        if self.legend_width() == 0.0 {
            self.height
        } else {
            self.height
                .max(30.0 + 16.0 * self.series.len() as f64 + 10.0)
        }
    }

    /// The axes and the plot area.
    pub fn layout(&self) -> Layout {
        let (left, top) = (62.0, 30.0);
        let right = self.width - 14.0 - self.legend_width();
        let bottom = self.full_height() - 42.0;
        let (x0, x1) = range(self.series.iter().flat_map(|s| s.x.iter().copied()));
        let (y0, y1) = match self.kind {
            Kind::Stacked => {
                let top_row = stack(&self.series).pop().unwrap_or_default();
                let (lo, hi) = range(top_row.into_iter());
                (lo.min(0.0), hi.max(0.0))
            }
            _ => range(self.series.iter().flat_map(|s| s.y.iter().copied())),
        };
        let mut x = Axis::covering(x0, x1, 6);
        let mut y = Axis::covering(y0, y1, 5);
        if self.kind == Kind::Path {
            // Equal scales: widen the axis with fewer pixels per unit.
            let sx = (right - left) / (x.hi - x.lo);
            let sy = (bottom - top) / (y.hi - y.lo);
            if sx > sy {
                let span = (right - left) / sy;
                let mid = 0.5 * (x.lo + x.hi);
                x = Axis::covering(mid - 0.5 * span, mid + 0.5 * span, 6);
                x.lo = mid - 0.5 * span;
                x.hi = mid + 0.5 * span;
                x.ticks.retain(|t| (x.lo..=x.hi).contains(t));
            } else {
                let span = (bottom - top) / sx;
                let mid = 0.5 * (y.lo + y.hi);
                y = Axis::covering(mid - 0.5 * span, mid + 0.5 * span, 5);
                y.lo = mid - 0.5 * span;
                y.hi = mid + 0.5 * span;
                y.ticks.retain(|t| (y.lo..=y.hi).contains(t));
            }
        }
        Layout {
            x,
            y,
            left,
            right,
            top,
            bottom,
        }
    }

    /// The plot as one `<svg>` element.
    pub fn svg(&self) -> String {
        let l = self.layout();
        let mut s = String::new();
        let _ = write!(
            s,
            r#"<svg class="plot" xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}" role="img"><title>{t}</title>"#,
            w = px(self.width),
            h = px(self.full_height()),
            t = escape(&self.title)
        );
        let _ = write!(
            s,
            r#"<text class="title" x="{}" y="18">{}</text>"#,
            px(l.left),
            escape(&self.title)
        );
        // Grid, ticks and labels.
        for (&t, text) in l.x.ticks.iter().zip(labels(&l.x.ticks, l.x.step)) {
            let (x, _) = l.to_px(t, l.y.lo);
            let _ = write!(
                s,
                r#"<line class="grid" x1="{x}" y1="{}" x2="{x}" y2="{}"/><text class="tick" x="{x}" y="{}" text-anchor="middle">{}</text>"#,
                px(l.top),
                px(l.bottom),
                px(l.bottom + 15.0),
                escape(&text),
                x = px(x)
            );
        }
        for (&t, text) in l.y.ticks.iter().zip(labels(&l.y.ticks, l.y.step)) {
            let (_, y) = l.to_px(l.x.lo, t);
            let _ = write!(
                s,
                r#"<line class="grid" x1="{}" y1="{y}" x2="{}" y2="{y}"/><text class="tick" x="{}" y="{}" text-anchor="end">{}</text>"#,
                px(l.left),
                px(l.right),
                px(l.left - 5.0),
                px(y + 4.0),
                escape(&text),
                y = px(y)
            );
        }
        let _ = write!(
            s,
            r#"<rect class="frame" x="{}" y="{}" width="{}" height="{}"/>"#,
            px(l.left),
            px(l.top),
            px(l.right - l.left),
            px(l.bottom - l.top)
        );
        let _ = write!(
            s,
            r#"<text class="axis" x="{}" y="{}" text-anchor="middle">{}</text>"#,
            px(0.5 * (l.left + l.right)),
            px(self.full_height() - 6.0),
            escape(&self.x_label)
        );
        let _ = write!(
            s,
            r#"<text class="axis" transform="translate(14 {}) rotate(-90)" text-anchor="middle">{}</text>"#,
            px(0.5 * (l.top + l.bottom)),
            escape(&self.y_label)
        );
        // Data, clipped to the plot area.
        let clip = format!("clip{:x}", fingerprint(self));
        let _ = write!(
            s,
            r#"<clipPath id="{clip}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath><g clip-path="url(#{clip})">"#,
            px(l.left),
            px(l.top),
            px(l.right - l.left),
            px(l.bottom - l.top)
        );
        match self.kind {
            Kind::Stacked => self.draw_stacked(&mut s, &l),
            _ => self.draw_lines(&mut s, &l),
        }
        s.push_str("</g>");
        self.draw_legend(&mut s, &l);
        s.push_str("</svg>");
        s
    }

    fn draw_lines(&self, s: &mut String, l: &Layout) {
        for (i, series) in self.series.iter().enumerate() {
            let c = series.colour_of(i);
            let dash = if series.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            for run in runs(series.points().map(|(x, y)| l.to_px(x, y))) {
                let _ = write!(
                    s,
                    r#"<polyline class="line" points="{run}" stroke="{c}"{dash}/>"#
                );
            }
            if series.markers {
                for (x, y) in series
                    .points()
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                {
                    let (x, y) = l.to_px(x, y);
                    let _ = write!(
                        s,
                        r#"<circle cx="{}" cy="{}" r="2.4" fill="{c}"/>"#,
                        px(x),
                        px(y)
                    );
                }
            }
            if self.kind == Kind::Path {
                let finite: Vec<(f64, f64)> = series
                    .points()
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .collect();
                if let (Some(&(x0, y0)), Some(&(x1, y1))) = (finite.first(), finite.last()) {
                    let (a, b) = l.to_px(x0, y0);
                    let (e, f) = l.to_px(x1, y1);
                    let _ = write!(
                        s,
                        r#"<circle cx="{}" cy="{}" r="3.5" fill="{c}"/><rect x="{}" y="{}" width="7" height="7" fill="{c}"/>"#,
                        px(a),
                        px(b),
                        px(e - 3.5),
                        px(f - 3.5)
                    );
                }
            }
        }
    }

    fn draw_stacked(&self, s: &mut String, l: &Layout) {
        let Some(first) = self.series.first() else {
            return;
        };
        let xs = &first.x;
        let tops = stack(&self.series);
        let mut below = vec![0.0; xs.len()];
        for (i, top) in tops.iter().enumerate() {
            let mut pts = String::new();
            for (k, &x) in xs.iter().enumerate().filter(|(_, x)| x.is_finite()) {
                let (a, b) = l.to_px(x, top[k]);
                let _ = write!(pts, "{},{} ", px(a), px(b));
            }
            for (k, &x) in xs.iter().enumerate().rev().filter(|(_, x)| x.is_finite()) {
                let (a, b) = l.to_px(x, below[k]);
                let _ = write!(pts, "{},{} ", px(a), px(b));
            }
            let _ = write!(
                s,
                r#"<polygon class="area" points="{}" fill="{}"/>"#,
                pts.trim_end(),
                self.series[i].colour_of(i)
            );
            below.clone_from(top);
        }
    }

    fn draw_legend(&self, s: &mut String, l: &Layout) {
        if self.legend_width() == 0.0 {
            return;
        }
        let x = l.right + 12.0;
        let n = self.series.len();
        for (i, series) in self.series.iter().enumerate() {
            // Stacked areas list top down, as they are drawn.
            let row = if self.kind == Kind::Stacked {
                n - 1 - i
            } else {
                i
            };
            let y = l.top + 6.0 + 16.0 * row as f64;
            let c = series.colour_of(i);
            match self.kind {
                Kind::Stacked => {
                    let _ = write!(
                        s,
                        r#"<rect x="{}" y="{}" width="14" height="9" fill="{c}"/>"#,
                        px(x),
                        px(y - 4.5)
                    );
                }
                _ => {
                    let dash = if series.dashed {
                        r#" stroke-dasharray="6 4""#
                    } else {
                        ""
                    };
                    let _ = write!(
                        s,
                        r#"<line class="line" x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="{c}"{dash}/>"#,
                        px(x),
                        px(x + 16.0),
                        y = px(y)
                    );
                }
            }
            let _ = write!(
                s,
                r#"<text class="legend" x="{}" y="{}">{}</text>"#,
                px(x + 20.0),
                px(y + 4.0),
                escape(&series.label)
            );
        }
    }
}

/// A short hash of a plot's text, to give its clip path a page-unique id.
fn fingerprint(p: &Plot) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    let mut feed = |b: &[u8]| {
        for &x in b {
            h ^= x as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    feed(p.title.as_bytes());
    feed(p.x_label.as_bytes());
    feed(p.y_label.as_bytes());
    feed(&[p.kind as u8]);
    feed(&p.width.to_bits().to_le_bytes());
    feed(&p.height.to_bits().to_le_bytes());
    for s in &p.series {
        feed(s.label.as_bytes());
        for v in s.x.iter().chain(&s.y) {
            feed(&v.to_bits().to_le_bytes());
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Series {
        Series::new("ramp", vec![0.0, 1.0, 2.0], vec![0.0, 5.0, 10.0])
    }

    #[test]
    fn the_data_corners_map_onto_the_plot_area() {
        let p = Plot::lines("t", "x", "y", vec![ramp()]);
        let l = p.layout();
        assert_eq!(l.to_px(0.0, 0.0), (l.left, l.bottom));
        assert_eq!(l.to_px(2.0, 10.0), (l.right, l.top));
        let svg = p.svg();
        let first = format!("{},{}", px(l.left), px(l.bottom));
        assert!(svg.contains(&format!("points=\"{first} ")), "{svg}");
    }

    #[test]
    fn stacked_areas_sum_the_series() {
        let a = Series::new("a", vec![0.0, 1.0], vec![1.0, 2.0]);
        let b = Series::new("b", vec![0.0, 1.0], vec![3.0, f64::NAN]);
        let tops = stack(&[a.clone(), b.clone()]);
        assert_eq!(tops, vec![vec![1.0, 2.0], vec![4.0, 2.0]]);
        let p = Plot::stacked("s", "t", "N", vec![a, b]);
        let l = p.layout();
        assert!(l.y.lo <= 0.0 && l.y.hi >= 4.0);
        assert_eq!(p.svg().matches("<polygon").count(), 2);
    }

    #[test]
    fn paths_are_drawn_to_scale() {
        let s = Series::new("wrist", vec![0.0, 0.4], vec![0.0, 0.1]);
        let l = Plot::path("p", "x", "y", vec![s]).layout();
        let sx = (l.right - l.left) / (l.x.hi - l.x.lo);
        let sy = (l.bottom - l.top) / (l.y.hi - l.y.lo);
        assert!((sx - sy).abs() < 1e-9 * sx, "{sx} {sy}");
        assert!(l.x.lo <= 0.0 && l.x.hi >= 0.4 && l.y.lo <= 0.0 && l.y.hi >= 0.1);
        // A tall path widens the horizontal axis instead.
        let tall = Series::new("toe", vec![0.0, 0.01], vec![0.0, 0.5]);
        let l = Plot::path("p", "x", "y", vec![tall]).layout();
        let sx = (l.right - l.left) / (l.x.hi - l.x.lo);
        let sy = (l.bottom - l.top) / (l.y.hi - l.y.lo);
        assert!((sx - sy).abs() < 1e-9 * sx, "{sx} {sy}");
        assert!(l.x.hi - l.x.lo > 0.5 && l.y.lo <= 0.0 && l.y.hi >= 0.5);
    }

    #[test]
    fn clip_paths_differ_between_plot_kinds_and_legends_fit() {
        let s = Series::new("a", vec![0.0, 1.0], vec![0.0, 1.0]);
        let id = |p: &Plot| p.svg().split("clipPath id=\"").nth(1).unwrap()[..12].to_string();
        let lines = Plot::lines("t", "x", "y", vec![s.clone()]);
        let path = Plot::path("t", "x", "y", vec![s.clone()]);
        assert_ne!(id(&lines), id(&path));
        let many: Vec<Series> = (0..30)
            .map(|i| Series::new(format!("s{i}"), s.x.clone(), s.y.clone()))
            .collect();
        let p = Plot::lines("many", "x", "y", many);
        let svg = p.svg();
        let height: f64 = svg
            .split("height=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(height >= 30.0 + 16.0 * 30.0, "{height}");
    }

    #[test]
    fn legends_dashes_and_markers_are_drawn() {
        let p = Plot::lines(
            "q <1>",
            "t [s]",
            "q [rad]",
            vec![ramp(), ramp().dashed().with_markers()],
        );
        let svg = p.svg();
        assert!(svg.contains("q &lt;1&gt;"));
        assert_eq!(svg.matches("stroke-dasharray").count(), 2); // the curve and its legend
        assert_eq!(svg.matches("<circle").count(), 3);
        assert_eq!(svg.matches("class=\"legend\"").count(), 2);
        assert_eq!(svg.matches("<svg").count(), svg.matches("</svg>").count());
        let same = Plot::lines("c", "t", "y", vec![ramp().coloured(3), ramp().coloured(3)]).svg();
        assert_eq!(same.matches(crate::svg::colour(3)).count(), 4); // two curves, two legend lines
        assert!(!same.contains(crate::svg::colour(0)));
    }

    #[test]
    fn empty_and_broken_data_still_draw() {
        let svg = Plot::lines("none", "t", "y", vec![]).svg();
        assert!(svg.ends_with("</svg>"));
        let nan = Series::new("nan", vec![0.0, 1.0], vec![f64::NAN, f64::NAN]);
        let svg = Plot::lines("nan", "t", "y", vec![nan]).svg();
        assert!(!svg.contains("<polyline"));
    }
}
