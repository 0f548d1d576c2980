//! When and where a run writes restart files: the model's `[restart]` table and the
//! [`RestartPlan`] a run driver follows.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{CheckpointError, RestartFile, RestartHeader, RESTART_EXTENSION};

/// The most restart files one run may schedule (each holds the whole state).
pub const MAX_RESTART_FILES: usize = 10_000;

/// `[restart]`: restart files written during the run (book: model-files.md#restart-files).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RestartSection {
    /// Times [s] at which to write a restart file (at the end of the first step that reaches
    /// each).
    #[serde(default)]
    pub times_s: Vec<f64>,
    /// Also write one every this many seconds of simulated time [s].
    #[serde(default)]
    pub interval_s: Option<f64>,
    /// Write one when Ctrl-C or SIGTERM stops the run (default: true).
    #[serde(default = "yes")]
    pub on_interrupt: bool,
}

fn yes() -> bool {
    true
}

impl Default for RestartSection {
    fn default() -> Self {
        RestartSection {
            times_s: Vec::new(),
            interval_s: None,
            on_interrupt: true,
        }
    }
}

impl RestartSection {
    /// The scheduled times in `(0, stop_time_s)`, sorted: the listed ones and the multiples of
    /// the interval. Errors: a time or interval that is not a positive finite number, or more
    /// than [`MAX_RESTART_FILES`] files (checked before the list is made).
    pub fn times_until(&self, stop_time_s: f64) -> Result<Vec<f64>, String> {
        if let Some(t) = self.times_s.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
            return Err(format!(
                "[restart] times_s: {t} is not a positive time in seconds"
            ));
        }
        let mut times: Vec<f64> = self
            .times_s
            .iter()
            .copied()
            .filter(|&t| t < stop_time_s)
            .collect();
        if let Some(dt) = self.interval_s {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(format!(
                    "[restart] interval_s: {dt} is not a positive time in seconds"
                ));
            }
            let count = (stop_time_s / dt).floor();
            if count + times.len() as f64 > MAX_RESTART_FILES as f64 {
                return Err(format!(
                    "[restart] interval_s = {dt} s asks for {count} restart files over {stop_time_s} s; at most {MAX_RESTART_FILES}"
                ));
            }
            times.extend(
                (1..=count as usize)
                    .map(|k| k as f64 * dt)
                    .filter(|&t| t < stop_time_s),
            );
        }
        if times.len() > MAX_RESTART_FILES {
            return Err(format!(
                "[restart] asks for {} restart files; at most {MAX_RESTART_FILES}",
                times.len()
            ));
        }
        times.sort_by(f64::total_cmp);
        times.dedup();
        Ok(times)
    }
}

/// A run's restart files: where they go, when they are due, what their headers say.
#[derive(Clone, Debug)]
pub struct RestartPlan {
    /// The folder they are written to (`results/…/restart/`).
    pub dir: PathBuf,
    /// Scheduled times [s], sorted.
    pub times_s: Vec<f64>,
    /// Write one when the run is interrupted.
    pub on_interrupt: bool,
    /// The header every file gets (its time, step and reason are filled in).
    pub header: RestartHeader,
    next: usize,
    /// Files written so far.
    pub written: Vec<PathBuf>,
}

impl RestartPlan {
    /// A plan writing into `dir` at `times_s` (sorted), with `header` as the template.
    pub fn new(dir: PathBuf, times_s: Vec<f64>, on_interrupt: bool, header: RestartHeader) -> Self {
        RestartPlan {
            dir,
            times_s,
            on_interrupt,
            header,
            next: 0,
            written: Vec::new(),
        }
    }

    /// Skips the times up to `time_s` (a run continued from a restart file at that time).
    pub fn skip_to(&mut self, time_s: f64, dt_s: f64) {
        while self.next < self.times_s.len() && self.times_s[self.next] <= time_s + 1e-9 * dt_s {
            self.next += 1;
        }
    }

    /// The next scheduled time, if any.
    pub fn next_time(&self) -> Option<f64> {
        self.times_s.get(self.next).copied()
    }

    /// True when the step that ended at `time_s` (of step `dt_s`) reached the next scheduled
    /// time (to within round-off of the step count).
    pub fn due(&self, time_s: f64, dt_s: f64) -> bool {
        self.next_time().is_some_and(|t| time_s >= t - 1e-9 * dt_s)
    }

    /// Writes `payload` as the restart file of step `steps` at `time_s`; a scheduled write
    /// moves on to the next time. The file is `restart_<step>.restart` (twelve digits: the
    /// names sort in time order).
    pub fn write(
        &mut self,
        payload: Vec<u8>,
        time_s: f64,
        dt_s: f64,
        steps: u64,
        reason: &str,
    ) -> Result<PathBuf, CheckpointError> {
        std::fs::create_dir_all(&self.dir).map_err(|source| CheckpointError::Io {
            path: self.dir.display().to_string(),
            source,
        })?;
        let path = self
            .dir
            .join(format!("restart_{steps:012}.{RESTART_EXTENSION}"));
        let mut header = self.header.clone();
        header.time_s = time_s;
        header.steps = steps;
        header.reason = reason.to_string();
        RestartFile { header, payload }.write(&path)?;
        self.skip_to(time_s, dt_s);
        self.written.push(path.clone());
        Ok(path)
    }
}

/// The restart file a `--restart PATH` names: the file itself, or the latest in a folder (its
/// `restart/` folder, for a results folder).
pub fn resolve_restart_path(path: &Path) -> Result<PathBuf, CheckpointError> {
    if path.is_file() {
        return Ok(path.to_path_buf());
    }
    let dir = if path.join("restart").is_dir() {
        path.join("restart")
    } else {
        path.to_path_buf()
    };
    let entries = std::fs::read_dir(&dir).map_err(|source| CheckpointError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == RESTART_EXTENSION))
        .max()
        .ok_or_else(|| CheckpointError::Format {
            path: dir.display().to_string(),
            message: "holds no restart file (restart_*.restart)".into(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_merge_list_and_interval_and_stay_bounded() {
        let s = RestartSection {
            times_s: vec![0.25, 0.1],
            interval_s: Some(0.1),
            on_interrupt: true,
        };
        let t = s.times_until(0.35).unwrap();
        assert_eq!(t, vec![0.1, 0.2, 0.25, 3.0 * 0.1]);
        let huge = RestartSection {
            interval_s: Some(1e-12),
            ..Default::default()
        };
        assert!(huge.times_until(1.0).unwrap_err().contains("at most"));
        let bad = RestartSection {
            times_s: vec![f64::NAN],
            ..Default::default()
        };
        assert!(bad.times_until(1.0).unwrap_err().contains("positive"));
    }
}
