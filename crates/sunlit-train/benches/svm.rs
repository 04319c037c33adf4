//! SVM training speed on HOG-sized data (3780 dimensions).
//!
//! With `SUNLIT_SVM_DATA=<prefix>` the data comes from `<prefix>.x.f32` (row-major little-endian f32) and
//! `<prefix>.y.u8` (1 = positive), as written by `benches/svm_peer.py`, so `benches/compare.sh` times liblinear
//! and Sunlit on the same samples. Otherwise a seeded synthetic set of the same shape is used.

use sunlit_train::rng::SplitMix64;
use sunlit_train::svm::{train_svm, Loss, Samples, SvmOptions};

fn main() {
    divan::main();
}

fn data() -> Samples {
    const DIM: usize = 3780;
    if let Ok(prefix) = std::env::var("SUNLIT_SVM_DATA") {
        let x = std::fs::read(format!("{prefix}.x.f32")).expect("bench data .x.f32");
        let y = std::fs::read(format!("{prefix}.y.u8")).expect("bench data .y.u8");
        let mut s = Samples::new(DIM);
        for (i, row) in x.chunks_exact(DIM * 4).enumerate() {
            let v: Vec<f32> = row
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            s.push(&v, y[i] == 1).expect("finite bench data");
        }
        return s;
    }
    let mut g = SplitMix64::new(1);
    let mut s = Samples::new(DIM);
    for i in 0..4000 {
        let pos = i % 3 == 0;
        let v: Vec<f32> = (0..DIM)
            .map(|k| {
                let base = (g.unit() * 0.2) as f32;
                if pos && k % 7 == 0 {
                    base + 0.05
                } else {
                    base
                }
            })
            .collect();
        s.push(&v, pos).expect("finite");
    }
    s
}

#[divan::bench(args = ["squared_hinge", "hinge"], sample_count = 5)]
fn train_4000x3780(bencher: divan::Bencher, loss: &str) {
    let s = data();
    let loss = if loss == "hinge" {
        Loss::Hinge
    } else {
        Loss::SquaredHinge
    };
    let spec = SvmOptions {
        loss,
        c: 0.01,
        tolerance: 0.1,
        ..SvmOptions::default()
    }
    .validate()
    .expect("valid");
    bencher.bench(|| train_svm(divan::black_box(&s), &spec).expect("trains"));
}
