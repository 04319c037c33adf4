//! Plots of an [`EvalReport`], rendered to SVG strings and PNG bytes (the caller writes the files).
//!
//! - `conditions`: per-condition bars of the properly-labelled ratio and F1 for each prediction set, values
//!   printed on the bars (the paper's figures);
//! - `pr`: precision–recall curves with AP in the legend;
//! - `mr_fppi`: miss rate against FPPI on log–log axes with the log-average miss rate in the legend.
//!
//! Text uses the bundled DejaVu Sans (`assets/`, Bitstream Vera licence) so output does not depend on system fonts.

use crate::evaluate::EvalReport;
use crate::EvalError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::OnceLock;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn ensure_font() -> Result<(), EvalError> {
    static OK: OnceLock<bool> = OnceLock::new();
    let ok = *OK.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
            && plotters::style::register_font("sans-serif", FontStyle::Bold, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(EvalError::Render {
            what: "font",
            reason: "bundled DejaVu Sans did not load".into(),
        })
    }
}

/// Which plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotKind {
    /// Bar chart of the frame metrics per condition and prediction set.
    Conditions,
    /// Precision–recall curves.
    Pr,
    /// Miss rate against false positives per image (log–log, Caltech style).
    MrFppi,
}

impl PlotKind {
    /// Every plot, in the order the CLI writes them.
    pub const ALL: [PlotKind; 3] = [PlotKind::Conditions, PlotKind::Pr, PlotKind::MrFppi];
    /// File stem for the plot (`conditions`, `pr`, `mr_fppi`).
    pub fn name(&self) -> &'static str {
        match self {
            PlotKind::Conditions => "conditions",
            PlotKind::Pr => "pr",
            PlotKind::MrFppi => "mr_fppi",
        }
    }
}

const SIZE: (u32, u32) = (960, 600);

fn series_color(k: usize) -> RGBColor {
    const C: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
    ];
    C[k % C.len()]
}

fn render_err<E: std::fmt::Debug>(e: E) -> EvalError {
    EvalError::Render {
        what: "plot",
        reason: format!("{e:?}"),
    }
}

/// The plot as an SVG document.
pub fn svg(report: &EvalReport, kind: PlotKind) -> Result<String, EvalError> {
    ensure_font()?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, SIZE).into_drawing_area();
        draw(root, report, kind)?;
    }
    Ok(s)
}

/// The plot as PNG bytes.
pub fn png(report: &EvalReport, kind: PlotKind) -> Result<Vec<u8>, EvalError> {
    ensure_font()?;
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(root, report, kind)?;
    }
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(&rgb, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| EvalError::Render {
            what: "png",
            reason: e.to_string(),
        })?;
    Ok(out)
}

use image::ImageEncoder;

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    report: &EvalReport,
    kind: PlotKind,
) -> Result<(), EvalError> {
    root.fill(&WHITE).map_err(render_err)?;
    match kind {
        PlotKind::Conditions => {
            let (left, right) = root.split_horizontally(SIZE.0 / 2);
            bars(&left, report, "Properly labelled frames", |c| c.ratio())?;
            bars(&right, report, "F1", |c| c.f1())?;
        }
        PlotKind::Pr => pr(&root, report)?,
        PlotKind::MrFppi => mr_fppi(&root, report)?,
    }
    root.present().map_err(render_err)
}

fn bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    report: &EvalReport,
    title: &str,
    value: impl Fn(&crate::frames::Counts) -> Option<f64>,
) -> Result<(), EvalError> {
    let nc = report.conditions.len().max(1);
    let ns = report.labels.len().max(1);
    let names: Vec<String> = report
        .conditions
        .iter()
        .map(|r| match r.illuminance_lux {
            Some(l) => format!("{} ({} lx)", r.condition, fmt_lux(l)),
            None => r.condition.clone(),
        })
        .collect();
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..nc as f64, 0.0..1.1f64)
        .map_err(render_err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(nc * 2 + 1)
        .x_label_formatter(&|x| {
            let k = (x - 0.5).round();
            if (x - 0.5 - k).abs() < 1e-6 && k >= 0.0 {
                names.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_labels(6)
        .y_label_formatter(&|y| format!("{y:.1}"))
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(render_err)?;
    let width = 0.8 / ns as f64;
    for (s, label) in report.labels.iter().enumerate() {
        let color = series_color(s);
        let mut rects = Vec::new();
        let mut texts = Vec::new();
        for (c, row) in report.conditions.iter().enumerate() {
            let x0 = c as f64 + 0.1 + s as f64 * width;
            match row.counts.get(s).and_then(&value) {
                Some(v) => {
                    rects.push(Rectangle::new(
                        [(x0, 0.0), (x0 + width * 0.92, v)],
                        color.filled(),
                    ));
                    texts.push(Text::new(
                        format!("{v:.2}"),
                        (x0 + width * 0.1, v + 0.06),
                        ("sans-serif", 14),
                    ));
                }
                None => texts.push(Text::new(
                    "n/a".to_string(),
                    (x0 + width * 0.1, 0.06),
                    ("sans-serif", 14),
                )),
            }
        }
        chart
            .draw_series(rects)
            .map_err(render_err)?
            .label(label.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], color.filled()));
        chart.draw_series(texts).map_err(render_err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(render_err)?;
    Ok(())
}

fn fmt_lux(l: f64) -> String {
    if l >= 100.0 {
        format!("{l:.0}")
    } else {
        format!("{l:.3}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    }
}

fn pr<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    report: &EvalReport,
) -> Result<(), EvalError> {
    let mut chart = ChartBuilder::on(area)
        .caption("Precision–recall", ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..1.0f64, 0.0..1.02f64)
        .map_err(render_err)?;
    chart
        .configure_mesh()
        .x_desc("recall")
        .y_desc("precision")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(render_err)?;
    for (s, set) in report.sets.iter().enumerate() {
        let color = series_color(s);
        let pts: Vec<(f64, f64)> = set
            .curves
            .mr_fppi
            .iter()
            .skip(1)
            .map(|p| (p.recall, p.precision))
            .collect();
        let name = match set.curves.ap {
            Some(ap) => format!("{} (AP {:.3})", set.label, ap),
            None => format!("{} (no ground truth)", set.label),
        };
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(3)))
            .map_err(render_err)?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(render_err)?;
    Ok(())
}

fn mr_fppi<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    report: &EvalReport,
) -> Result<(), EvalError> {
    let mut chart = ChartBuilder::on(area)
        .caption("Miss rate vs false positives per image", ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((1e-3f64..1e1).log_scale(), (0.01f64..1.0).log_scale())
        .map_err(render_err)?;
    chart
        .configure_mesh()
        .x_desc("false positives per image")
        .y_desc("miss rate")
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .y_label_formatter(&|y| format!("{y:.2}"))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(render_err)?;
    for (s, set) in report.sets.iter().enumerate() {
        let color = series_color(s);
        // log axes: draw the staircase from FPPI 1e-3, clamp miss rates into the visible range
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for p in &set.curves.mr_fppi {
            let x = p.fppi.max(1e-3);
            let y = p.miss_rate.clamp(0.01, 1.0);
            if let Some(&(_, py)) = pts.last() {
                pts.push((x, py));
            }
            pts.push((x, y));
        }
        if let Some(&(_, y)) = pts.last() {
            pts.push((1e1, y));
        }
        let name = match set.curves.lamr {
            Some(l) => format!("{} (log-avg MR {:.1} %)", set.label, l * 100.0),
            None => format!("{} (no ground truth)", set.label),
        };
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(3)))
            .map_err(render_err)?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(render_err)?;
    Ok(())
}
