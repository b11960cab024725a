//! One self-contained HTML page: styles and the animation script inline, no
//! network access. A page is a title, a few lines of facts and sections of
//! blocks.
//!
//! Opened with `#selftest` after its address, the page plays every
//! animation for a moment and writes what it saw into the body's
//! `data-selftest` attribute (frames before and after, and every script
//! error), which a headless browser can read back.

use crate::svg::escape;
use std::fmt::Write;

/// A table cell and how to mark it.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// The text.
    pub text: String,
    /// Marking.
    pub mark: Mark,
    /// A link the text leads to (a relative path beside the page).
    pub link: Option<String>,
}

/// How a cell is marked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// Plain.
    None,
    /// The best in its column (e.g. the criterion that minimises it).
    Best,
    /// A disagreement or a failure.
    Bad,
    /// An agreement or a success.
    Good,
}

impl Cell {
    /// A plain cell.
    pub fn new(text: impl Into<String>) -> Cell {
        Cell {
            text: text.into(),
            mark: Mark::None,
            link: None,
        }
    }

    /// The same cell, leading to `href`.
    pub fn link(mut self, href: impl Into<String>) -> Cell {
        self.link = Some(href.into());
        self
    }

    /// The same cell, marked.
    pub fn mark(mut self, mark: Mark) -> Cell {
        self.mark = mark;
        self
    }
}

impl<T: Into<String>> From<T> for Cell {
    fn from(t: T) -> Cell {
        Cell::new(t)
    }
}

/// A piece of a section.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A paragraph of text (escaped).
    Text(String),
    /// A warning paragraph (escaped).
    Warning(String),
    /// Preformatted text (escaped), e.g. a solver's console table.
    Pre(String),
    /// A table.
    Table {
        /// Column heads.
        header: Vec<String>,
        /// Rows of cells.
        rows: Vec<Vec<Cell>>,
    },
    /// Pictures side by side, wrapping: SVG or [`crate::stick::Movement::animation`] markup.
    Figures(Vec<String>),
    /// A list of links to files beside the page: (text, relative path).
    Links(Vec<(String, String)>),
}

/// A section: a heading and its blocks.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Heading.
    pub heading: String,
    /// Content.
    pub blocks: Vec<Block>,
}

impl Section {
    /// An empty section.
    pub fn new(heading: impl Into<String>) -> Section {
        Section {
            heading: heading.into(),
            blocks: Vec::new(),
        }
    }

    /// Appends a block.
    pub fn push(&mut self, b: Block) -> &mut Section {
        self.blocks.push(b);
        self
    }
}

/// A page.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Page {
    /// Title (also the heading).
    pub title: String,
    /// Facts under the title, as label and value.
    pub facts: Vec<(String, String)>,
    /// Sections in order.
    pub sections: Vec<Section>,
}

const STYLE: &str = r#"
body { font: 14px/1.45 system-ui, sans-serif; margin: 0 auto; max-width: 1240px; padding: 12px 20px 40px; color: #1a1a1a; }
h1 { font-size: 22px; margin: 8px 0; } h2 { font-size: 17px; margin: 28px 0 8px; border-bottom: 1px solid #ddd; }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 2px 14px; margin: 0; }
dl.facts dt { color: #555; } dl.facts dd { margin: 0; }
table { border-collapse: collapse; margin: 6px 0 10px; font-variant-numeric: tabular-nums; }
th, td { border: 1px solid #ddd; padding: 3px 8px; text-align: right; } th { background: #f4f4f4; }
td:first-child, th:first-child { text-align: left; }
td.best { font-weight: 600; background: #e8f3ff; } td.bad { background: #ffe3df; color: #8a1c0d; } td.good { background: #e6f6ea; }
p.warning { background: #fff4d6; border-left: 4px solid #e69f00; padding: 6px 10px; }
pre { background: #f7f7f7; padding: 8px; overflow-x: auto; font-size: 12px; }
.figures { display: flex; flex-wrap: wrap; gap: 12px; align-items: flex-start; }
svg { max-width: 100%; height: auto; background: #fff; }
svg text { font: 11px system-ui, sans-serif; fill: #333; } svg text.title { font-size: 13px; font-weight: 600; }
svg .grid { stroke: #e6e6e6; } svg .frame { fill: none; stroke: #999; }
svg .line { fill: none; stroke-width: 1.7; } svg .area { opacity: 0.75; stroke: #fff; stroke-width: 0.5; }
svg .bone { fill: none; stroke: #1a1a1a; stroke-width: 2.2; stroke-linejoin: round; stroke-linecap: round; }
svg .bone.now { stroke-width: 4; stroke: #0072b2; }
svg .trace { fill: none; stroke-width: 1.2; opacity: 0.8; } svg .ground { stroke: #7a5b3a; stroke-width: 2; }
svg .pin { fill: #777; } svg .com { fill: #fff; stroke: #d55e00; stroke-width: 2; }
.movie { border: 1px solid #ddd; padding: 8px; display: inline-block; }
.controls { display: flex; gap: 10px; align-items: center; margin-top: 6px; }
.controls .slider { flex: 1; min-width: 160px; } .clock { font-variant-numeric: tabular-nums; min-width: 92px; }
"#;

/// Collects script errors before anything else runs, for the self-test.
const ERRORS: &str = r#"
window.__errors = [];
window.addEventListener('error', function (e) { window.__errors.push(String(e.message)); });
(function () { var c = console.error; console.error = function () { window.__errors.push(Array.prototype.join.call(arguments, ' ')); c.apply(console, arguments); }; })();
"#;

/// Runs the animations; the self-test when asked.
const SCRIPT: &str = r#"
(function () {
  function Movie(root) {
    var data = JSON.parse(root.querySelector('script.frames').textContent);
    this.frame = 0;
    if (!data.t.length) { this.play = this.pause = function () {}; return; }
    var bone = root.querySelector('.bone.now');
    var points = root.querySelectorAll('circle.point');
    var com = root.querySelector('circle.com');
    var slider = root.querySelector('.slider');
    var button = root.querySelector('.play');
    var clock = root.querySelector('.clock');
    var speed = root.querySelector('.speed');
    var self = this, timer = null, t = data.t[0] || 0;
    this.frame = 0;
    function pairs(a) {
      var s = [];
      for (var i = 0; i + 1 < a.length; i += 2) { if (a[i] !== null && a[i + 1] !== null) s.push(a[i] + ',' + a[i + 1]); }
      return s.join(' ');
    }
    this.show = function (k) {
      k = Math.max(0, Math.min(data.t.length - 1, k));
      self.frame = k;
      bone.setAttribute('points', pairs(data.chain[k]));
      var p = data.points[k];
      for (var i = 0; i < points.length; i++) { points[i].setAttribute('cx', p[2 * i]); points[i].setAttribute('cy', p[2 * i + 1]); }
      if (com && data.com[k].length === 2) { com.setAttribute('cx', data.com[k][0]); com.setAttribute('cy', data.com[k][1]); }
      slider.value = k;
      clock.textContent = 't = ' + data.t[k].toFixed(3) + ' s';
    };
    function frameAt(time) {
      var k = 0;
      while (k + 1 < data.t.length && data.t[k + 1] <= time + 1e-12) k++;
      return k;
    }
    this.play = function () {
      if (timer) return;
      button.textContent = 'pause';
      var last = data.t.length - 1;
      if (self.frame >= last) t = data.t[0];
      timer = setInterval(function () {
        t += parseFloat(speed.value) / 30;
        if (t > data.t[last]) { t = data.t[0]; }
        self.show(frameAt(t));
      }, 1000 / 30);
    };
    this.pause = function () {
      if (timer) { clearInterval(timer); timer = null; }
      button.textContent = 'play';
    };
    button.addEventListener('click', function () { if (timer) self.pause(); else self.play(); });
    slider.addEventListener('input', function () { self.pause(); t = data.t[+slider.value]; self.show(+slider.value); });
    this.show(0);
  }
  var movies = [];
  document.querySelectorAll('.movie').forEach(function (m) { movies.push(new Movie(m)); });
  if (location.hash === '#selftest') {
    var before = movies.map(function (m) { return m.frame; });
    movies.forEach(function (m) { m.play(); });
    setTimeout(function () {
      var after = movies.map(function (m) { m.pause(); return m.frame; });
      document.body.setAttribute('data-selftest', JSON.stringify({
        movies: movies.length, before: before, after: after,
        svgs: document.querySelectorAll('svg').length, errors: window.__errors
      }));
    }, 700);
  }
})();
"#;

impl Page {
    /// A page with a title and nothing else.
    pub fn new(title: impl Into<String>) -> Page {
        Page {
            title: title.into(),
            ..Page::default()
        }
    }

    /// The whole page.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title><style>{STYLE}</style><script>{ERRORS}</script></head><body><h1>{}</h1>",
            escape(&self.title),
            escape(&self.title)
        );
        if !self.facts.is_empty() {
            s.push_str("<dl class=\"facts\">");
            for (k, v) in &self.facts {
                let _ = write!(s, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(v));
            }
            s.push_str("</dl>");
        }
        for section in &self.sections {
            let _ = write!(s, "<section><h2>{}</h2>", escape(&section.heading));
            for b in &section.blocks {
                render_block(&mut s, b);
            }
            s.push_str("</section>");
        }
        let _ = writeln!(s, "<script>{SCRIPT}</script></body></html>");
        s
    }
}

fn render_block(s: &mut String, b: &Block) {
    match b {
        Block::Text(t) => {
            let _ = write!(s, "<p>{}</p>", escape(t));
        }
        Block::Warning(t) => {
            let _ = write!(s, "<p class=\"warning\">{}</p>", escape(t));
        }
        Block::Pre(t) => {
            let _ = write!(s, "<pre>{}</pre>", escape(t));
        }
        Block::Table { header, rows } => {
            s.push_str("<table>");
            if header.iter().any(|h| !h.is_empty()) {
                s.push_str("<thead><tr>");
                for h in header {
                    let _ = write!(s, "<th>{}</th>", escape(h));
                }
                s.push_str("</tr></thead>");
            }
            s.push_str("<tbody>");
            for row in rows {
                s.push_str("<tr>");
                for c in row {
                    let class = match c.mark {
                        Mark::None => "",
                        Mark::Best => " class=\"best\"",
                        Mark::Bad => " class=\"bad\"",
                        Mark::Good => " class=\"good\"",
                    };
                    match &c.link {
                        None => {
                            let _ = write!(s, "<td{class}>{}</td>", escape(&c.text));
                        }
                        Some(href) => {
                            let _ = write!(
                                s,
                                "<td{class}><a href=\"{}\">{}</a></td>",
                                escape(href),
                                escape(&c.text)
                            );
                        }
                    }
                }
                s.push_str("</tr>");
            }
            s.push_str("</tbody></table>");
        }
        Block::Links(links) => {
            s.push_str("<ul class=\"links\">");
            for (text, href) in links {
                let _ = write!(
                    s,
                    "<li><a href=\"{}\">{}</a></li>",
                    escape(href),
                    escape(text)
                );
            }
            s.push_str("</ul>");
        }
        Block::Figures(f) => {
            s.push_str("<div class=\"figures\">");
            for x in f {
                s.push_str(x);
            }
            s.push_str("</div>");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_page_is_self_contained_and_escaped() {
        let mut p = Page::new("arm <cc>");
        p.facts.push(("status".into(), "solved".into()));
        let mut s = Section::new("costs");
        s.push(Block::Table {
            header: vec!["term".into(), "value".into()],
            rows: vec![vec![
                Cell::new("Pi_cc").link("a&b.html"),
                Cell::new("13.25").mark(Mark::Best),
            ]],
        })
        .push(Block::Warning("a & b".into()))
        .push(Block::Links(vec![("arm cc".into(), "arm_cc.html".into())]));
        p.sections.push(s);
        let html = p.render();
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(html.contains("<title>arm &lt;cc&gt;</title>"));
        assert!(html.contains("<td class=\"best\">13.25</td>"));
        assert!(html.contains("<td><a href=\"a&amp;b.html\">Pi_cc</a></td>"));
        assert!(html.contains("a &amp; b"));
        assert!(html.contains("<li><a href=\"arm_cc.html\">arm cc</a></li>"));
        assert_eq!(html.matches("<thead>").count(), 1);
        let bare = Page {
            sections: vec![Section {
                heading: "h".into(),
                blocks: vec![Block::Table {
                    header: vec![String::new(); 2],
                    rows: vec![vec![Cell::new("a"), Cell::new("b")]],
                }],
            }],
            ..Page::new("t")
        };
        assert!(!bare.render().contains("<thead>"));
        // No external resources.
        for needle in ["src=\"http", "href=\"http", "<link", "@import"] {
            assert!(!html.contains(needle), "{needle}");
        }
    }
}
