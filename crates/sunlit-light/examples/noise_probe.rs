// Temporary probe (not committed): noise estimates at several scales on PNGs.
use sunlit_core::{Image, Rgb8};
fn floor(l: &[f32], w: usize, h: usize, q: f64) -> f64 {
    const T: usize = 8;
    if w < T || h < T {
        return 0.0;
    }
    let spacing = ((((w * h) as f64 / 512.0).sqrt().ceil()) as usize).max(T);
    let mut est = Vec::new();
    for ty in (0..=h - T).step_by(spacing) {
        'tile: for tx in (0..=w - T).step_by(spacing) {
            let mut sum = 0f64;
            for y in 0..T {
                for x in 0..T {
                    let v = l[(ty + y) * w + tx + x];
                    if v >= 250.0 || v <= 5.0 {
                        continue 'tile;
                    }
                }
            }
            for y in 1..T - 1 {
                for x in 1..T - 1 {
                    let a =
                        |dx: usize, dy: usize| l[(ty + y + dy - 1) * w + tx + x + dx - 1] as f64;
                    let v = a(0, 0) - 2.0 * a(1, 0) + a(2, 0) - 2.0 * a(0, 1) + 4.0 * a(1, 1)
                        - 2.0 * a(2, 1)
                        + a(0, 2)
                        - 2.0 * a(1, 2)
                        + a(2, 2);
                    sum += v.abs();
                }
            }
            est.push(sum / 36.0);
        }
    }
    if est.is_empty() {
        return 0.0;
    }
    est.sort_by(f64::total_cmp);
    let k = ((est.len() - 1) as f64 * q) as usize;
    (std::f64::consts::PI / 2.0).sqrt() / 6.0 * est[k] / 0.75
}
fn bin(l: &[f32], w: usize, h: usize) -> (Vec<f32>, usize, usize) {
    let (bw, bh) = (w / 2, h / 2);
    let mut o = vec![0f32; bw * bh];
    for y in 0..bh {
        for x in 0..bw {
            o[y * bw + x] = 0.25
                * (l[2 * y * w + 2 * x]
                    + l[2 * y * w + 2 * x + 1]
                    + l[(2 * y + 1) * w + 2 * x]
                    + l[(2 * y + 1) * w + 2 * x + 1]);
        }
    }
    (o, bw, bh)
}
fn main() {
    for p in std::env::args().skip(1) {
        let i = image::open(&p).unwrap().to_rgb8();
        let (w, h) = (i.width() as usize, i.height() as usize);
        let img = Image::<Rgb8>::from_vec(w, h, i.into_raw()).unwrap();
        let l: Vec<f32> = img
            .as_slice()
            .chunks_exact(3)
            .map(|p| 0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32)
            .collect();
        let (l2, w2, h2) = bin(&l, w, h);
        let (l4, w4, h4) = bin(&l2, w2, h2);
        let s = sunlit_light::LightingStats::measure(&img).unwrap();
        let mut ch = [0f64; 6];
        for c in 0..3 {
            let lc: Vec<f32> = img
                .as_slice()
                .chunks_exact(3)
                .map(|p| p[c] as f32)
                .collect();
            let (l2c, w2c, h2c) = bin(&lc, w, h);
            ch[c] = floor(&lc, w, h, 0.1);
            ch[3 + c] = 2.0 * floor(&l2c, w2c, h2c, 0.1);
        }
        println!(
            "CH {:.2} {:.2}",
            ch[0].max(ch[1]).max(ch[2]),
            ch[3].max(ch[4]).max(ch[5])
        );
        let cb: Vec<f32> = img
            .as_slice()
            .chunks_exact(3)
            .map(|p| {
                128.0
                    + (p[2] as f32
                        - (0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32))
                        * 0.564
            })
            .collect();
        let cr: Vec<f32> = img
            .as_slice()
            .chunks_exact(3)
            .map(|p| {
                128.0
                    + (p[0] as f32
                        - (0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32))
                        * 0.713
            })
            .collect();
        let (cb2, w2c, h2c) = bin(&cb, w, h);
        let (cr2, _, _) = bin(&cr, w, h);
        let (cb4, w4c, h4c) = bin(&cb2, w2c, h2c);
        let (cr4, _, _) = bin(&cr2, w2c, h2c);
        println!(
            "CHROMA s1 {:.2} s2 {:.2} s4 {:.2} s2med {:.2}",
            floor(&cb, w, h, 0.1).max(floor(&cr, w, h, 0.1)),
            2.0 * floor(&cb2, w2c, h2c, 0.1).max(floor(&cr2, w2c, h2c, 0.1)),
            4.0 * floor(&cb4, w4c, h4c, 0.1).max(floor(&cr4, w4c, h4c, 0.1)),
            2.0 * floor(&cb2, w2c, h2c, 0.5).max(floor(&cr2, w2c, h2c, 0.5))
        );
        println!("{p}: floor {:.2} | s1 p10 {:.2} p50 {:.2} | s2 p10 {:.2} p50 {:.2} | s4 p10 {:.2} p50 {:.2} | ev {:.2} p99 {}",
            s.noise_floor, floor(&l,w,h,0.1), floor(&l,w,h,0.5), 2.0*floor(&l2,w2,h2,0.1), 2.0*floor(&l2,w2,h2,0.5), 4.0*floor(&l4,w4,h4,0.1), 4.0*floor(&l4,w4,h4,0.5), s.exposure_ev, s.p99);
    }
}
