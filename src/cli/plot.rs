//! `endonav plot`: training curves of one or more runs from their `metrics.csv`, an
//! evaluation's plots redrawn from its CSV files, or several evaluations' success versus
//! tolerance compared in one figure (with the table as CSV).

use super::CliError;
use super::charts;
use super::eval::plot_eval;
use crate::rl::metrics::{UpdateMetrics, join_chain, late_success, read_csv};
use crate::util::write_atomically;
use std::path::{Path, PathBuf};

/// Options of `endonav plot`.
#[derive(Clone, Debug, clap::Args)]
pub struct PlotArgs {
    /// metrics.csv of a run, or LABEL=CSV,LABEL=CSV for several runs in one figure; CSV+CSV
    /// joins a chain of runs (each started from the one before) into one curve. Prints each
    /// run's training success over the last tenth of its updates and the tenth before.
    #[arg(long)]
    pub metrics: Option<String>,
    /// PNG to write (with --metrics or --compare).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// An eval --out folder whose PNGs to redraw from its CSVs.
    #[arg(long)]
    pub eval: Option<PathBuf>,
    /// LABEL=DIR,LABEL=DIR: eval --out folders to compare at noise 0 (also writes the
    /// table as CSV beside the PNG).
    #[arg(long)]
    pub compare: Option<String>,
}

/// Parses "LABEL=PATH,LABEL=PATH" (a bare PATH gets no label).
fn labelled_paths(list: &str) -> Vec<(String, PathBuf)> {
    list.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|item| match item.split_once('=') {
            Some((label, path)) => (label.trim().to_string(), path.trim().into()),
            None => (String::new(), item.trim().into()),
        })
        .collect()
}

/// Success versus tolerance of several evaluations (their noise-0 rows) in one figure,
/// with the table beside it as CSV (`out` with the extension .csv).
pub fn compare_evals(evals: &[(String, PathBuf)], out: &Path) -> Result<String, CliError> {
    let mut curves = Vec::new();
    for (label, dir) in evals {
        let path = dir.join("success_vs_tolerance.csv");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
        let points: Vec<(f64, f64)> = text
            .lines()
            .skip(1)
            .filter_map(|line| {
                let f: Vec<&str> = line.split(',').collect();
                (f.len() == 3 && f[0].parse::<f64>().ok() == Some(0.0))
                    .then(|| Some((f[1].parse().ok()?, f[2].parse().ok()?)))
                    .flatten()
            })
            .collect();
        if points.is_empty() {
            return Err(CliError::input(format!(
                "{}: no noise-0 rows",
                path.display()
            )));
        }
        let name = if label.is_empty() {
            dir.display().to_string()
        } else {
            label.clone()
        };
        curves.push((name, points));
    }
    charts::lines(
        &curves,
        "tolerance (mm)",
        "success rate",
        Some((0.0, 1.02)),
        true,
        out,
    )?;
    let mut table = format!(
        "tolerance_mm,{}\n",
        curves
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(",")
    );
    for (i, (tol, _)) in curves[0].1.iter().enumerate() {
        let row: Vec<String> = curves
            .iter()
            .map(|(_, c)| c.get(i).map_or(String::new(), |p| format!("{}", p.1)))
            .collect();
        table += &format!("{tol},{}\n", row.join(","));
    }
    write_atomically(&out.with_extension("csv"), &table)?;
    Ok(table)
}

/// Training curves of the runs in "CSV" or "LABEL=CSV,LABEL=CSV", in one figure; a run
/// given as CSV+CSV is a chain, drawn as one curve. Returns, for each run, its training
/// success over the last tenth of its updates and the tenth before.
fn training_curves(metrics: &str, out: &Path) -> Result<String, CliError> {
    let runs = labelled_paths(metrics)
        .into_iter()
        .map(|(label, path)| Ok((label, read_chain(&path)?)))
        .collect::<Result<Vec<_>, CliError>>()?;
    let refs: Vec<(&str, &[_])> = runs
        .iter()
        .map(|(label, rows)| (label.as_str(), rows.as_slice()))
        .collect();
    charts::training_curves(&refs, out)?;
    Ok(runs
        .iter()
        .map(|(label, rows)| late_success_line(label, rows))
        .collect())
}

/// A run's metrics; a path that is no file but CSV+CSV+... is a chain of runs, joined.
fn read_chain(path: &Path) -> Result<Vec<UpdateMetrics>, CliError> {
    if path.is_file() {
        return Ok(read_csv(path)?);
    }
    let runs = path
        .to_string_lossy()
        .split('+')
        .map(|part| read_csv(Path::new(part)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(join_chain(runs))
}

/// "LABEL: training success A % over the tenth of the updates before the last, B % over
/// the last (+C ± SE points)", the issue's convergence measure.
fn late_success_line(label: &str, rows: &[UpdateMetrics]) -> String {
    let name = if label.is_empty() { "run" } else { label };
    match late_success(rows) {
        Some(late) => format!(
            "{name}: {} updates, training success {:.1} % over the tenth before the last, \
             {:.1} % over the last ({:+.1} ± {:.1} points)\n",
            rows.len(),
            late.before_percent,
            late.last_percent,
            late.last_percent - late.before_percent,
            late.standard_error_points
        ),
        None => format!(
            "{name}: {} updates, too few to judge convergence\n",
            rows.len()
        ),
    }
}

/// Runs `endonav plot`.
pub fn run(args: &PlotArgs) -> Result<String, CliError> {
    let PlotArgs {
        metrics,
        out,
        eval,
        compare,
    } = args;
    match (metrics, out, eval, compare) {
        (Some(m), Some(o), None, None) => {
            let convergence = training_curves(m, o)?;
            Ok(format!("wrote {}\n{}", o.display(), convergence.trim_end()))
        }
        (None, None, Some(dir), None) => {
            plot_eval(dir)?;
            Ok(format!("redrew the plots in {}", dir.display()))
        }
        (None, Some(o), None, Some(c)) => {
            let table = compare_evals(&labelled_paths(c), o)?;
            Ok(format!(
                "wrote {} and its table:\n{}",
                o.display(),
                table.trim_end()
            ))
        }
        _ => Err(CliError::input(
            "give --metrics CSV[,CSV...] --out PNG, --eval DIR, or --compare LABEL=DIR,... --out PNG",
        )),
    }
}
