//! The stick figure of a planar chain: a still of superposed poses (the
//! thesis' "movement pattern" figures) and an animation with a time slider
//! and play/pause. Poses are data (joint positions and named points), so
//! every model is drawn by the same code.

use crate::svg::{colour, escape, px, runs};
use std::fmt::Write;

/// The body at one instant, in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// Joint positions along the chain, base first, the last segment's distal end last.
    pub chain: Vec<[f64; 2]>,
    /// The named points, in [`Movement::point_names`] order.
    pub points: Vec<[f64; 2]>,
    /// The whole-body centre of mass.
    pub com: Option<[f64; 2]>,
}

/// A movement: poses at increasing times.
#[derive(Debug, Clone, PartialEq)]
pub struct Movement {
    /// Caption.
    pub title: String,
    /// Time of each pose (s).
    pub time: Vec<f64>,
    /// The poses.
    pub poses: Vec<Pose>,
    /// Names of the named points.
    pub point_names: Vec<String>,
    /// Height of a ground line to draw, if the body stands on one (m).
    pub ground: Option<f64>,
}

/// World-to-pixel mapping with equal scales and y up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Pixels per metre.
    pub scale: f64,
    /// World x at the left edge.
    pub x0: f64,
    /// World y at the top edge.
    pub y1: f64,
    /// Width (px).
    pub width: f64,
    /// Height (px).
    pub height: f64,
}

impl View {
    /// Pixel position of a world point.
    pub fn to_px(&self, p: [f64; 2]) -> (f64, f64) {
        ((p[0] - self.x0) * self.scale, (self.y1 - p[1]) * self.scale)
    }
}

impl Movement {
    fn all_points(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        self.poses.iter().flat_map(|p| {
            p.chain
                .iter()
                .chain(&p.points)
                .chain(p.com.as_ref())
                .copied()
        })
    }

    /// A view holding every pose with a margin, `width` pixels wide (the
    /// height follows from the extent, within 180 … 1.2 × width).
    pub fn view(&self, width: f64) -> View {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in self
            .all_points()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
        {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        if let Some(g) = self.ground {
            lo[1] = lo[1].min(g);
            hi[1] = hi[1].max(g);
        }
        if !lo[0].is_finite() {
            (lo, hi) = ([-1.0, -1.0], [1.0, 1.0]);
        }
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-3);
        let margin = 0.08 * span;
        let (w, h) = (hi[0] - lo[0] + 2.0 * margin, hi[1] - lo[1] + 2.0 * margin);
        let height = (width * h / w).clamp(180.0, 1.2 * width);
        let scale = (width / w).min(height / h);
        // Centre the extent in the picture.
        let x0 = 0.5 * (lo[0] + hi[0]) - 0.5 * width / scale;
        let y1 = 0.5 * (lo[1] + hi[1]) + 0.5 * height / scale;
        View {
            scale,
            x0,
            y1,
            width,
            height,
        }
    }

    fn open_svg(&self, s: &mut String, v: &View, class: &str) {
        let _ = write!(
            s,
            r#"<svg class="{class}" xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}" role="img"><title>{t}</title>"#,
            w = px(v.width),
            h = px(v.height),
            t = escape(&self.title)
        );
        if let Some(g) = self.ground {
            let (_, y) = v.to_px([0.0, g]);
            let _ = write!(
                s,
                r#"<line class="ground" x1="0" y1="{y}" x2="{}" y2="{y}"/>"#,
                px(v.width),
                y = px(y)
            );
        }
        if let Some(base) = self.poses.first().and_then(|p| p.chain.first()) {
            let (x, y) = v.to_px(*base);
            let _ = write!(
                s,
                r#"<path class="pin" d="M{} {} l-6 10 h12 z"/>"#,
                px(x),
                px(y)
            );
        }
    }

    fn trace(&self, s: &mut String, v: &View, k: usize) {
        let at = |p: &Pose| p.points.get(k).copied().unwrap_or([f64::NAN; 2]);
        for run in runs(self.poses.iter().map(|p| v.to_px(at(p)))) {
            let _ = write!(
                s,
                r#"<polyline class="trace" points="{run}" stroke="{}"/>"#,
                colour(k + 1)
            );
        }
    }

    /// The poses at every `every`-th instant superposed, light to dark in
    /// time, over the paths of the named points.
    pub fn still(&self, every: usize, width: f64) -> String {
        let v = self.view(width);
        let mut s = String::new();
        self.open_svg(&mut s, &v, "still");
        for k in 0..self.point_names.len() {
            self.trace(&mut s, &v, k);
        }
        let shown: Vec<usize> = (0..self.poses.len()).step_by(every.max(1)).collect();
        let n = shown.len().max(2) - 1;
        for (rank, &i) in shown.iter().enumerate() {
            let opacity = 0.2 + 0.8 * rank as f64 / n as f64;
            for run in runs(self.poses[i].chain.iter().map(|p| v.to_px(*p))) {
                let _ = write!(
                    s,
                    r#"<polyline class="bone" points="{run}" opacity="{}"/>"#,
                    px(opacity)
                );
            }
        }
        self.legend(&mut s);
        s.push_str("</svg>");
        s
    }

    fn legend(&self, s: &mut String) {
        for (k, name) in self.point_names.iter().enumerate() {
            let y = 16.0 + 15.0 * k as f64;
            let _ = write!(
                s,
                r#"<line class="trace" x1="8" y1="{y}" x2="24" y2="{y}" stroke="{}"/><text class="legend" x="28" y="{}">{}</text>"#,
                colour(k + 1),
                px(y + 4.0),
                escape(name),
                y = px(y)
            );
        }
    }

    /// The frames' pixel coordinates as JSON: `{"t": [...], "chain": [[x, y, x, y, ...], ...],
    /// "points": [[x, y, ...], ...], "com": [[x, y], ...]}`.
    pub fn frames_json(&self, v: &View) -> String {
        let mut s = String::from("{\"t\":[");
        let nums = |s: &mut String, values: &mut dyn Iterator<Item = f64>| {
            let mut first = true;
            for x in values {
                if !first {
                    s.push(',');
                }
                first = false;
                if x.is_finite() {
                    let _ = write!(s, "{}", px(x));
                } else {
                    s.push_str("null");
                }
            }
        };
        // Times to the microsecond (pixels need only two decimals).
        let times: Vec<String> = self
            .time
            .iter()
            .map(|t| {
                if t.is_finite() {
                    let v = format!("{t:.6}");
                    let v = v.trim_end_matches('0').trim_end_matches('.');
                    if v.is_empty() || v == "-" {
                        "0".to_string()
                    } else {
                        v.to_string()
                    }
                } else {
                    "null".to_string()
                }
            })
            .collect();
        s.push_str(&times.join(","));
        for (key, pick) in [("chain", 0), ("points", 1), ("com", 2)] {
            let _ = write!(s, "],\"{key}\":[");
            for (i, p) in self.poses.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                s.push('[');
                let list: Vec<[f64; 2]> = match pick {
                    0 => p.chain.clone(),
                    1 => p.points.clone(),
                    _ => p.com.into_iter().collect(),
                };
                nums(
                    &mut s,
                    &mut list.iter().flat_map(|q| {
                        let (x, y) = v.to_px(*q);
                        [x, y]
                    }),
                );
                s.push(']');
            }
        }
        s.push_str("]}");
        s
    }

    /// The animation: a picture, a play/pause button, a time slider and a
    /// speed choice. The page's script (see [`crate::html`]) runs every
    /// `.movie` element from the frames embedded in it.
    pub fn animation(&self, width: f64) -> String {
        let v = self.view(width);
        let mut s = String::from(r#"<div class="movie">"#);
        self.open_svg(&mut s, &v, "stick");
        for k in 0..self.point_names.len() {
            self.trace(&mut s, &v, k);
        }
        s.push_str(r#"<polyline class="bone now" points=""/>"#);
        for k in 0..self.point_names.len() {
            let _ = write!(
                s,
                r#"<circle class="point" r="4" fill="{}"/>"#,
                colour(k + 1)
            );
        }
        if self.poses.iter().any(|p| p.com.is_some()) {
            s.push_str(r#"<circle class="com" r="5"/>"#);
        }
        self.legend(&mut s);
        s.push_str("</svg>");
        let duration =
            self.time.last().copied().unwrap_or(0.0) - self.time.first().copied().unwrap_or(0.0);
        // Slow the playback so that it lasts at least two seconds.
        let slow = [1.0, 0.5, 0.25, 0.1, 0.05, 0.02, 0.01]
            .into_iter()
            .find(|f| duration / f >= 2.0)
            .unwrap_or(0.01);
        let _ = write!(
            s,
            r#"<div class="controls"><button class="play" type="button">play</button><input class="slider" type="range" min="0" max="{}" value="0" step="1" aria-label="time"><span class="clock">t = 0.000 s</span><select class="speed" aria-label="playback speed">"#,
            self.poses.len().saturating_sub(1)
        );
        for f in [1.0, 0.5, 0.25, 0.1, 0.05, 0.02, 0.01] {
            let _ = write!(
                s,
                r#"<option value="{f}"{}>{}</option>"#,
                if f == slow { " selected" } else { "" },
                if f == 1.0 {
                    "real time".to_string()
                } else {
                    format!("{f} × real time")
                }
            );
        }
        s.push_str("</select></div>");
        let _ = write!(
            s,
            r#"<script type="application/json" class="frames">{}</script></div>"#,
            self.frames_json(&v)
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn swing() -> Movement {
        let time: Vec<f64> = (0..=10).map(|i| i as f64 * 0.05).collect();
        let poses = time
            .iter()
            .map(|t| {
                let (a, b) = (t * 2.0, t * 3.0);
                let elbow = [0.3 * a.cos(), -0.3 * a.sin()];
                let wrist = [elbow[0] + 0.3 * b.cos(), elbow[1] + 0.3 * b.sin()];
                Pose {
                    chain: vec![[0.0, 0.0], elbow, wrist],
                    points: vec![wrist],
                    com: Some([0.5 * elbow[0], 0.5 * elbow[1]]),
                }
            })
            .collect();
        Movement {
            title: "arm".into(),
            time,
            poses,
            point_names: vec!["wrist".into()],
            ground: None,
        }
    }

    #[test]
    fn the_view_holds_every_pose_at_equal_scales() {
        let m = swing();
        let v = m.view(400.0);
        for p in m.all_points() {
            let (x, y) = v.to_px(p);
            assert!(
                (0.0..=v.width).contains(&x) && (0.0..=v.height).contains(&y),
                "{p:?}"
            );
        }
        // y points up: a higher point has a smaller pixel row.
        assert!(v.to_px([0.0, 1.0]).1 < v.to_px([0.0, 0.0]).1);
        let (a, b) = (v.to_px([0.0, 0.0]), v.to_px([0.1, 0.1]));
        assert!(((b.0 - a.0) - (a.1 - b.1)).abs() < 1e-9);
    }

    #[test]
    fn the_still_shows_every_second_pose() {
        let m = swing();
        let s = m.still(2, 400.0);
        assert_eq!(s.matches("class=\"bone\"").count(), 6); // poses 0, 2, …, 10
        assert_eq!(s.matches("class=\"trace\"").count(), 2); // the wrist path and its legend
        assert!(s.contains("wrist"));
    }

    #[test]
    fn the_animation_embeds_one_frame_per_pose() {
        let mut m = swing();
        // Frames closer than a hundredth of a second keep their own times.
        m.time = (0..=10).map(|i| i as f64 * 0.0015).collect();
        let times = m.frames_json(&m.view(400.0));
        let times: Vec<f64> = times["{\"t\":[".len()..]
            .split(']')
            .next()
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(times.len(), 11);
        assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
        assert_eq!(times[3], 0.0045);
        let m = swing();
        let a = m.animation(400.0);
        let json = a
            .split("class=\"frames\">")
            .nth(1)
            .and_then(|r| r.split("</script>").next())
            .unwrap();
        // 11 times, 11 chains of 3 joints.
        let chain = json.split("\"chain\":[").nth(1).unwrap();
        let chain = chain.split("],\"points\"").next().unwrap();
        assert_eq!(chain.split("],[").count(), 11);
        assert_eq!(chain.split(']').next().unwrap().matches(',').count(), 5);
        assert!(a.contains("max=\"10\""));
        // 0.5 s of movement plays at 0.25 × real time (2 s).
        assert!(a.contains("<option value=\"0.25\" selected>"));
    }

    #[test]
    fn a_ground_line_is_drawn_where_asked() {
        let mut m = swing();
        m.ground = Some(-0.6);
        let v = m.view(300.0);
        assert!(v.to_px([0.0, -0.6]).1 <= v.height);
        assert!(m.still(1, 300.0).contains("class=\"ground\""));
    }
}
