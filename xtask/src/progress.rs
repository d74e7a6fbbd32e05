//! Progress of long commands: an indicatif bar on a terminal, and where stderr is a file or a
//! pipe (CI logs, `nohup`, `| tee`), a plain line every few seconds, so a redirected run of
//! `reproduce` or `reference` never looks hung.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Seconds between plain lines.
const PLAIN_EVERY: Duration = Duration::from_secs(5);

pub struct Progress {
    bar: ProgressBar,
    plain: Option<Mutex<Plain>>,
}

/// The state behind the plain lines.
struct Plain {
    /// What the command is doing (`reference cornell-wall unguided`), before the message.
    label: String,
    unit: String,
    total: u64,
    done: u64,
    /// Steps already done when the clock started (a resumed reference), left out of the rate.
    resumed: u64,
    message: String,
    start: Instant,
    /// When the last line was printed; `None` before the first.
    last: Option<Instant>,
}

impl Progress {
    /// `total` steps of `unit` (frames, samples); a bar on a terminal, plain lines elsewhere.
    pub fn new(total: u64, unit: &str) -> Progress {
        let style = ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {unit}  {{elapsed}} < {{eta}}  {{msg}}"
        ))
        .expect("progress template");
        let bar = ProgressBar::new(total).with_style(style);
        let plain = (!std::io::stderr().is_terminal()).then(|| {
            Mutex::new(Plain {
                label: String::new(),
                unit: unit.into(),
                total,
                done: 0,
                resumed: 0,
                message: String::new(),
                start: Instant::now(),
                last: None,
            })
        });
        Progress { bar, plain }
    }

    /// What the whole command works on, at the head of every plain line.
    pub fn with_label(self, label: String) -> Progress {
        if let Some(p) = &self.plain {
            lock(p).label = label;
        }
        self
    }

    /// Steps done before this run (a resumed checkpoint): shown, but not in the rate.
    pub fn set_position(&self, done: u64) {
        if let Some(p) = &self.plain {
            let mut p = lock(p);
            (p.done, p.resumed) = (done, done);
        }
        self.bar.set_position(done);
    }

    /// What is being worked on now (scene, mode, seed, frame of total).
    pub fn set_message(&self, message: String) {
        if let Some(p) = &self.plain {
            lock(p).message.clone_from(&message);
        }
        self.bar.set_message(message);
    }

    pub fn inc(&self, steps: u64) {
        self.bar.inc(steps);
        if let Some(p) = &self.plain {
            let mut p = lock(p);
            p.done += steps;
            if p.last.is_none_or(|t| t.elapsed() >= PLAIN_EVERY) {
                p.print();
            }
        }
    }

    /// The last plain line (so a log ends with the totals), then the bar goes.
    pub fn finish_and_clear(&self) {
        if let Some(p) = &self.plain {
            lock(p).print();
        }
        self.bar.finish_and_clear();
    }
}

fn lock(p: &Mutex<Plain>) -> std::sync::MutexGuard<'_, Plain> {
    p.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl Plain {
    fn print(&mut self) {
        let elapsed = self.start.elapsed().as_secs_f64();
        let left = match self.done - self.resumed {
            0 => "?".into(),
            d => clock(elapsed * self.total.saturating_sub(self.done) as f64 / d as f64),
        };
        let what: Vec<&str> =
            [self.label.as_str(), &self.message].into_iter().filter(|s| !s.is_empty()).collect();
        eprintln!(
            "progress: {}: {} of {} {}, {} elapsed, ~{} left",
            what.join(" "),
            self.done,
            self.total,
            self.unit,
            clock(elapsed),
            left
        );
        self.last = Some(Instant::now());
    }
}

/// `1h02m03s`, `4m05s`, `12s`.
fn clock(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match (s / 3600, s / 60 % 60, s % 60) {
        (0, 0, s) => format!("{s}s"),
        (0, m, s) => format!("{m}m{s:02}s"),
        (h, m, s) => format!("{h}h{m:02}m{s:02}s"),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn clock_reads_like_a_clock() {
        assert_eq!(super::clock(12.4), "12s");
        assert_eq!(super::clock(245.0), "4m05s");
        assert_eq!(super::clock(3723.0), "1h02m03s");
    }
}
