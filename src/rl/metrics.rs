//! `metrics.csv`, the one record of a training run: one [`UpdateMetrics`] row per PPO
//! update, CleanRL's column names plus the task's success figures. This module is the only
//! place that writes or reads it (the trainer, the commands, the plots and the app's loaded
//! runs all go through [`write_csv`] and [`read_csv`]).
//!
//! Numbers are written in Rust's shortest round-trip form, so a row read back is the row
//! written; a value that is not finite (no episode ended in the rollout, a task without
//! targets) is an empty field, read back as NaN. `wall_s` keeps three decimals and `SPS`
//! one: they are timings, not results.

use super::RlError;
use crate::util::{FileError, write_atomically};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::path::Path;

/// One row of `metrics.csv`: CleanRL's names plus the task's success figures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UpdateMetrics {
    /// Update index (1-based).
    pub update: u64,
    /// Environment steps so far.
    pub global_step: u64,
    /// Episodes finished so far.
    pub episodes: u64,
    /// Seconds of training so far (over resumes).
    #[serde(serialize_with = "fixed3", deserialize_with = "number_or_nan")]
    pub wall_s: f64,
    /// Mean undiscounted return of the episodes that ended in this rollout (NaN: none).
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub episodic_return: f64,
    /// Mean length of those episodes.
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub episodic_length: f64,
    /// Share of those episodes that reached their target.
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub success_rate: f64,
    /// Mean tip-target distance at their end (mm).
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub final_distance_mm: f64,
    /// Learning rate of this update.
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub learning_rate: f64,
    /// Value loss (mean over minibatches).
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub value_loss: f64,
    /// Policy loss (mean over minibatches).
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub policy_loss: f64,
    /// Entropy of the Gaussian.
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub entropy: f64,
    /// KL estimate -mean(log r) of the last minibatch.
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub old_approx_kl: f64,
    /// KL estimate mean((r - 1) - log r) of the last minibatch.
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub approx_kl: f64,
    /// Share of ratios outside the clip range.
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub clipfrac: f64,
    /// 1 - Var(returns - values) / Var(returns) over the rollout.
    #[serde(
        serialize_with = "shortest_or_empty",
        deserialize_with = "number_or_nan"
    )]
    pub explained_variance: f64,
    /// Environment steps per second over this update (collection and update).
    #[serde(
        rename = "SPS",
        serialize_with = "fixed1",
        deserialize_with = "number_or_nan"
    )]
    pub sps: f64,
    /// Episodes that ended in a simulation error in this rollout.
    #[serde(default)]
    pub sim_errors: u64,
}

impl UpdateMetrics {
    /// The column names, in file order.
    pub const COLUMNS: [&'static str; 18] = [
        "update",
        "global_step",
        "episodes",
        "wall_s",
        "episodic_return",
        "episodic_length",
        "success_rate",
        "final_distance_mm",
        "learning_rate",
        "value_loss",
        "policy_loss",
        "entropy",
        "old_approx_kl",
        "approx_kl",
        "clipfrac",
        "explained_variance",
        "SPS",
        "sim_errors",
    ];

    /// This record as one line of `metrics.csv` (no header, no line end), for comparing
    /// runs field by field.
    pub fn csv_row(&self) -> String {
        rows_text(std::slice::from_ref(self)).trim_end().to_string()
    }

    /// The value of a column by its name (counts as numbers), `None` for an unknown name.
    pub fn column(&self, name: &str) -> Option<f64> {
        Some(match name {
            "update" => self.update as f64,
            "global_step" => self.global_step as f64,
            "episodes" => self.episodes as f64,
            "wall_s" => self.wall_s,
            "episodic_return" => self.episodic_return,
            "episodic_length" => self.episodic_length,
            "success_rate" => self.success_rate,
            "final_distance_mm" => self.final_distance_mm,
            "learning_rate" => self.learning_rate,
            "value_loss" => self.value_loss,
            "policy_loss" => self.policy_loss,
            "entropy" => self.entropy,
            "old_approx_kl" => self.old_approx_kl,
            "approx_kl" => self.approx_kl,
            "clipfrac" => self.clipfrac,
            "explained_variance" => self.explained_variance,
            "SPS" => self.sps,
            "sim_errors" => self.sim_errors as f64,
            _ => return None,
        })
    }
}

fn shortest_or_empty<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_str(&format!("{v}"))
    } else {
        s.serialize_str("")
    }
}

fn fixed3<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&format!("{v:.3}"))
}

fn fixed1<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&format!("{v:.1}"))
}

fn number_or_nan<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The whole file as text: the header and one line per row.
pub fn to_csv(rows: &[UpdateMetrics]) -> String {
    UpdateMetrics::COLUMNS.join(",") + "\n" + &rows_text(rows)
}

/// The lines of `rows` without the header.
fn rows_text(rows: &[UpdateMetrics]) -> String {
    let mut writer = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    for row in rows {
        // Writing into memory cannot fail, and every field is a number or empty.
        let _ = writer.serialize(row);
    }
    String::from_utf8_lossy(&writer.into_inner().unwrap_or_default()).into_owned()
}

/// A run's `metrics.csv` open for appending, one row per finished update (the file is
/// flushed after each, so an interrupted run keeps every update it finished).
pub struct MetricsLog {
    path: std::path::PathBuf,
    file: std::fs::File,
}

impl MetricsLog {
    /// Opens `path` for appending; writes the header first when the file does not exist.
    pub fn open(path: &Path) -> Result<Self, FileError> {
        if !path.exists() {
            write_csv(path, &[])?;
        }
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| FileError::new("open", path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
        })
    }

    /// Appends one row and flushes it.
    pub fn append(&mut self, row: &UpdateMetrics) -> Result<(), FileError> {
        use std::io::Write;
        self.file
            .write_all(rows_text(std::slice::from_ref(row)).as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(|e| FileError::new("write", &self.path, e))
    }
}

/// Keeps the rows of updates up to `updates` (a resumed run redoes the later ones).
pub fn truncate_csv(path: &Path, updates: u64) -> Result<(), RlError> {
    let rows = if path.exists() {
        read_csv(path)?
    } else {
        Vec::new()
    };
    let kept: Vec<UpdateMetrics> = rows.into_iter().filter(|r| r.update <= updates).collect();
    Ok(write_csv(path, &kept)?)
}

/// Writes `metrics.csv` atomically.
pub fn write_csv(path: &Path, rows: &[UpdateMetrics]) -> Result<(), FileError> {
    write_atomically(path, to_csv(rows))
}

/// Reads a `metrics.csv`, naming the file and the line of the first row that does not
/// parse. Files written before `sim_errors` existed read with 0 there.
pub fn read_csv(path: &Path) -> Result<Vec<UpdateMetrics>, RlError> {
    let bad = |reason: String| RlError::Metrics {
        path: path.to_path_buf(),
        reason,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| bad(e.to_string()))?;
    reader
        .deserialize()
        .map(|row| row.map_err(|e| bad(e.to_string())))
        .collect()
}

/// The runs of a chain, each started from the one before (`--init-from`), as one run:
/// each later run's update, step, episode and time counters go on from the last row of
/// the run before it.
pub fn join_chain(runs: Vec<Vec<UpdateMetrics>>) -> Vec<UpdateMetrics> {
    let mut joined: Vec<UpdateMetrics> = Vec::new();
    for run in runs {
        let last = joined.last().cloned().unwrap_or_default();
        joined.extend(run.into_iter().map(|row| UpdateMetrics {
            update: last.update + row.update,
            global_step: last.global_step + row.global_step,
            episodes: last.episodes + row.episodes,
            wall_s: last.wall_s + row.wall_s,
            ..row
        }));
    }
    joined
}

/// Training success at the end of a run: the share of episodes that succeeded over the
/// tenth of the updates before the last tenth, and over the last tenth. "Converged" in the
/// issue "Policies retrained" is the second less than 2 points above the first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LateSuccess {
    /// Success (%) over the tenth of the updates before the last tenth.
    pub before_percent: f64,
    /// Success (%) over the last tenth.
    pub last_percent: f64,
    /// The standard error (points) of their difference, each window's episodes taken as
    /// independent trials: √(p₁(1 − p₁)/n₁ + p₂(1 − p₂)/n₂).
    pub standard_error_points: f64,
}

/// [`LateSuccess`] of a run; `None` for a run of fewer than 20 updates or a window where
/// no episode ended.
pub fn late_success(rows: &[UpdateMetrics]) -> Option<LateSuccess> {
    if rows.len() < 20 {
        return None;
    }
    let window = (rows.len() as f64 / 10.0).round() as usize;
    // (success share, episodes) over updates from..to.
    let share = |from: usize, to: usize| {
        let (mut episodes, mut successes) = (0.0, 0.0);
        for k in from..to {
            let before = if k == 0 { 0 } else { rows[k - 1].episodes };
            let ended = rows[k].episodes.saturating_sub(before) as f64;
            if ended > 0.0 && rows[k].success_rate.is_finite() {
                episodes += ended;
                successes += ended * rows[k].success_rate;
            }
        }
        (episodes > 0.0).then(|| (successes / episodes, episodes))
    };
    let n = rows.len();
    let (p1, n1) = share(n - 2 * window, n - window)?;
    let (p2, n2) = share(n - window, n)?;
    Some(LateSuccess {
        before_percent: 100.0 * p1,
        last_percent: 100.0 * p2,
        standard_error_points: 100.0 * (p1 * (1.0 - p1) / n1 + p2 * (1.0 - p2) / n2).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_reads_back_as_written_with_nan_as_an_empty_field() {
        let row = UpdateMetrics {
            update: 3,
            global_step: 6144,
            episodes: 48,
            wall_s: 12.25,
            episodic_return: -56_367.642_385_353_53,
            episodic_length: 128.0,
            success_rate: f64::NAN,
            final_distance_mm: 45.376_323_769_421_9,
            learning_rate: 0.000_299_658_666_666_666_65,
            approx_kl: 1e-14,
            sps: 512.5,
            sim_errors: 1,
            ..UpdateMetrics::default()
        };
        let text = to_csv(std::slice::from_ref(&row));
        let line = text.lines().nth(1).unwrap();
        assert!(line.starts_with("3,6144,48,12.250,-56367.64238535353,128,,45.3763237694219,"));
        assert!(line.ends_with(",512.5,1"), "{line}");
        let dir = std::env::temp_dir().join(format!("endonav-metrics-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("metrics.csv");
        write_csv(&path, std::slice::from_ref(&row)).unwrap();
        let back = read_csv(&path).unwrap();
        assert_eq!(back.len(), 1);
        assert!(back[0].success_rate.is_nan());
        assert_eq!(back[0].episodic_return, row.episodic_return);
        assert_eq!(back[0].approx_kl, 1e-14);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Rows of a run with `episodes` ended in each update, succeeding at `rates`.
    fn run_of(rates: &[f64], episodes: u64) -> Vec<UpdateMetrics> {
        (1..=rates.len() as u64)
            .map(|k| UpdateMetrics {
                update: k,
                global_step: 2048 * k,
                episodes: episodes * k,
                wall_s: k as f64,
                success_rate: rates[k as usize - 1],
                ..UpdateMetrics::default()
            })
            .collect()
    }

    #[test]
    fn a_chain_counts_on_from_the_run_before_it() {
        let joined = join_chain(vec![run_of(&[0.1, 0.2], 10), run_of(&[0.3], 5)]);
        let last = joined.last().unwrap();
        assert_eq!(
            (last.update, last.global_step, last.episodes),
            (3, 6144, 25)
        );
        assert_eq!((last.wall_s, last.success_rate), (3.0, 0.3));
    }

    #[test]
    fn late_success_weighs_each_update_by_the_episodes_that_ended_in_it() {
        // 20 updates, two to a tenth: the 17th and 18th succeed in 50 % of 10 episodes,
        // the 19th in all of 10 and the 20th in none of 30, so 10 of the last 40.
        let mut rows = run_of(&[0.5; 20], 10);
        rows[18].success_rate = 1.0;
        rows[19].episodes = rows[18].episodes + 30;
        rows[19].success_rate = 0.0;
        let late = late_success(&rows).unwrap();
        assert_eq!([late.before_percent, late.last_percent], [50.0, 25.0]);
        let se = (0.25 / 20.0 + 0.1875 / 40.0_f64).sqrt();
        assert!((late.standard_error_points - 100.0 * se).abs() < 1e-9);
        assert_eq!(late_success(&rows[..19]), None);
    }
}
