//! Progress of long work on standard error: of one solve ([`Progress`],
//! [`SolveDisplay`]) and of a batch of cases ([`Bar`]).
//!
//! Lines redrawn in place (`\r`) are drawn only when standard error is a
//! terminal, and are erased before anything else is printed, so neither a
//! pipe, a log file nor standard output ever sees them. The texts are pure
//! functions ([`status_line`], [`batch_line`], [`bar`], [`time_left`],
//! [`duration`]) so they can be tested without a terminal.

use nlp::{IterInfo, Observer};
use std::io::{IsTerminal, Write};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The widest line drawn in place (characters): wider lines wrap on an
/// 80-column terminal and `\r` no longer redraws them.
pub const WIDTH: usize = 79;

/// Width of the bar between its brackets.
const BAR_WIDTH: usize = 12;

/// How long a solve runs before [`Progress::Line`] shows it.
const LINE_AFTER: Duration = Duration::from_secs(1);

/// How often a line drawn in place is redrawn at most.
const REDRAW: Duration = Duration::from_millis(100);

/// What a case shows of its solve on standard error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Progress {
    /// Nothing.
    Quiet,
    /// One line redrawn in place (iteration, objective, primal and dual
    /// infeasibility, step, elapsed time), only when standard error is a
    /// terminal and once the solve has run for more than a second; erased
    /// when the solve ends.
    #[default]
    Line,
    /// The table of every iteration (`optcon solve -v`), wherever standard
    /// error goes.
    Iterations,
}

/// The header of the iteration table ([`Progress::Iterations`]).
pub fn iteration_header() -> String {
    format!(
        "{:>5} {:>14} {:>10} {:>10} {:>10}",
        "iter", "objective", "inf_pr", "inf_du", "step"
    )
}

/// One row of the iteration table; ` r` marks a restoration phase.
pub fn iteration_row(it: &IterInfo) -> String {
    format!(
        "{:>5} {:>14.7e} {:>10.2e} {:>10.2e} {:>10.2e}{}",
        it.iteration,
        it.objective,
        it.infeasibility,
        it.dual_infeasibility,
        it.step,
        if it.restoration { " r" } else { "" }
    )
}

/// A value in short scientific notation, `-` where the backend has none.
fn short(x: f64) -> String {
    if x.is_nan() {
        "-".to_string()
    } else {
        format!("{x:.1e}")
    }
}

/// The one-line status of a solve ([`Progress::Line`]), `prefix` first
/// (`"start 2/8, "` in a multi-start, else empty): the time since the solve
/// began, iteration, objective, primal and dual infeasibility and step (` r`
/// in a restoration phase, as in the table). The time comes first so that a
/// line cut to [`WIDTH`] keeps it.
pub fn status_line(prefix: &str, it: &IterInfo, elapsed_s: f64) -> String {
    let line = format!(
        "{prefix}{}  iter {}  obj {:.6e}  inf_pr {}  inf_du {}  step {}{}",
        duration(elapsed_s),
        it.iteration,
        it.objective,
        short(it.infeasibility),
        short(it.dual_infeasibility),
        short(it.step),
        if it.restoration { " r" } else { "" },
    );
    line.chars().take(WIDTH).collect()
}

/// A duration for people: `3.2 s`, `6 min 48 s`, `1 h 02 min`.
pub fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0);
    if s < 59.95 {
        format!("{s:.1} s")
    } else if s < 3599.5 {
        let whole = s.round() as u64;
        format!("{} min {:02} s", whole / 60, whole % 60)
    } else {
        let minutes = (s / 60.0).round() as u64;
        format!("{} h {:02} min", minutes / 60, minutes % 60)
    }
}

/// The bar of `done` finished cases out of `total`: `[=====>     ]`, full
/// (`=` throughout) when all are done.
pub fn bar(done: usize, total: usize) -> String {
    let filled = (done.min(total) * BAR_WIDTH)
        .checked_div(total)
        .unwrap_or(BAR_WIDTH);
    let mut s = String::with_capacity(BAR_WIDTH + 2);
    s.push('[');
    s.extend(std::iter::repeat_n('=', filled));
    if filled < BAR_WIDTH {
        s.push('>');
        s.extend(std::iter::repeat_n(' ', BAR_WIDTH - filled - 1));
    }
    s.push(']');
    s
}

/// Seconds left of a batch from the mean wall time per finished case:
/// `done` cases finished `finished_s` after the start, `elapsed_s` have
/// passed; `None` before the first case finishes.
pub fn time_left(done: usize, total: usize, finished_s: f64, elapsed_s: f64) -> Option<f64> {
    if done == 0 {
        return None;
    }
    let mean = finished_s / done as f64;
    let since = (elapsed_s - finished_s).max(0.0);
    Some((mean * total.saturating_sub(done) as f64 - since).max(0.0))
}

/// The line of a batch: `[=====>     ] 7/22 arm_sagittal cc ipopt, 3.2 s
/// elapsed, about 6.8 s left`, with `count` the number shown and the bar at
/// `done` of `total`; the label is shortened (ending in `...`) so the line
/// fits [`WIDTH`].
pub fn batch_line(
    done: usize,
    count: usize,
    total: usize,
    label: &str,
    elapsed_s: f64,
    left_s: Option<f64>,
) -> String {
    let head = format!("{} {count}/{total} ", bar(done, total));
    let tail = match left_s {
        Some(left) => format!(
            ", {} elapsed, about {} left",
            duration(elapsed_s),
            duration(left)
        ),
        None => format!(", {} elapsed", duration(elapsed_s)),
    };
    let room = WIDTH.saturating_sub(head.chars().count() + tail.chars().count());
    // One line: a newline or tab in the label would break the redraw.
    let label: String = label
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    let label = if label.chars().count() <= room {
        label
    } else {
        let kept: String = label.chars().take(room.saturating_sub(3)).collect();
        format!("{kept}...")
    };
    format!("{head}{label}{tail}")
}

/// A line drawn in place on standard error.
#[derive(Debug, Default)]
struct InPlace {
    /// Characters on screen now (0: nothing drawn).
    drawn: usize,
}

impl InPlace {
    fn draw(&mut self, line: &str) {
        let n = line.chars().count();
        let pad = self.drawn.saturating_sub(n);
        let mut err = std::io::stderr().lock();
        // Progress is best effort: a failed write to standard error is not
        // worth stopping a solve for.
        let _ = write!(err, "\r{line}{:pad$}", "");
        let _ = err.flush();
        self.drawn = n;
    }

    fn clear(&mut self) {
        if self.drawn > 0 {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r{:w$}\r", "", w = self.drawn);
            let _ = err.flush();
            self.drawn = 0;
        }
    }
}

/// Shows a solve as [`Progress`] asks: an [`Observer`] for
/// `solve_observed`. A line drawn in place is erased when it is dropped.
#[derive(Debug)]
pub struct SolveDisplay {
    mode: Progress,
    prefix: String,
    started: Instant,
    last: Option<Instant>,
    line: InPlace,
}

impl SolveDisplay {
    /// A display for a solve that began at `started`; `prefix` goes first
    /// on the line (`"start 2/8, "`).
    pub fn new(mode: Progress, started: Instant, prefix: String) -> SolveDisplay {
        SolveDisplay {
            mode,
            prefix,
            started,
            last: None,
            line: InPlace::default(),
        }
    }

    /// Whether this display shows anything where standard error goes now:
    /// when it does not, the solve can run without an observer.
    pub fn shows_anything(mode: Progress) -> bool {
        match mode {
            Progress::Quiet => false,
            Progress::Line => std::io::stderr().is_terminal(),
            Progress::Iterations => true,
        }
    }
}

impl Observer for SolveDisplay {
    fn on_iteration(&mut self, it: &IterInfo) -> ControlFlow<()> {
        match self.mode {
            Progress::Quiet => {}
            Progress::Iterations => {
                if it.iteration % 20 == 0 {
                    eprintln!("{}", iteration_header());
                }
                eprintln!("{}", iteration_row(it));
            }
            Progress::Line => {
                let elapsed = self.started.elapsed();
                let due = self.last.is_none_or(|t| t.elapsed() >= REDRAW);
                if elapsed > LINE_AFTER && due {
                    let text = status_line(&self.prefix, it, elapsed.as_secs_f64());
                    self.line.draw(&text);
                    self.last = Some(Instant::now());
                }
            }
        }
        ControlFlow::Continue(())
    }
}

impl Drop for SolveDisplay {
    fn drop(&mut self) {
        self.line.clear();
    }
}

#[derive(Debug)]
struct BarState {
    total: usize,
    done: usize,
    count: usize,
    label: String,
    started: Instant,
    finished_s: f64,
    /// Whether the line is meant to be on screen.
    active: bool,
    /// When it was last drawn.
    last: Option<Instant>,
    line: InPlace,
}

impl BarState {
    fn text(&self) -> String {
        let elapsed = self.started.elapsed().as_secs_f64();
        let left = time_left(self.done, self.total, self.finished_s, elapsed);
        batch_line(
            self.done,
            self.count,
            self.total,
            &self.label,
            elapsed,
            left,
        )
    }

    fn redraw(&mut self) {
        if self.active {
            let text = self.text();
            self.line.draw(&text);
            self.last = Some(Instant::now());
        }
    }

    /// Redraws unless drawn within [`REDRAW`].
    fn refresh(&mut self) {
        if self.last.is_none_or(|t| t.elapsed() >= REDRAW) {
            self.redraw();
        }
    }
}

/// A progress bar over a batch of cases, drawn on standard error only when
/// it is a terminal (and not at all when built [`Bar::hidden`]):
/// `[=====>     ] 7/22 arm_sagittal cc ipopt, 3.2 s elapsed, about 6.8 s left`.
///
/// Whoever prints anything while it is shown calls [`Bar::clear`] first.
#[derive(Debug)]
pub struct Bar {
    state: Arc<Mutex<BarState>>,
    draws: bool,
    ticker: Option<(Arc<AtomicBool>, std::thread::JoinHandle<()>)>,
}

impl Bar {
    /// A bar over `total` cases, drawn when standard error is a terminal.
    pub fn new(total: usize) -> Bar {
        Bar::with_drawing(total, std::io::stderr().is_terminal())
    }

    /// A bar that counts but never draws (`--quiet`).
    pub fn hidden(total: usize) -> Bar {
        Bar::with_drawing(total, false)
    }

    fn with_drawing(total: usize, draws: bool) -> Bar {
        Bar {
            state: Arc::new(Mutex::new(BarState {
                total,
                done: 0,
                count: 0,
                label: String::new(),
                started: Instant::now(),
                finished_s: 0.0,
                active: false,
                last: None,
                line: InPlace::default(),
            })),
            draws,
            ticker: None,
        }
    }

    /// Whether it draws at all.
    pub fn draws(&self) -> bool {
        self.draws
    }

    fn with<R>(&self, f: impl FnOnce(&mut BarState) -> R) -> R {
        // A panic while drawing leaves nothing worth protecting.
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut s)
    }

    /// Shows the next case (`done + 1` of `total`) as running: `label`.
    pub fn show(&self, label: &str) {
        let draws = self.draws;
        self.with(|s| {
            s.count = (s.done + 1).min(s.total);
            s.label = label.to_string();
            s.active = draws;
            s.redraw();
        });
    }

    /// Adds `more` cases to the total: work found on the way (the bench's
    /// cross-checks).
    pub fn grow(&self, more: usize) {
        self.with(|s| s.total += more);
    }

    /// Counts one more case as finished (the estimate of the time left
    /// uses the mean time per finished case) without drawing.
    pub fn advance(&self) {
        self.with(|s| {
            s.done = (s.done + 1).min(s.total);
            s.finished_s = s.started.elapsed().as_secs_f64();
        });
    }

    /// Counts one more case as finished and shows `label` at the number of
    /// finished cases (a sweep's `T=0.5: solved`).
    pub fn finished(&self, label: &str) {
        self.advance();
        self.status(label);
    }

    /// Shows `label` at the number of finished cases, counting nothing.
    pub fn status(&self, label: &str) {
        let draws = self.draws;
        self.with(|s| {
            s.count = s.done;
            s.label = label.to_string();
            s.active = draws;
            s.redraw();
        });
    }

    /// Redraws the line, if shown and not drawn within the last 100 ms
    /// (its elapsed time and estimate move on): cheap to call often.
    pub fn redraw(&self) {
        self.with(BarState::refresh);
    }

    /// Erases the line; it stays away until the next [`Bar::show`] or
    /// [`Bar::finished`].
    pub fn clear(&self) {
        self.with(|s| {
            s.active = false;
            s.line.clear();
        });
    }

    /// Redraws the line every `period` from a thread of its own while it is
    /// shown, for a caller that blocks in long solves (the bench).
    pub fn tick_every(&mut self, period: Duration) {
        if !self.draws || self.ticker.is_some() {
            return;
        }
        let stop = Arc::new(AtomicBool::new(false));
        let (state, flag) = (Arc::clone(&self.state), Arc::clone(&stop));
        let handle = std::thread::spawn(move || {
            while !flag.load(Ordering::Relaxed) {
                std::thread::sleep(period);
                if flag.load(Ordering::Relaxed) {
                    break;
                }
                state.lock().unwrap_or_else(|e| e.into_inner()).redraw();
            }
        });
        self.ticker = Some((stop, handle));
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        if let Some((stop, handle)) = self.ticker.take() {
            stop.store(true, Ordering::Relaxed);
            let _ = handle.join();
        }
        self.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bar_fills_with_the_finished_share() {
        assert_eq!(bar(0, 4), format!("[>{}]", " ".repeat(BAR_WIDTH - 1)));
        assert_eq!(bar(1, 4), "[===>        ]");
        assert_eq!(bar(2, 4), "[======>     ]");
        assert_eq!(bar(4, 4), format!("[{}]", "=".repeat(BAR_WIDTH)));
        assert_eq!(bar(9, 4), bar(4, 4));
        assert_eq!(bar(0, 0), bar(4, 4));
        for done in 0..=7 {
            assert_eq!(bar(done, 7).chars().count(), BAR_WIDTH + 2);
        }
    }

    #[test]
    fn time_left_uses_the_mean_time_per_finished_case() {
        assert_eq!(time_left(0, 10, 0.0, 5.0), None);
        // 4 cases in 8 s: 2 s each, 6 left: 12 s, less the 1 s into the next.
        assert_eq!(time_left(4, 10, 8.0, 9.0), Some(11.0));
        assert_eq!(time_left(10, 10, 20.0, 20.0), Some(0.0));
        // A case running longer than the mean does not make it negative.
        assert_eq!(time_left(1, 2, 1.0, 10.0), Some(0.0));
    }

    #[test]
    fn durations_read_as_seconds_minutes_hours() {
        assert_eq!(duration(3.21), "3.2 s");
        assert_eq!(duration(-1.0), "0.0 s");
        assert_eq!(duration(59.9), "59.9 s");
        assert_eq!(duration(59.96), "1 min 00 s");
        assert_eq!(duration(408.0), "6 min 48 s");
        assert_eq!(duration(3725.0), "1 h 02 min");
        assert_eq!(duration(3599.6), "1 h 00 min");
    }

    #[test]
    fn batch_line_reads_as_documented_and_fits() {
        let line = batch_line(6, 7, 22, "arm_sagittal cc ipopt", 3.2, Some(6.8));
        assert_eq!(
            line,
            format!(
                "{} 7/22 arm_sagittal cc ipopt, 3.2 s elapsed, about 6.8 s left",
                bar(6, 22)
            )
        );
        assert_eq!(
            batch_line(0, 1, 22, "gait ct sqp", 0.04, None),
            format!("{} 1/22 gait ct sqp, 0.0 s elapsed", bar(0, 22))
        );
        let long = batch_line(3, 4, 9, &"x".repeat(200), 1.0, Some(2.0));
        assert_eq!(long.chars().count(), WIDTH);
        assert!(long.contains("...") && long.ends_with("about 2.0 s left"));
        assert!(!batch_line(1, 1, 2, "failed:\nerror", 1.0, None).contains('\n'));
    }

    #[test]
    fn status_line_has_every_quantity() {
        let it = IterInfo {
            iteration: 42,
            objective: 13.247871,
            infeasibility: 8.6e-8,
            dual_infeasibility: f64::NAN,
            step: 1.0,
            restoration: false,
        };
        let line = status_line("", &it, 3.4);
        assert_eq!(
            line,
            "3.4 s  iter 42  obj 1.324787e1  inf_pr 8.6e-8  inf_du -  step 1.0e0"
        );
        assert!(line.chars().count() <= WIDTH);
        // A wide case is cut to fit and keeps its time.
        let wide = IterInfo {
            iteration: 2999,
            objective: -1.234567e-10,
            infeasibility: 1.5e-10,
            dual_infeasibility: 2.5e-10,
            step: 3.5e-10,
            restoration: true,
        };
        let line = status_line("start 12/16, ", &wide, 3599.0);
        assert_eq!(line.chars().count(), WIDTH, "{line}");
        assert!(line.starts_with("start 12/16, 59 min 59 s  iter 2999  obj -1.234567e-10"));
        assert!(status_line("start 2/8, ", &it, 0.0).starts_with("start 2/8, 0.0 s  iter 42"));
        assert!(iteration_row(&it).starts_with("   42"));
        assert!(iteration_header().contains("objective"));
    }

    #[test]
    fn a_hidden_bar_counts_without_drawing() {
        let bar = Bar::hidden(3);
        assert!(!bar.draws());
        bar.show("a");
        bar.advance();
        bar.finished("b");
        let text = bar.with(|s| s.text());
        assert!(text.contains(" 2/3 b, "), "{text}");
        assert_eq!(bar.with(|s| s.line.drawn), 0);
    }

    #[test]
    fn a_bar_grows_by_the_cases_found_on_the_way() {
        let bar = Bar::hidden(2);
        bar.finished("a");
        bar.finished("b");
        // Two more found after both: shown as the third of four, not as
        // the second of two.
        bar.grow(2);
        bar.show("c");
        let text = bar.with(|s| s.text());
        assert!(text.contains(" 3/4 c"), "{text}");
    }
}
