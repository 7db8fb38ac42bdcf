//! `causeway simulate`: render a synthetic data set with counterfactual ground truth
//! (see the `causeway_sim` crate docs for how labels are made).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::Context;
use causeway_sim::{GenerateOptions, SimConfig};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created; must be empty or missing).
    #[arg(long, required_unless_present_any = ["print_config", "bench"])]
    pub out: Option<PathBuf>,
    /// Number of clips.
    #[arg(long, default_value_t = 100)]
    pub clips: usize,
    /// Seed: the same seed and config give byte-identical output.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Simulator configuration (TOML); see --print-config for every field.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Also write a contact sheet per clip to DIR/preview/<id>.png.
    #[arg(long)]
    pub preview: bool,
    /// Also write noisy detections (no track ids) to clips/<id>/detections.json.
    #[arg(long)]
    pub detections: bool,
    /// Print the default configuration, with comments, and exit.
    #[arg(long)]
    pub print_config: bool,
    /// Measure frames/s on one core (simulate + render + encode, nothing written) and exit.
    #[arg(long)]
    pub bench: bool,
    /// Benchmark generation to draw: v2 (the embedded default benchmark) or v3 (scenes where
    /// box geometry does not give the cause away; docs/scenarios.md). Overrides the config's
    /// `generation`.
    #[arg(long, value_parser = causeway_sim::Generation::parse)]
    pub generator: Option<causeway_sim::Generation>,
    /// Put every clip in the test split: a set made only to be tested on (the sealed final
    /// test, a fresh seed for a report). The clips and frames are the same as without it.
    #[arg(long)]
    pub test_only: bool,
    /// The data set's name (what `import`, `evaluate --dataset` and the explorer call it).
    /// Default: `causeway-sim-v3-seedN` (`causeway-sim-seedN` under v2); under a `--config`
    /// other than the defaults, the file's stem joins it: `causeway-sim-v3-shifted-seed99`.
    #[arg(long)]
    pub name: Option<String>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.print_config {
        print!("{}", causeway_sim::DEFAULT_CONFIG_TOML);
        return Ok(());
    }
    let mut config = match &args.config {
        Some(path) => SimConfig::from_file(path)?,
        None => SimConfig::default(),
    };
    if let Some(generation) = args.generator {
        config.generation = generation;
    }
    if args.bench {
        let clips = args.clips.clamp(1, 10_000);
        let r = causeway_sim::bench(clips, args.seed, &config)?;
        let (w, h) = (config.camera.width, config.camera.height);
        let wall_fps = r.frames as f64 / r.wall_s.max(1e-9);
        match r.cpu_s {
            Some(cpu) => println!(
                "bench: {} frames ({w}x{h}, simulate+counterfactuals+render+encode) on 1 thread: \
                 {:.1} frames/s per core of CPU time ({cpu:.2} s CPU), {wall_fps:.1} frames/s wall ({:.2} s)",
                r.frames,
                r.frames as f64 / cpu.max(1e-9),
                r.wall_s
            ),
            None => println!(
                "bench: {} frames ({w}x{h}, simulate+counterfactuals+render+encode) on 1 thread: \
                 {wall_fps:.1} frames/s per core ({:.2} s wall)",
                r.frames, r.wall_s
            ),
        }
        return Ok(());
    }
    let out = args.out.context("--out is required")?;
    let name = args
        .name
        .unwrap_or_else(|| default_name(args.seed, &config, args.config.as_deref()));
    let opts = GenerateOptions {
        name: Some(name.clone()),
        preview: args.preview,
        detections: args.detections,
        progress: std::io::stderr().is_terminal(),
        test_only: args.test_only,
    };
    let summary = causeway_sim::generate(&out, args.clips, args.seed, &config, opts)
        .with_context(|| format!("simulate into {}", out.display()))?;
    println!("simulate: {summary}");
    println!("data set {name} in {}", out.display());
    Ok(())
}

/// The seed-only name for the default configuration; the config file's stem beside the seed
/// for any other, so that a shifted camera's clips never take the default set's name. A config
/// file that only restates the defaults draws the default clips, so it keeps their name.
fn default_name(seed: u64, config: &SimConfig, config_path: Option<&Path>) -> String {
    let defaults = SimConfig {
        generation: config.generation,
        ..SimConfig::default()
    };
    let label = config_path
        .filter(|_| *config != defaults)
        .and_then(Path::file_stem)
        .map(|stem| stem.to_string_lossy().into_owned());
    match label {
        Some(label) => {
            causeway_sim::dataset::dataset_name_under_config(seed, config.generation, &label)
        }
        None => causeway_sim::dataset::dataset_name(seed, config.generation),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_config_other_than_the_defaults_names_its_set_after_the_file() {
        let mut shifted = SimConfig {
            generation: causeway_sim::Generation::V3,
            ..SimConfig::default()
        };
        shifted.camera.hfov_deg = 70.0;
        let path = Path::new("sim/configs/shifted.toml");
        assert_eq!(
            default_name(99, &shifted, Some(path)),
            "causeway-sim-v3-shifted-seed99"
        );
        shifted.generation = causeway_sim::Generation::V2;
        assert_eq!(
            default_name(99, &shifted, Some(path)),
            "causeway-sim-shifted-seed99"
        );
    }

    #[test]
    fn the_default_configuration_keeps_the_seed_only_name_even_from_a_file() {
        let v3 = SimConfig {
            generation: causeway_sim::Generation::V3,
            ..SimConfig::default()
        };
        let path = Path::new("my-defaults.toml");
        assert_eq!(default_name(7, &v3, Some(path)), "causeway-sim-v3-seed7");
        assert_eq!(default_name(7, &v3, None), "causeway-sim-v3-seed7");
        assert_eq!(
            default_name(7, &SimConfig::default(), None),
            "causeway-sim-seed7"
        );
    }
}
