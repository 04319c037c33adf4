//! Annotated frames ([`annotate`]) and the minimal drawing behind them: box outlines and a 3x5 pixel font for ids
//! and short labels.

use crate::options::TrackGrid;
use crate::pipeline::{downscale_rgb, DetectionModality, FrameResult, Pipeline};
use sunlit_core::{BBox, Frame, Image, Rgb8};

/// Kept detections.
pub const GREEN: [u8; 3] = [40, 220, 60];
/// Detections the depth filter rejected.
pub const RED: [u8; 3] = [235, 50, 40];
/// People found in depth.
pub const MAGENTA: [u8; 3] = [230, 60, 230];
/// Tracks.
pub const YELLOW: [u8; 3] = [250, 220, 40];
/// The follow target.
pub const CYAN: [u8; 3] = [40, 220, 240];
/// Labels.
pub const WHITE: [u8; 3] = [255, 255, 255];

fn put(img: &mut Image<Rgb8>, x: i64, y: i64, c: [u8; 3]) {
    if x < 0 || y < 0 || x >= img.width() as i64 || y >= img.height() as i64 {
        return;
    }
    let w = img.width();
    let i = (y as usize * w + x as usize) * 3;
    img.as_mut_slice()[i..i + 3].copy_from_slice(&c);
}

/// Outline of `b` (`thickness` pixels inside the box edge), clipped to the image.
pub fn rect(img: &mut Image<Rgb8>, b: &BBox, c: [u8; 3], thickness: i64) {
    if !b.is_valid() {
        return;
    }
    let (x0, y0) = (b.x.round() as i64, b.y.round() as i64);
    let (x1, y1) = (b.right().round() as i64 - 1, b.bottom().round() as i64 - 1);
    let (w, h) = (img.width() as i64, img.height() as i64);
    for t in 0..thickness {
        for x in x0.max(0)..=x1.min(w - 1) {
            put(img, x, y0 + t, c);
            put(img, x, y1 - t, c);
        }
        for y in y0.max(0)..=y1.min(h - 1) {
            put(img, x0 + t, y, c);
            put(img, x1 - t, y, c);
        }
    }
}

/// 3x5 glyphs, rows top to bottom, 3 bits each (MSB = left).
fn glyph(ch: char) -> [u8; 5] {
    match ch {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '#' => [5, 7, 5, 7, 5],
        '.' => [0, 0, 0, 0, 2],
        'm' => [0, 0, 7, 7, 5],
        'S' => [7, 4, 7, 1, 7],
        'T' => [7, 2, 2, 2, 2],
        'D' => [6, 5, 5, 5, 6],
        'F' => [7, 4, 6, 4, 4],
        'N' => [5, 7, 7, 7, 5],
        'I' => [7, 2, 2, 2, 7],
        'R' => [6, 5, 6, 5, 5],
        'C' => [7, 4, 4, 4, 7],
        _ => [0; 5],
    }
}

/// Draws `text` with its top-left at `(x, y)`, each font pixel `scale` image pixels, on a dark backing.
pub fn text(img: &mut Image<Rgb8>, x: f64, y: f64, s: &str, c: [u8; 3], scale: i64) {
    let (x0, y0) = (x.round() as i64, y.round() as i64);
    let n = s.chars().count() as i64;
    for yy in y0 - scale..y0 + 6 * scale {
        for xx in x0 - scale..x0 + 4 * scale * n {
            put(img, xx, yy, [0, 0, 0]);
        }
    }
    for (k, ch) in s.chars().enumerate() {
        let g = glyph(ch);
        for (row, bits) in g.iter().enumerate() {
            for col in 0..3 {
                if bits & (4 >> col) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            put(
                                img,
                                x0 + (k as i64 * 4 + col) * scale + dx,
                                y0 + row as i64 * scale + dy,
                                c,
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Places `b` to the right of `a` on one canvas (top-aligned, black fill).
pub fn side_by_side(a: &Image<Rgb8>, b: &Image<Rgb8>) -> Image<Rgb8> {
    let w = a.width() + b.width();
    let h = a.height().max(b.height());
    let mut out = Image::<Rgb8>::new(w, h);
    for (src, x_off) in [(a, 0usize), (b, a.width())] {
        for (y, row) in src.rows().enumerate() {
            let start = (y * w + x_off) * 3;
            out.as_mut_slice()[start..start + row.len()].copy_from_slice(row);
        }
    }
    out
}

/// A frame as `sunlit run` draws it: the IR image with IR detections, and the colour image at the detection size
/// with colour detections, side by side; kept detections green, rejected red, people found in depth magenta (on
/// both images), tracks yellow, the follow target cyan. `None` when the frame has neither image.
pub fn annotate(frame: &Frame, r: &FrameResult, pipeline: &Pipeline) -> Option<Image<Rgb8>> {
    let spec = pipeline.spec();
    let color_scale = pipeline.color_scale();
    let person = |d: &crate::pipeline::DetectionRecord| {
        BBox::new(d.person[0], d.person[1], d.person[2], d.person[3])
    };
    let mut panels = Vec::new();
    if let Some(ir) = &frame.ir {
        let mut img = sunlit_hog::ir_to_gray8(ir, &spec.ir_mapping).to_rgb();
        for d in &r.detections {
            match d.modality {
                DetectionModality::Ir => {
                    rect(&mut img, &person(d), if d.kept { GREEN } else { RED }, 1)
                }
                DetectionModality::Depth => rect(&mut img, &person(d), MAGENTA, 1),
                DetectionModality::Color => {}
            }
        }
        if pipeline.track_grid() == TrackGrid::Depth {
            draw_tracks(&mut img, r, 1.0);
        }
        panels.push(img);
    }
    if let (Some(c), true) = (&frame.color, spec.modality.uses_color()) {
        let mut img = downscale_rgb(c, pipeline.color_detect_size());
        for d in &r.detections {
            let on_color = match d.modality {
                DetectionModality::Color => Some((person(d), if d.kept { GREEN } else { RED })),
                DetectionModality::Depth => d
                    .depth
                    .as_ref()
                    .and_then(|k| k.color_box)
                    .map(|b| (BBox::new(b[0], b[1], b[2], b[3]), MAGENTA)),
                DetectionModality::Ir => None,
            };
            if let Some((b, c)) = on_color {
                rect(&mut img, &b.scaled(1.0 / color_scale), c, 2);
            }
        }
        if pipeline.track_grid() == TrackGrid::Color {
            draw_tracks(&mut img, r, 1.0 / color_scale);
        }
        panels.push(img);
    }
    let mut it = panels.into_iter();
    let first = it.next()?;
    Some(it.fold(first, |a, b| side_by_side(&a, &b)))
}

fn draw_tracks(img: &mut Image<Rgb8>, r: &FrameResult, s: f64) {
    for t in &r.tracks {
        let b = BBox::new(t.bbox[0], t.bbox[1], t.bbox[2], t.bbox[3]).scaled(s);
        let target = r.follow.track_id == Some(t.id);
        let c = if target { CYAN } else { YELLOW };
        rect(img, &b, c, if target { 3 } else { 1 });
        text(img, b.x + 2.0, b.y + 3.0, &format!("#{}", t.id), c, 2);
    }
    text(img, 4.0, 4.0, &format!("{}", r.frame), WHITE, 2);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rect_draws_outline_only_and_clips() {
        let mut img = Image::<Rgb8>::new(10, 10);
        rect(&mut img, &BBox::new(2.0, 2.0, 5.0, 4.0), RED, 1);
        assert_eq!(img.pixel(2, 2).unwrap(), &RED);
        assert_eq!(img.pixel(6, 5).unwrap(), &RED);
        assert_eq!(img.pixel(4, 3).unwrap(), &[0, 0, 0]);
        // edges outside the image are not drawn; the parts inside are
        rect(&mut img, &BBox::new(-5.0, -5.0, 100.0, 100.0), GREEN, 2);
        assert_eq!(img.pixel(0, 5).unwrap(), &[0, 0, 0]);
        rect(&mut img, &BBox::new(-5.0, 8.0, 10.0, 5.0), GREEN, 1);
        assert_eq!(img.pixel(0, 8).unwrap(), &GREEN);
        assert_eq!(img.pixel(4, 8).unwrap(), &GREEN);
        assert_eq!(img.pixel(5, 8).unwrap(), &[0, 0, 0]);
        assert_eq!(img.pixel(4, 9).unwrap(), &GREEN);
        let before = img.clone();
        rect(&mut img, &BBox::new(f64::NAN, 0.0, 1.0, 1.0), GREEN, 1);
        assert_eq!(img, before);
    }

    #[test]
    fn text_and_canvas() {
        let mut img = Image::<Rgb8>::new(20, 10);
        text(&mut img, 1.0, 1.0, "1", WHITE, 1);
        // '1' = [2,6,2,2,7]: middle column set in row 0
        assert_eq!(img.pixel(2, 1).unwrap(), &WHITE);
        assert_eq!(img.pixel(1, 1).unwrap(), &[0, 0, 0]);
        let c = side_by_side(
            &Image::<Rgb8>::filled(2, 3, 9),
            &Image::<Rgb8>::filled(4, 2, 7),
        );
        assert_eq!(c.size(), (6, 3));
        assert_eq!(c.pixel(3, 1).unwrap(), &[7, 7, 7]);
        assert_eq!(c.pixel(3, 2).unwrap(), &[0, 0, 0]);
    }
}
