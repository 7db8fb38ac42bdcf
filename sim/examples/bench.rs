//! Development helper: `cargo run --release -p causeway-sim --example bench -- CLIPS`
//! (the CLI equivalent is `causeway simulate --bench --clips N`).

fn main() -> anyhow::Result<()> {
    let clips: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let (frames, secs) = causeway_sim::bench(clips, 7, &causeway_sim::SimConfig::default())?;
    println!(
        "{frames} frames in {secs:.2} s = {:.1} frames/s per core",
        frames as f64 / secs
    );
    Ok(())
}
