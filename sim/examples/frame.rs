//! Development helper: one frame as PNG, for looking at the renderer up close.
//! `cargo run --release -p causeway-sim --example frame -- SCENARIO CLIP FRAME OUT.png [WIDTH]`

use causeway_core::Scenario;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let scenario = Scenario::parse(args.get(1).map_or("crossing_vehicle", String::as_str))
        .ok_or_else(|| anyhow::anyhow!("unknown scenario"))?;
    let clip: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let frame: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(6);
    let out = args.get(4).map_or("frame.png", String::as_str);
    let width: u32 = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(640);
    let mut cfg = causeway_sim::SimConfig::default();
    cfg.camera.width = width;
    cfg.camera.height = width * 9 / 16;
    let (acc, _) = causeway_sim::clip::simulate_clip(&cfg, 7, clip, scenario)?;
    let scene = &acc.scenes[frame.min(acc.scenes.len() - 1)];
    let rgb = causeway_sim::render::paint(scene, &acc.spec.lighting, frame as u64);
    let img = image::RgbImage::from_raw(scene.width, scene.height, rgb)
        .ok_or_else(|| anyhow::anyhow!("size"))?;
    // CROP=x,y,w,h cuts a region and scales it up 3× for a close look.
    let img = match std::env::var("CROP") {
        Ok(c) => {
            let v: Vec<u32> = c.split(',').filter_map(|s| s.parse().ok()).collect();
            let sub = image::imageops::crop_imm(&img, v[0], v[1], v[2], v[3]).to_image();
            image::imageops::resize(
                &sub,
                v[2] * 3,
                v[3] * 3,
                image::imageops::FilterType::Nearest,
            )
        }
        Err(_) => img,
    };
    img.save(out)?;
    Ok(())
}
