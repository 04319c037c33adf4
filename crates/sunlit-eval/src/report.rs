//! Reports of an [`EvalReport`]: the paper-shaped text table, Markdown and JSON, all as strings.
//!
//! The table has one row per condition: condition, illuminance (when given), then the properly-labelled ratio and
//! F1 of each prediction set side by side (`ratio color / ir`, `F1 color / ir`), and an `overall` row.

use crate::evaluate::EvalReport;
use crate::frames::Counts;
use crate::EvalError;
use std::fmt::Write;

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "–".into(), |v| format!("{v:.3}"))
}

fn joined(counts: &[Counts], f: impl Fn(&Counts) -> Option<f64>) -> String {
    counts
        .iter()
        .map(|c| opt(f(c)))
        .collect::<Vec<_>>()
        .join(" / ")
}

fn rows(report: &EvalReport) -> (Vec<String>, Vec<Vec<String>>) {
    let labels = report.labels.join(" / ");
    let any_lux = report
        .conditions
        .iter()
        .any(|r| r.illuminance_lux.is_some());
    let mut head = vec!["condition".to_string()];
    if any_lux {
        head.push("lux".into());
    }
    head.extend([
        "frames".to_string(),
        format!("ratio {labels}"),
        format!("F1 {labels}"),
    ]);
    let mut body = Vec::new();
    let overall: Vec<Counts> = report.sets.iter().map(|s| s.overall).collect();
    let all = report
        .conditions
        .iter()
        .map(|r| (r.condition.clone(), r.illuminance_lux, r.counts.clone()));
    let tail = (report.conditions.len() > 1).then(|| ("overall".to_string(), None, overall));
    for (name, lux, counts) in all.chain(tail) {
        let mut row = vec![name];
        if any_lux {
            row.push(lux.map_or_else(|| "–".into(), |l| format!("{l}")));
        }
        row.push(counts.first().map_or(0, |c| c.frames).to_string());
        row.push(joined(&counts, Counts::ratio));
        row.push(joined(&counts, Counts::f1));
        body.push(row);
    }
    (head, body)
}

/// The paper-shaped table as aligned plain text (for stdout).
pub fn table(report: &EvalReport) -> String {
    let (head, body) = rows(report);
    let mut widths: Vec<usize> = head.iter().map(|h| h.chars().count()).collect();
    for r in &body {
        for (w, c) in widths.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let mut out = String::new();
    let line = |cells: &[String], out: &mut String| {
        let s: Vec<String> = cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect();
        let _ = writeln!(out, "{}", s.join("  ").trim_end());
    };
    line(&head, &mut out);
    for r in &body {
        line(r, &mut out);
    }
    out
}

fn md_row(cells: &[String]) -> String {
    format!("| {} |\n", cells.join(" | "))
}

/// A Markdown report: settings, the paper table, per-set totals, curve summaries, tracking metrics, warnings.
/// `plots` are relative file names of images to embed (e.g. `conditions.png`).
pub fn markdown(report: &EvalReport, plots: &[&str]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Evaluation\n");
    let _ = writeln!(
        s,
        "Ground truth: {:?}, {} frames. Matching: IoU ≥ {} on the predicted `{:?}`, greedy by score{}.\n",
        report.gt_format,
        report.num_frames,
        report.spec.matching.iou(),
        report.spec.matching.on(),
        report.spec.min_score().map_or_else(String::new, |t| format!("; frame metrics count scores ≥ {t}"))
    );
    let _ = writeln!(s, "## Frame metrics by condition\n");
    let (head, body) = rows(report);
    s.push_str(&md_row(&head));
    s.push_str(&md_row(&vec!["---".to_string(); head.len()]));
    for r in &body {
        s.push_str(&md_row(r));
    }
    let _ = writeln!(
        s,
        "\nRatio: frames where every visible person was found and nothing false reported.\n"
    );
    let _ = writeln!(s, "## Totals and curves\n");
    s.push_str(&md_row(
        &[
            "set",
            "TP",
            "FP",
            "FN",
            "precision",
            "recall",
            "F1",
            "AP",
            "log-avg MR",
        ]
        .map(String::from),
    ));
    s.push_str(&md_row(&vec!["---".to_string(); 9]));
    for set in &report.sets {
        let c = &set.overall;
        s.push_str(&md_row(&[
            set.label.clone(),
            c.tp.to_string(),
            c.fp.to_string(),
            c.fn_.to_string(),
            opt(c.precision()),
            opt(c.recall()),
            opt(c.f1()),
            opt(set.curves.ap),
            opt(set.curves.lamr),
        ]));
    }
    if report.sets.iter().any(|s| s.tracking.is_some()) {
        let _ = writeln!(s, "\n## Tracking (CLEAR-MOT, IDF1)\n");
        let h = [
            "set",
            "MOTA",
            "MOTP (1−IoU)",
            "IDF1",
            "IDP",
            "IDR",
            "ID sw.",
            "frag.",
            "MT",
            "PT",
            "ML",
            "FP",
            "FN",
        ];
        s.push_str(&md_row(&h.map(String::from)));
        s.push_str(&md_row(&vec!["---".to_string(); h.len()]));
        for set in &report.sets {
            if let Some(m) = &set.tracking {
                let f = |v: f64| opt(v.is_finite().then_some(v));
                s.push_str(&md_row(&[
                    set.label.clone(),
                    f(m.mota),
                    f(m.motp),
                    f(m.idf1),
                    f(m.idp),
                    f(m.idr),
                    m.id_switches.to_string(),
                    m.fragmentations.to_string(),
                    m.mostly_tracked.to_string(),
                    m.partially_tracked.to_string(),
                    m.mostly_lost.to_string(),
                    m.num_false_positives.to_string(),
                    m.num_misses.to_string(),
                ]));
            }
        }
    }
    let warnings =
        report.gt_warnings.len() + report.sets.iter().map(|s| s.warnings.len()).sum::<usize>();
    let _ = writeln!(
        s,
        "\nWarnings (doubtful or skipped input lines): {warnings}"
    );
    for w in &report.gt_warnings {
        let _ = writeln!(s, "- ground truth line {}: {}", w.line, w.message);
    }
    for set in &report.sets {
        for w in &set.warnings {
            let _ = writeln!(s, "- {} line {}: {}", set.label, w.line, w.message);
        }
    }
    if !plots.is_empty() {
        let _ = writeln!(s, "\n## Plots\n");
        for p in plots {
            let _ = writeln!(s, "![{p}]({p})\n");
        }
    }
    s
}

/// The full report as pretty JSON (undefined ratios are `null`).
pub fn json(report: &EvalReport) -> Result<String, EvalError> {
    serde_json::to_string_pretty(report).map_err(|e| EvalError::Render {
        what: "json",
        reason: e.to_string(),
    })
}
