//! Development helper: where the time goes per stage.

use std::time::Instant;

use causeway_sim::clip::simulate_clip;
use causeway_sim::render;

fn main() -> anyhow::Result<()> {
    let cfg = causeway_sim::SimConfig::default();
    let scen = causeway_sim::dataset::assign_scenarios(40, 7, &cfg);
    let (mut t_sim, mut t_paint, mut t_enc, mut frames) = (0.0, 0.0, 0.0, 0);
    for (i, s) in scen.iter().enumerate() {
        let t = Instant::now();
        let (acc, _) = simulate_clip(&cfg, 7, i, *s)?;
        t_sim += t.elapsed().as_secs_f64();
        for (f, scene) in acc.scenes.iter().enumerate() {
            let t = Instant::now();
            let rgb = render::paint(scene, &acc.spec.lighting, f as u64);
            t_paint += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let _ = render::encode_jpeg(&rgb, 320, 180, 90)?;
            t_enc += t.elapsed().as_secs_f64();
            frames += 1;
        }
    }
    println!(
        "{frames} frames: simulate+layout {:.2} ms/frame, paint {:.2}, encode {:.2}",
        t_sim * 1e3 / frames as f64,
        t_paint * 1e3 / frames as f64,
        t_enc * 1e3 / frames as f64
    );
    Ok(())
}
