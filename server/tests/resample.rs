//! The engine's resize gives Pillow's pixels exactly (the fixtures were written by
//! `PIL.Image.resize(size, Image.BILINEAR)`, Pillow 13, from a real simulator frame).

use std::path::Path;

use causeway::engine::resample::resize_like_pillow;

fn fixture(name: &str) -> image::RgbImage {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/resample")
        .join(name);
    image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8()
}

#[test]
fn the_engine_resizes_a_real_frame_to_exactly_pillows_bilinear_pixels() {
    let frame = fixture("frame-320x180.png");
    // Down in both axes (the shipped model's input), one axis only, and up.
    for (w, h) in [(160, 96), (320, 176), (200, 180), (400, 200)] {
        let want = fixture(&format!("pillow-{w}x{h}.png"));
        let got = resize_like_pillow(&frame, w, h);
        assert_eq!(got.dimensions(), (w, h));
        let differing = got
            .as_raw()
            .iter()
            .zip(want.as_raw())
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(
            differing, 0,
            "{w}x{h}: {differing} channel values differ from Pillow"
        );
    }
}

#[test]
fn the_same_size_is_the_identity() {
    let frame = fixture("frame-320x180.png");
    assert_eq!(resize_like_pillow(&frame, 320, 180), frame);
}
