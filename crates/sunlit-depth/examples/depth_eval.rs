//! Precision and recall of the depth people detector on generated ToF scenes (and, with `--pcl`, of PCL's
//! ground-based people detector on the same frames), by range band and visibility.
//!
//! ```text
//! cargo run --release -p sunlit-depth --example depth_eval -- --set 2 --frames 350
//!     [--estimate-ground] [--pcl target/pcl-peer/pcl_people] [--dump DIR] [--verbose]
//! ```
//! Set 1 is the development set (tuning), set 2 the held-out set (RESULTS.md).

#[path = "../tests/common/eval.rs"]
mod eval;
#[path = "../tests/common/peer.rs"]
mod peer;
#[path = "../tests/common/real.rs"]
mod real;

use eval::*;
use std::path::PathBuf;
use sunlit_depth::{DepthDetector, DepthDetectorSpec};

struct Args {
    set: u64,
    frames: usize,
    estimate: bool,
    pcl: Option<PathBuf>,
    dump: Option<PathBuf>,
    verbose: bool,
    real: bool,
    confirm: bool,
    min_confidence: Option<f64>,
}

fn args() -> Args {
    let mut a = Args {
        set: 1,
        frames: 140,
        estimate: false,
        pcl: None,
        dump: None,
        verbose: false,
        real: false,
        confirm: false,
        min_confidence: None,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < v.len() {
        let val = |i: usize| {
            v.get(i + 1)
                .cloned()
                .unwrap_or_else(|| panic!("{} needs a value", v[i]))
        };
        match v[i].as_str() {
            "--set" => {
                a.set = val(i).parse().expect("--set N");
                i += 1;
            }
            "--frames" => {
                a.frames = val(i).parse().expect("--frames N");
                i += 1;
            }
            "--estimate-ground" => a.estimate = true,
            "--pcl" => {
                a.pcl = Some(val(i).into());
                i += 1;
            }
            "--dump" => {
                a.dump = Some(val(i).into());
                i += 1;
            }
            "--verbose" => a.verbose = true,
            "--real" => a.real = true,
            "--confirm" => a.confirm = true,
            "--min-confidence" => {
                a.min_confidence = Some(val(i).parse().expect("--min-confidence X"));
                i += 1;
            }
            other => panic!("unknown argument {other}"),
        }
        i += 1;
    }
    a
}

fn pct(x: f64) -> String {
    if x.is_nan() {
        "–".into()
    } else {
        format!("{:.1} %", 100.0 * x)
    }
}

fn print_table(name: &str, t: &Tally) {
    println!("\n{name}: {} frames, recall {}, precision {}, false people / frame {:.3} (person-free frames: {:.3} over {})",
        t.frames, pct(t.recall()), pct(t.precision()), t.fp as f64 / t.frames.max(1) as f64,
        t.empty_fp as f64 / t.empty_frames.max(1) as f64, t.empty_frames);
    println!("| {name} | people | recall | detections | precision |");
    println!("|---|---|---|---|---|");
    for (b, (_, _, label)) in BANDS.iter().enumerate() {
        println!(
            "| {label} | {} | {} | {} | {} |",
            t.gt_band[b],
            pct(ratio(t.tp_band[b], t.gt_band[b])),
            t.det_band[b],
            pct(ratio(t.dtp_band[b], t.det_band[b]))
        );
    }
    for (v, vis) in VIS.iter().enumerate() {
        println!(
            "| {} | {} | {} | {} | {} |",
            vis.name(),
            t.gt_vis[v],
            pct(ratio(t.tp_vis[v], t.gt_vis[v])),
            t.det_vis[v],
            pct(ratio(t.dtp_vis[v], t.det_vis[v]))
        );
    }
    println!(
        "| touching someone or something | {} | {} | | |",
        t.touching.1,
        pct(ratio(t.touching.0, t.touching.1))
    );
    println!(
        "| children | {} | {} | | |",
        t.children.1,
        pct(ratio(t.children.0, t.children.1))
    );
    for (sit, tp, gt, fp) in &t.by_situation {
        println!(
            "| situation {} | {gt} | {} | false {fp} | |",
            sit.name(),
            pct(ratio(*tp, *gt))
        );
    }
}

/// The real person-free frames: our false people, and PCL's on the same frames and the plane we found.
fn real_frames(a: &Args) {
    let frames = real::frames().expect("../shared/data/rgbd-no-people");
    let mut ours = 0;
    let mut pcl_files = Vec::new();
    let dir = std::env::temp_dir().join(format!("sunlit-depth-real-{}", std::process::id()));
    for f in &frames {
        let det = DepthDetector::new(DepthDetectorSpec::default(), &f.camera).unwrap();
        let t0 = std::time::Instant::now();
        let out = det.detect(&f.depth, None).unwrap();
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let all = DepthDetector::new(
            DepthDetectorSpec::new(sunlit_depth::DepthDetectorOptions {
                min_confidence: 0.0,
                ..Default::default()
            })
            .unwrap(),
            &f.camera,
        )
        .unwrap()
        .detect(&f.depth, out.ground.as_ref())
        .unwrap();
        println!("{}: {:?}, {:.1} ms (ground estimated), plane {:?}, {} candidates ({} below the threshold)",
            f.name, out.status, ms, out.ground.map(|g| (g.camera_height_m(), g.tilt_rad().to_degrees())),
            out.candidates.len(), all.candidates.len() - out.candidates.len());
        for c in &all.candidates {
            println!(
                "    g=({:.2},{:.2}) conf {:.3} top {:.2} bot {:.2} w {:.2} th {:.2} n {}",
                c.ground_m[0],
                c.ground_m[1],
                c.confidence,
                c.top_m,
                c.bottom_m,
                c.width_m,
                c.thickness_m,
                c.points
            );
        }
        ours += out.candidates.len();
        if let Some(d) = &a.dump {
            std::fs::create_dir_all(d).unwrap();
            peer::write_depth_png(
                &d.join(format!("{}.png", f.name)),
                &f.depth,
                &all.candidates,
                &[],
            );
        }
        if a.pcl.is_some() {
            std::fs::create_dir_all(&dir).unwrap();
            let p = dir.join(format!("{}.slrgbd", f.name));
            std::fs::write(
                &p,
                peer::encode_frame(&f.depth, &f.color, &f.camera, out.ground.as_ref().unwrap()),
            )
            .unwrap();
            pcl_files.push(p);
        }
    }
    println!(
        "sunlit-depth: {ours} false people on {} frames ({:.3} per frame)",
        frames.len(),
        ours as f64 / frames.len() as f64
    );
    if let Some(p) = &a.pcl {
        let res = peer::run_pcl(p, &pcl_files);
        let n15: usize = res
            .iter()
            .map(|r| r.1.iter().filter(|d| d.score > -1.5).count())
            .sum();
        let nall: usize = res.iter().map(|r| r.1.len()).sum();
        println!("PCL: {n15} false people (confidence > -1.5) on {} frames ({:.3} per frame); {nall} clusters in all", frames.len(), n15 as f64 / frames.len() as f64);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Average precision (all-point interpolated) of scored detections (score, true person?) against `people`.
fn average_precision(mut v: Vec<(f64, bool)>, people: usize) -> f64 {
    v.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut tp, mut ap, mut last_r) = (0usize, 0.0, 0.0);
    let mut prec: Vec<(f64, f64)> = Vec::new();
    for (k, (_, t)) in v.iter().enumerate() {
        tp += *t as usize;
        prec.push((tp as f64 / people.max(1) as f64, tp as f64 / (k + 1) as f64));
    }
    // Interpolated: the best precision at any recall at least this.
    let mut best = 0.0f64;
    for i in (0..prec.len()).rev() {
        best = best.max(prec[i].1);
        prec[i].1 = best;
    }
    for (r, p) in prec {
        ap += (r - last_r) * p;
        last_r = r;
    }
    ap
}

/// Depth alone against depth confirmed by HOG (OpenCV's default people model, scored only around each candidate
/// at its scale) in the frame's colour image, ranked by the combined confidence.
fn confirmation(a: &Args) {
    use sunlit_depth::{confirm, ConfirmSpec, ImageScores};
    use sunlit_hog::{AroundSpec, Detector, DetectorSpec, Model};
    let cam = kinect2();
    let low = DepthDetector::new(
        DepthDetectorSpec::new(sunlit_depth::DepthDetectorOptions {
            min_confidence: 0.02,
            ..Default::default()
        })
        .unwrap(),
        &cam,
    )
    .unwrap();
    let hog = Detector::new(
        Model::builtin("opencv-default").unwrap(),
        DetectorSpec::default(),
    )
    .unwrap();
    let weights = sunlit_people::ModalityWeights {
        color: 1.0,
        ir: 1.0,
    };
    let (mut depth_only, mut fused, mut people, mut confirmed, mut confirmed_tp) =
        (Vec::new(), Vec::new(), 0, 0, 0);
    let mut hog_ms = Vec::new();
    for i in 0..a.frames {
        let r = render(&cam, a.set, i);
        let out = low.detect(&r.frame.depth, Some(&r.plane)).unwrap();
        let dets: Vec<Det> = out.candidates.iter().map(Det::from_candidate).collect();
        let s = score_frame(&r.frame.people, &dets, &r.plane, f64::NEG_INFINITY, 0.5);
        people += s.people.iter().filter(|p| p.1).count();
        for (c, (_, m, ign)) in out.candidates.iter().zip(&s.dets) {
            if *ign {
                continue;
            }
            let t0 = std::time::Instant::now();
            let color = c
                .project_body(&cam, &sunlit_camera::RigidTransform::identity())
                .and_then(|b| {
                    hog.score_around_rgb(&r.frame.color, &b, &AroundSpec::default())
                        .ok()
                })
                .and_then(|s| s.best.map(|b| b.score));
            hog_ms.push(t0.elapsed().as_secs_f64() * 1e3);
            let f = confirm(
                c.confidence,
                &ImageScores { color, ir: None },
                weights,
                &ConfirmSpec::default(),
            );
            depth_only.push((c.confidence, m.is_some()));
            fused.push((f.confidence, m.is_some()));
            if f.by_color {
                confirmed += 1;
                confirmed_tp += m.is_some() as usize;
            }
        }
    }
    hog_ms.sort_by(f64::total_cmp);
    println!("confirmation on set {} ({} frames, {people} people to find): HOG around a candidate median {:.2} ms",
        a.set, a.frames, hog_ms.get(hog_ms.len() / 2).copied().unwrap_or(f64::NAN));
    println!("| ranking | average precision |\n|---|---|");
    println!(
        "| depth alone | {:.3} |",
        average_precision(depth_only, people)
    );
    println!(
        "| depth + colour HOG confirmation | {:.3} |",
        average_precision(fused, people)
    );
    println!(
        "candidates HOG confirmed (score >= 0): {confirmed}, of them true people: {confirmed_tp}"
    );
}

fn main() {
    let a = args();
    if a.real {
        return real_frames(&a);
    }
    if a.confirm {
        return confirmation(&a);
    }
    let cam = kinect2();
    let mut opts = sunlit_depth::DepthDetectorOptions::default();
    if let Some(c) = a.min_confidence {
        opts.min_confidence = c;
    }
    let det = DepthDetector::new(DepthDetectorSpec::new(opts).unwrap(), &cam).unwrap();
    let mut ours = Tally::default();
    let mut pcl = Tally::default();
    let mut pcl_geom = Tally::default();
    let mut times = Vec::new();
    let dir = std::env::temp_dir().join(format!("sunlit-depth-eval-{}", std::process::id()));
    let mut files = Vec::new();
    let mut kept = Vec::new();
    for i in 0..a.frames {
        let r = render(&cam, a.set, i);
        let t0 = std::time::Instant::now();
        let out = det
            .detect(&r.frame.depth, (!a.estimate).then_some(&r.plane))
            .unwrap();
        times.push(t0.elapsed().as_secs_f64() * 1e3);
        let dets: Vec<Det> = out.candidates.iter().map(Det::from_candidate).collect();
        let s = score_frame(&r.frame.people, &dets, &r.plane, 0.0, 0.5);
        ours.add(&s, &r.plane, Some(r.generated.situation));
        if a.verbose {
            let missed: Vec<String> = s
                .people
                .iter()
                .filter(|p| p.1 && p.2.is_none())
                .map(|p| {
                    format!(
                        "{:.2}m {} h{:.2}{}",
                        p.0.distance_m,
                        p.0.visibility.name(),
                        p.0.placement.height_m,
                        if p.0.placement.touching {
                            " touching"
                        } else {
                            ""
                        }
                    )
                })
                .collect();
            let fps: Vec<String> = s
                .dets
                .iter()
                .filter(|d| d.1.is_none())
                .map(|d| {
                    let g = r.plane.to_ground(d.0.camera_m);
                    format!("({:.2},{:.2}) c{:.2}", g[0], g[1], d.0.score)
                })
                .collect();
            if !missed.is_empty() || !fps.is_empty() {
                println!(
                    "frame {i} {} {:?}: missed [{}] false [{}]",
                    r.generated.situation.name(),
                    out.status,
                    missed.join("; "),
                    fps.join("; ")
                );
                if a.verbose {
                    let all = DepthDetector::new(
                        DepthDetectorSpec::new(sunlit_depth::DepthDetectorOptions {
                            min_confidence: 0.0,
                            ..Default::default()
                        })
                        .unwrap(),
                        &cam,
                    )
                    .unwrap()
                    .detect(&r.frame.depth, (!a.estimate).then_some(&r.plane))
                    .unwrap();
                    for p in s.people.iter().filter(|p| p.1 && p.2.is_none()) {
                        let tg = r.plane.to_ground(p.0.torso_camera_m);
                        println!("  missed at ({:.2},{:.2}):", tg[0], tg[1]);
                        for c in all.candidates.iter().filter(|c| {
                            ((c.ground_m[0] - tg[0]).powi(2) + (c.ground_m[1] - tg[1]).powi(2))
                                .sqrt()
                                < 0.8
                        }) {
                            println!("    near g=({:.2},{:.2}) conf {:.3} top {:.2} bot {:.2} w {:.2} th {:.2} n {} ho {} lo {} {:?}\n      {:?}",
                                c.ground_m[0], c.ground_m[1], c.confidence, c.top_m, c.bottom_m, c.width_m, c.thickness_m,
                                c.points, c.head_out, c.legs_out, c.scores, c.measures);
                        }
                    }
                }
                for (d, m, _) in &s.dets {
                    if m.is_some() {
                        continue;
                    }
                    if let Some(c) = out.candidates.iter().find(|c| c.camera_m == d.camera_m) {
                        println!("  FALSE g=({:.2},{:.2}) conf {:.3} top {:.2} bot {:.2} w {:.2} th {:.2} n {} ho {} lo {} {:?}\n      {:?}",
                            c.ground_m[0], c.ground_m[1], c.confidence, c.top_m, c.bottom_m, c.width_m, c.thickness_m,
                            c.points, c.head_out, c.legs_out, c.scores, c.measures);
                    }
                }
                if a.verbose && std::env::var("ALL").is_ok() {
                    for c in &out.candidates {
                        println!("    cand g=({:.2},{:.2}) conf {:.3} top {:.2} bot {:.2} w {:.2} th {:.2} n {} ho {} lo {} {:?}\n      {:?}",
                            c.ground_m[0], c.ground_m[1], c.confidence, c.top_m, c.bottom_m, c.width_m, c.thickness_m,
                            c.points, c.head_out, c.legs_out, c.scores, c.measures);
                    }
                }
            }
        }
        if let Ok(csv) = std::env::var("CSV") {
            use std::io::Write;
            let all = DepthDetector::new(
                DepthDetectorSpec::new(sunlit_depth::DepthDetectorOptions {
                    min_confidence: 0.0,
                    ..Default::default()
                })
                .unwrap(),
                &cam,
            )
            .unwrap()
            .detect(&r.frame.depth, (!a.estimate).then_some(&r.plane))
            .unwrap();
            let dets: Vec<Det> = all.candidates.iter().map(Det::from_candidate).collect();
            let sa = score_frame(&r.frame.people, &dets, &r.plane, f64::NEG_INFINITY, 0.5);
            let mut f = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&csv)
                .unwrap();
            for (c, (_, m, ign)) in all.candidates.iter().zip(&sa.dets) {
                let label = if *ign {
                    "ign"
                } else if m.is_some() {
                    "tp"
                } else {
                    "fp"
                };
                let me = c.measures;
                let sc = c.scores;
                writeln!(f, "{i},{},{label},{:.3},{:.2},{:.2},{:.2},{:.2},{:.2},{},{},{},{:.3},{:.3},{:.3},{:.4},{:.4},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3}",
                    r.generated.situation.name(), c.confidence, c.range_m, c.top_m, c.bottom_m, c.width_m, c.thickness_m, c.points,
                    c.head_out as u8, c.legs_out as u8, me.head_width_m.unwrap_or(-1.0), me.shoulder_width_m.unwrap_or(-1.0),
                    me.head_drop_m.unwrap_or(-1.0), me.relief_m, me.noise_m, me.attached_share, me.continued_share,
                    sc.height, sc.width, sc.head_shoulders, sc.relief, sc.grounded, sc.support).unwrap();
            }
        }
        if let Some(d) = &a.dump {
            std::fs::create_dir_all(d).unwrap();
            let marks: Vec<[f64; 2]> = r
                .frame
                .people
                .iter()
                .filter_map(|p| cam.project(p.torso_camera_m))
                .collect();
            peer::write_depth_png(
                &d.join(format!("{i:04}.png")),
                &r.frame.depth,
                &out.candidates,
                &marks,
            );
        }
        if a.pcl.is_some() {
            std::fs::create_dir_all(&dir).unwrap();
            let f = dir.join(format!("{i:04}.slrgbd"));
            std::fs::write(
                &f,
                peer::encode_frame(&r.frame.depth, &r.frame.color, &cam, &r.plane),
            )
            .unwrap();
            files.push(f);
            kept.push(r);
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "sunlit-depth: median {:.2} ms / frame (p90 {:.2}) over {} frames, ground {}",
        times[times.len() / 2],
        times[times.len() * 9 / 10],
        times.len(),
        if a.estimate { "estimated" } else { "given" }
    );
    print_table("sunlit-depth", &ours);
    if let Some(p) = &a.pcl {
        let results = peer::run_pcl(p, &files);
        let mut ptimes = Vec::new();
        for (r, (ms, dets)) in kept.iter().zip(&results) {
            ptimes.push(*ms);
            let s = score_frame(&r.frame.people, dets, &r.plane, -1.5, 0.5);
            pcl.add(&s, &r.plane, Some(r.generated.situation));
            let s = score_frame(&r.frame.people, dets, &r.plane, f64::NEG_INFINITY, 0.5);
            pcl_geom.add(&s, &r.plane, Some(r.generated.situation));
        }
        ptimes.sort_by(f64::total_cmp);
        println!("\nPCL: median {:.2} ms / frame", ptimes[ptimes.len() / 2]);
        print_table("PCL (HOG confidence > -1.5)", &pcl);
        print_table("PCL clusters (no HOG threshold)", &pcl_geom);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
