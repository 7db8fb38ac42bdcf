//! Development helper: `cargo run --release -p causeway-sim --example bench -- CLIPS`
//! (the CLI equivalent is `causeway simulate --bench --clips N`).

fn main() -> anyhow::Result<()> {
    let clips: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let r = causeway_sim::bench(clips, 7, &causeway_sim::SimConfig::default())?;
    println!("{r:?}: {:.1} frames/s wall", r.frames as f64 / r.wall_s);
    Ok(())
}
