//! Reports and plots render, say what they should, and are valid SVG / PNG.

use sunlit_eval::annotations::{parse_ground_truth, parse_predictions};
use sunlit_eval::evaluate::{evaluate, EvalReport, EvalSpec, PredictionSet};
use sunlit_eval::plot::{self, PlotKind};
use sunlit_eval::report;

/// 3 conditions × 40 frames, one person per frame; colour degrades with sunlight... in reverse: fails in the
/// dark, IR fails in direct sun; scores spread so the curves have many points.
fn sample() -> EvalReport {
    let conds = [("dark", 3.0), ("diffuse", 9000.0), ("direct", 90000.0)];
    let mut gt = String::new();
    let mut color = String::new();
    let mut ir = String::new();
    let mut s = 7u64;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s % 1000) as f64 / 1000.0
    };
    for (c, (name, lux)) in conds.iter().enumerate() {
        for k in 0..40 {
            let f = c * 40 + k + 1;
            gt.push_str(&format!(
                "{{\"frame\":{f},\"condition\":\"{name}\",\"illuminance_lux\":{lux},\"boxes\":[{{\"box\":[100,50,40,100],\"id\":1}}]}}\n"
            ));
            for (out, good) in [
                (&mut color, [0.2, 0.8, 0.9][c]),
                (&mut ir, [0.95, 0.85, 0.3][c]),
            ] {
                let mut d = Vec::new();
                if rnd() < good {
                    d.push(format!(
                        "{{\"box\":[102,52,40,100],\"window\":[90,30,64,128],\"score\":{}}}",
                        0.3 + rnd()
                    ));
                }
                if rnd() < 0.3 {
                    d.push(format!(
                        "{{\"box\":[300,50,40,100],\"window\":[290,30,64,128],\"score\":{}}}",
                        rnd()
                    ));
                }
                out.push_str(&format!(
                    "{{\"frame\":{f},\"timestamp_ns\":{f},\"detections\":[{}]}}\n",
                    d.join(",")
                ));
            }
        }
    }
    let gt = parse_ground_truth(&gt).unwrap();
    let sets = [
        PredictionSet::new("color", parse_predictions(&color).unwrap()),
        PredictionSet::new("ir", parse_predictions(&ir).unwrap()),
    ];
    evaluate(&gt, &sets, &EvalSpec::default()).unwrap()
}

#[test]
fn table_markdown_and_json() {
    let r = sample();
    let t = report::table(&r);
    let lines: Vec<&str> = t.lines().collect();
    assert_eq!(lines.len(), 5, "{t}"); // header, 3 conditions, overall
    assert!(
        lines[0].starts_with("condition")
            && lines[0].contains("lux")
            && lines[0].contains("F1 color / ir")
    );
    assert!(lines[1].starts_with("dark") && lines[4].starts_with("overall"));
    let md = report::markdown(&r, &["conditions.png"]);
    assert!(
        md.contains("| condition | lux | frames | ratio color / ir | F1 color / ir |"),
        "{md}"
    );
    assert!(md.contains("![conditions.png](conditions.png)"));
    let j: serde_json::Value = serde_json::from_str(&report::json(&r).unwrap()).unwrap();
    assert_eq!(j["conditions"][0]["condition"], "dark");
    assert_eq!(j["conditions"][0]["counts"][0]["frames"], 40);
    assert_eq!(j["sets"][1]["label"], "ir");
    assert!(j["sets"][0]["curves"]["lamr"].as_f64().unwrap() > 0.0);
}

#[test]
fn plots_render_as_svg_and_png() {
    let r = sample();
    let dir = std::env::var_os("SUNLIT_EVAL_PLOT_DIR");
    for kind in PlotKind::ALL {
        let svg = plot::svg(&r, kind).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{}",
            kind.name()
        );
        let png = plot::png(&r, kind).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // 960x600 in the IHDR
        assert_eq!(
            u32::from_be_bytes([png[16], png[17], png[18], png[19]]),
            960
        );
        assert_eq!(
            u32::from_be_bytes([png[20], png[21], png[22], png[23]]),
            600
        );
        match kind {
            PlotKind::Conditions => assert!(svg.contains("dark (3 lx)") && svg.contains("F1")),
            PlotKind::Pr => assert!(svg.contains("AP ")),
            PlotKind::MrFppi => assert!(svg.contains("log-avg MR")),
        }
        if let Some(d) = &dir {
            let d = std::path::Path::new(d);
            std::fs::write(d.join(format!("{}.svg", kind.name())), &svg).unwrap();
            std::fs::write(d.join(format!("{}.png", kind.name())), &png).unwrap();
        }
    }
}
