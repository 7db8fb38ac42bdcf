//! Development helper: `cargo run --release -p causeway-sim --example quick -- OUT CLIPS SEED [preview] [v3]`
//! generates a data set without the server crate (the CLI is `causeway simulate`).

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("validate") {
        let dir = args.get(2).map_or("sim-out", String::as_str);
        let report = causeway_core::validate::validate_dataset(std::path::Path::new(dir));
        for p in report.problems.iter().take(30) {
            println!("{p}");
        }
        println!("{}", report.summary());
        return Ok(());
    }
    let out = args.get(1).map_or("sim-out", String::as_str);
    let clips: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let preview = args.iter().any(|a| a == "preview");
    let opts = causeway_sim::GenerateOptions {
        name: None,
        preview,
        detections: true,
        progress: false,
        test_only: false,
    };
    let summary = causeway_sim::generate(
        std::path::Path::new(out),
        clips,
        seed,
        &causeway_sim::SimConfig {
            generation: if args.iter().any(|a| a == "v3") {
                causeway_sim::Generation::V3
            } else {
                causeway_sim::Generation::V2
            },
            ..causeway_sim::SimConfig::default()
        },
        opts,
    )?;
    println!("{summary}");
    let report = causeway_core::validate::validate_dataset(std::path::Path::new(out));
    for p in report.problems.iter().take(30) {
        println!("{p}");
    }
    println!("validate: {}", report.summary());
    Ok(())
}
