//! Progress of a run, sweep, tune or bench on stderr: a bar (with elapsed time and ETA) on a
//! terminal, and where nobody watches (a Slurm log, a pipe) a line at intervals with what is
//! done, the rate and the ETA.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Seconds between progress lines when stderr is not a terminal.
const LOG_INTERVAL: Duration = Duration::from_secs(30);

/// The environment variable that sets [`LOG_INTERVAL`] (seconds; 0: a line at every update).
pub const LOG_INTERVAL_VARIABLE: &str = "TWMR_PROGRESS_INTERVAL";

/// Progress towards `len` units on stderr.
pub struct ProgressDisplay {
    bar: Option<indicatif::ProgressBar>,
    log: Option<Mutex<Log>>,
}

/// What the log lines need.
struct Log {
    len: u64,
    unit: &'static str,
    prefix: String,
    message: String,
    position: u64,
    start: Instant,
    last: Instant,
    interval: Duration,
}

impl ProgressDisplay {
    /// Progress towards `len` `unit`s (runs, evaluations, steps): a bar of `template` on a
    /// terminal, else log lines.
    pub fn new(len: usize, template: &str, unit: &'static str) -> ProgressDisplay {
        if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(len as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
                bar.set_style(style.progress_chars("=> "));
            }
            return ProgressDisplay {
                bar: Some(bar),
                log: None,
            };
        }
        let interval = std::env::var(LOG_INTERVAL_VARIABLE)
            .ok()
            .and_then(|v| v.trim().parse::<f64>().ok())
            .filter(|s| s.is_finite() && *s >= 0.0)
            .map_or(LOG_INTERVAL, Duration::from_secs_f64);
        let now = Instant::now();
        ProgressDisplay {
            bar: None,
            log: Some(Mutex::new(Log {
                len: len as u64,
                unit,
                prefix: String::new(),
                message: String::new(),
                position: 0,
                start: now,
                last: now,
                interval,
            })),
        }
    }

    /// What the progress is of (a scene's, a sweep's name).
    pub fn set_prefix(&self, prefix: String) {
        if let Some(bar) = &self.bar {
            bar.set_prefix(prefix.clone());
        }
        if let Some(log) = &self.log
            && let Ok(mut log) = log.lock()
        {
            log.prefix = prefix;
        }
    }

    /// A note shown beside the count (the best score so far).
    pub fn set_message(&self, message: String) {
        if let Some(bar) = &self.bar {
            bar.set_message(message.clone());
        }
        if let Some(log) = &self.log
            && let Ok(mut log) = log.lock()
        {
            log.message = message;
        }
    }

    /// `position` units are done; a log line if the interval has passed since the last.
    pub fn set_position(&self, position: u64) {
        if let Some(bar) = &self.bar {
            bar.set_position(position);
        }
        if let Some(log) = &self.log
            && let Ok(mut log) = log.lock()
        {
            log.position = position;
            let now = Instant::now();
            if now.duration_since(log.last) >= log.interval && position > 0 {
                log.last = now;
                eprintln!("{}", log.line(now));
            }
        }
    }

    /// Ends the progress: the bar cleared (the caller reports what was done).
    pub fn finish_and_clear(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Log {
    /// `NAME: 12/44 runs done (27 %), 1.31 runs/s, 34 s elapsed, ETA 24 s  MESSAGE`.
    fn line(&self, now: Instant) -> String {
        let elapsed = now.duration_since(self.start).as_secs_f64();
        let rate = self.position as f64 / elapsed.max(1e-9);
        let left = self.len.saturating_sub(self.position) as f64 / rate.max(1e-12);
        let percent = 100.0 * self.position as f64 / self.len.max(1) as f64;
        let mut line = format!(
            "{}: {}/{} {} done ({percent:.0} %), {} {}/s, {} elapsed, ETA {}",
            self.prefix,
            self.position,
            self.len,
            self.unit,
            significant(rate),
            self.unit,
            duration(elapsed),
            duration(left)
        );
        if !self.message.is_empty() {
            line.push_str("  ");
            line.push_str(&self.message);
        }
        line
    }
}

/// A rate with three significant figures.
fn significant(v: f64) -> String {
    match v.abs() {
        a if a >= 100.0 => format!("{v:.0}"),
        a if a >= 10.0 => format!("{v:.1}"),
        _ => format!("{v:.2}"),
    }
}

/// A duration (s) as `42 s`, `12 min 5 s` or `3 h 20 min`.
fn duration(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "unknown".into();
    }
    let s = seconds.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {} min", s / 3600, (s % 3600) / 60),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_line_says_what_is_done_the_rate_and_the_eta() {
        let start = Instant::now();
        let log = Log {
            len: 40,
            unit: "runs",
            prefix: "sweep".into(),
            message: "best 0.1".into(),
            position: 10,
            start,
            last: start,
            interval: LOG_INTERVAL,
        };
        let line = log.line(start + Duration::from_secs(20));
        assert_eq!(
            line,
            "sweep: 10/40 runs done (25 %), 0.50 runs/s, 20 s elapsed, ETA 1 min 0 s  best 0.1"
        );
        assert_eq!(duration(7300.0), "2 h 1 min");
    }
}
