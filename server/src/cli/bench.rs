//! `causeway bench`: measured (not asserted) engine speed on real clips, every figure from one
//! run on one machine so the ratios compare like with like:
//! * timeline with reuse vs window-by-window evaluation, per operator;
//! * `feature` vs `conv-mask`;
//! * batched removals (one call, B = N + 1) vs sequential ones (N + 1 calls).
//!
//! Clips come straight from a data set directory (no database needed), frames decoded once
//! before timing: the figures are inference only.
//!
//! `--perception` measures the perception front end instead: the detector (letterbox, ONNX
//! Runtime, decode, NMS, class mapping) plus the tracker over every frame of the chosen clips,
//! frames decoded from JPEG before timing (and the decode measured on its own), in frames/s.
//!
//! `--ego-speed-labels DATASET` measures the go/stop rule of `causeway ingest --ego-speed`
//! against a simulated data set's own behaviour (docs/ego-speed-labels.md); `--ingest` measures
//! `causeway ingest` end to end on an H.264 video it encodes from simulated frames (30 fps,
//! 1280x720, with a little temporal noise so that every frame costs the decoder what real
//! footage does), then each stage alone, so a slow run says where its time went.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use causeway_core::{Operator, WindowResult, io};

use crate::engine::{Batching, Engine, EngineOptions, PreparedClip, Runtime, SessionOptions};
use crate::paths;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model's monolithic graph or its card (default: models/causeway-synth-v2.onnx).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// A data set directory (default: $CAUSEWAY_HOME/default-dataset-v3).
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// How many clips (test split first, then val, then train).
    #[arg(long, default_value_t = 3)]
    pub clips: usize,
    /// ONNX Runtime intra-op threads.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Let idle ONNX Runtime threads busy-wait (off by default; see `SessionOptions::spin`).
    #[arg(long)]
    pub spin: bool,
    /// Measure the detector and the tracker instead of the driving model.
    #[arg(long)]
    pub perception: bool,
    /// The detector for `--perception` and `--ingest` (default: models/causeway-detector-v1.onnx).
    #[arg(long)]
    pub detector: Option<PathBuf>,
    /// Measure the go/stop rule of `causeway ingest --ego-speed` on a simulated data set: frame
    /// agreement with the simulator's own behaviour, overall and per scenario, beside a naive
    /// deceleration threshold's.
    #[arg(long, value_name = "DATASET")]
    pub ego_speed_labels: Option<PathBuf>,
    /// Measure `causeway ingest` (decode, detect, track, label, write) on a 30 fps 1280x720
    /// H.264 video it first encodes from simulated frames; prints the speed as a multiple of
    /// real time.
    #[arg(long)]
    pub ingest: bool,
    /// Length of the `--ingest` video, seconds.
    #[arg(long, default_value_t = 60)]
    pub ingest_seconds: u32,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.perception {
        return perception(&args);
    }
    if let Some(dataset) = &args.ego_speed_labels {
        return ego_speed_labels(dataset);
    }
    if args.ingest {
        return ingest_speed(&args);
    }
    let model_path = args.model.clone().unwrap_or_else(paths::default_model);
    let root = args
        .dataset
        .clone()
        .unwrap_or_else(paths::default_dataset_dir);
    let runtime = Runtime::load_default()?;
    let options = EngineOptions {
        session: SessionOptions {
            intra_threads: args.threads.max(1),
            spin: args.spin,
        },
        ..EngineOptions::default()
    };
    let mut engine = Engine::load(&runtime, &model_path, options)?;
    if engine.model().has_attention() {
        bail!("bench measures the intervention operators; the attention variant has none");
    }
    let (manifest, ids) = chosen_clips(&root, args.clips)?;
    let mut clips = Vec::new();
    for id in &ids {
        let clip = io::read_clip(&root, id)?;
        clips.push(PreparedClip::from_dataset(
            &root,
            clip,
            manifest.image,
            engine.model().card(),
        )?);
    }
    let windows: usize = clips.iter().map(|c| engine.windows(c).len()).sum();
    if windows == 0 {
        bail!("the chosen clips have no full window");
    }
    println!(
        "bench: {} ({}), {} clips, {} windows of {} frames, {} intra-op threads",
        engine.model().name(),
        &engine.model().sha256()[..12],
        clips.len(),
        windows,
        engine.model().window_frames(),
        args.threads.max(1)
    );
    // Warm-up: first runs allocate and pick kernels.
    if let Some(first) = clips.first() {
        let end = engine.windows(first)[0].end_frame;
        for op in Operator::ALL {
            engine.window(first, end, op)?;
        }
    }

    let per_window = |d: Duration| d.as_secs_f64() * 1000.0 / windows as f64;
    let measure = |engine: &mut Engine,
                   label: &str,
                   f: &dyn Fn(
        &mut Engine,
        &PreparedClip,
    ) -> crate::engine::error::Result<Vec<WindowResult>>|
     -> anyhow::Result<(f64, Vec<WindowResult>)> {
        engine.reset_stats();
        let cpu_started = process_cpu();
        let started = Instant::now();
        let mut all = Vec::new();
        for clip in &clips {
            all.extend(f(engine, clip)?);
        }
        let ms = per_window(started.elapsed());
        let cpu_ms = match (cpu_started, process_cpu()) {
            (Some(a), Some(b)) => format!("{:>7.1}", per_window(b.saturating_sub(a))),
            _ => "      ?".into(),
        };
        let stats = engine.stats();
        println!(
            "  {label:<44} {ms:>7.1} ms/window wall, {cpu_ms} ms CPU  ({:.1} frames encoded, {:.1} decoder rows per window; in ONNX Runtime: monolithic {:.1}, encoder {:.1}, decoder {:.1} ms/window)",
            stats.frames_encoded as f64 / windows as f64,
            stats.rows_decoded as f64 / windows as f64,
            per_window(stats.monolithic),
            per_window(stats.encoder),
            per_window(stats.decoder),
        );
        Ok((ms, all))
    };

    let mut reuse_ratio = Vec::new();
    let mut reuse_ms = Vec::new();
    for op in Operator::ALL {
        engine.set_batching(Batching::Batched);
        let (wbw, reference) = measure(
            &mut engine,
            &format!("{} window by window (batched)", op.as_str()),
            &|e, c| e.timeline_window_by_window(c, op),
        )?;
        let (reused, timeline) = measure(
            &mut engine,
            &format!("{} timeline with reuse", op.as_str()),
            &|e, c| e.timeline(c, op),
        )?;
        println!(
            "    max |ΔP(go)| reuse vs window by window: {:.2e}",
            max_difference(&reference, &timeline)
        );
        reuse_ratio.push((op, wbw / reused));
        reuse_ms.push((op, reused, wbw));
    }
    engine.set_batching(Batching::Sequential);
    let (sequential, _) = measure(
        &mut engine,
        "conv-mask window by window (sequential)",
        &|e, c| e.timeline_window_by_window(c, Operator::ConvMask),
    )?;
    engine.set_batching(Batching::Batched);
    let batched = reuse_ms
        .iter()
        .find(|(op, _, _)| *op == Operator::ConvMask)
        .map(|(_, _, wbw)| *wbw)
        .unwrap_or(f64::NAN);
    let ms_of = |want: Operator, reused: bool| {
        reuse_ms
            .iter()
            .find(|(op, _, _)| *op == want)
            .map(|(_, r, w)| if reused { *r } else { *w })
            .unwrap_or(f64::NAN)
    };

    let (encoder_ms, decoder_ms) = graph_costs(&mut engine)?;
    println!(
        "  encoder {encoder_ms:.2} ms per frame (batch 32); decoder {decoder_ms:.2} ms per removal set (batch 5, N = 4)"
    );
    println!("ratios (higher = the first is slower):");
    for (op, ratio) in &reuse_ratio {
        println!("  {}: window by window / reuse = {ratio:.2}×", op.as_str());
    }
    println!(
        "  conv-mask / feature, window by window = {:.2}×; with reuse = {:.2}×",
        ms_of(Operator::ConvMask, false) / ms_of(Operator::Feature, false),
        ms_of(Operator::ConvMask, true) / ms_of(Operator::Feature, true)
    );
    println!(
        "  sequential / batched removals (conv-mask, window by window) = {:.2}×",
        sequential / batched
    );
    Ok(())
}

fn max_difference(a: &[WindowResult], b: &[WindowResult]) -> f32 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| {
            let factual = (x.factual_p_go.unwrap_or(0.0) - y.factual_p_go.unwrap_or(0.0)).abs();
            x.scores
                .iter()
                .zip(&y.scores)
                .map(|(s, t)| (s.p_go_removed - t.p_go_removed).abs())
                .chain(std::iter::once(factual))
                .collect::<Vec<_>>()
        })
        .fold(0.0, f32::max)
}

/// Where a window's time goes: the encoder per frame and the decoder per removal set, on
/// zero inputs of the card's sizes (cost does not depend on the values). With reuse, the
/// timeline still pays one decoder row per removal set and window, which bounds its speed-up.
fn graph_costs(engine: &mut Engine) -> anyhow::Result<(f64, f64)> {
    let card = engine.model().card().clone();
    let (t, h, w) = (
        card.window.frames as usize,
        card.input.height as usize,
        card.input.width as usize,
    );
    let model = engine.model_mut();
    let rounds = 5;
    let mut encoder_ms = f64::NAN;
    let mut encoded = None;
    let mut by_batch = Vec::new();
    for batch in [1usize, 4, 8, 16, 32] {
        let (frames, masks) = (vec![0f32; batch * 3 * h * w], vec![1f32; batch * h * w]);
        encoded = Some(model.run_encoder(batch, &frames, &masks)?);
        let started = Instant::now();
        for _ in 0..rounds {
            model.run_encoder(batch, &frames, &masks)?;
        }
        let ms = started.elapsed().as_secs_f64() * 1000.0 / (rounds * batch) as f64;
        by_batch.push(format!("{batch}: {ms:.2}"));
        if batch == 32 {
            encoder_ms = ms;
        }
    }
    println!(
        "  encoder ms per frame by batch size: {}",
        by_batch.join(", ")
    );
    let encoded = encoded.context("no encoder run")?;

    let (b, n) = (5, 4);
    let dims = (encoded.channels, encoded.height, encoded.width);
    let maps = vec![0f32; b * t * dims.0 * dims.1 * dims.2];
    let ego = vec![0f32; b * t * dims.0];
    let boxes: Vec<f32> = (0..b * t * n)
        .flat_map(|_| [10.0, 10.0, 50.0, 40.0])
        .collect();
    let valid = vec![1f32; b * n];
    model.run_decoder(b, n, dims, &maps, &ego, &boxes, &valid)?;
    let started = Instant::now();
    for _ in 0..rounds {
        model.run_decoder(b, n, dims, &maps, &ego, &boxes, &valid)?;
    }
    let decoder_ms = started.elapsed().as_secs_f64() * 1000.0 / (rounds * b) as f64;

    // The same work through the monolithic graph, to compare with encoder × B·T + decoder × B.
    let (frames, masks) = (vec![0f32; b * t * 3 * h * w], vec![1f32; b * t * h * w]);
    model.run_monolithic(b, n, &frames, &masks, &boxes, &valid)?;
    let started = Instant::now();
    for _ in 0..rounds {
        model.run_monolithic(b, n, &frames, &masks, &boxes, &valid)?;
    }
    let monolithic_ms = started.elapsed().as_secs_f64() * 1000.0 / rounds as f64;
    println!(
        "  monolithic B = {b}, N = {n}: {monolithic_ms:.1} ms; split pair for the same: {:.1} ms (encoder at batch 32 × {}, decoder × {b})",
        encoder_ms * (b * t) as f64 + decoder_ms * b as f64,
        b * t
    );
    Ok((encoder_ms, decoder_ms))
}

/// The data set's manifest and its first `clips` clip ids, test split first, then val, then
/// train (what both benches run on).
fn chosen_clips(
    root: &std::path::Path,
    clips: usize,
) -> anyhow::Result<(causeway_core::DatasetManifest, Vec<causeway_core::ClipId>)> {
    let manifest =
        io::read_manifest(root).with_context(|| format!("data set {}", root.display()))?;
    let ids = manifest
        .splits
        .test
        .iter()
        .chain(&manifest.splits.val)
        .chain(&manifest.splits.train)
        .take(clips.max(1))
        .cloned()
        .collect();
    Ok((manifest, ids))
}

/// `--perception`: detector + tracker frames/s on real frames (see the module doc).
fn perception(args: &Args) -> anyhow::Result<()> {
    use crate::engine::detector::{Detector, DetectorConfig};
    use crate::track::{ByteTracker, TrackerConfig};

    let root = args
        .dataset
        .clone()
        .unwrap_or_else(paths::default_dataset_dir);
    let detector_path = args
        .detector
        .clone()
        .unwrap_or_else(paths::default_detector);
    let runtime = Runtime::load_default()?;
    let config = DetectorConfig {
        intra_threads: args.threads.max(1),
        ..DetectorConfig::default()
    };
    let mut detector = Detector::load(&runtime, &detector_path, config)?;
    let (manifest, ids) = chosen_clips(&root, args.clips)?;
    let mut paths_by_clip = Vec::new();
    for id in &ids {
        let clip = io::read_clip(&root, id)?;
        let dir = io::clip_dir(&root, id);
        paths_by_clip.push(
            clip.frames
                .iter()
                .map(|f| dir.join(&f.image))
                .collect::<Vec<_>>(),
        );
    }
    let frame_count: usize = paths_by_clip.iter().map(Vec::len).sum();
    if frame_count == 0 {
        bail!("the chosen clips have no frames");
    }
    let started = Instant::now();
    let mut clips = Vec::with_capacity(paths_by_clip.len());
    for paths in &paths_by_clip {
        let mut images = Vec::with_capacity(paths.len());
        for path in paths {
            images.push(
                image::open(path)
                    .with_context(|| format!("{}: cannot decode", path.display()))?
                    .into_rgb8(),
            );
        }
        clips.push(images);
    }
    let decode_s = started.elapsed().as_secs_f64();
    let info = detector.info().clone();
    println!(
        "bench --perception: {} ({}), {} clips, {} frames of {}x{}, letterboxed to {}x{}, {} intra-op threads",
        info.path.display(),
        info.sha256.get(..12).unwrap_or(&info.sha256),
        clips.len(),
        frame_count,
        manifest.image.width,
        manifest.image.height,
        info.input.width,
        info.input.height,
        args.threads.max(1)
    );
    // Warm-up: the first runs allocate and pick kernels.
    if let Some(first) = clips.first().and_then(|c| c.first()) {
        for _ in 0..3 {
            detector.detect(first)?;
        }
    }
    let tracker_config = TrackerConfig::default();
    let cpu_started = process_cpu();
    let started = Instant::now();
    let mut detect_s = 0.0;
    let mut detections = 0usize;
    let mut tracks = 0usize;
    for images in &clips {
        let mut tracker =
            ByteTracker::new(tracker_config.clone(), manifest.fps).with_image(manifest.image);
        for (index, image) in images.iter().enumerate() {
            let t = Instant::now();
            let found = detector.detect(image)?;
            detect_s += t.elapsed().as_secs_f64();
            detections += found.len();
            tracker.update(index as u32, &found);
        }
        tracks += tracker.finish().len();
    }
    let total_s = started.elapsed().as_secs_f64();
    let cpu = match (cpu_started, process_cpu()) {
        (Some(a), Some(b)) => format!(
            ", {:.1} ms CPU per frame",
            b.saturating_sub(a).as_secs_f64() * 1000.0 / frame_count as f64
        ),
        _ => String::new(),
    };
    let per_s = |s: f64| frame_count as f64 / s.max(1e-9);
    println!(
        "  detector + tracker: {:.1} frames/s wall ({:.2} ms per frame{cpu}); detector alone {:.1} frames/s, tracker alone {:.0} frames/s",
        per_s(total_s),
        total_s * 1000.0 / frame_count as f64,
        per_s(detect_s),
        per_s((total_s - detect_s).max(1e-9)),
    );
    println!(
        "  JPEG decode (not in the figures above): {:.1} frames/s; {detections} detections, {tracks} tracks",
        per_s(decode_s)
    );
    Ok(())
}

/// CPU time of this process's waited-for children (ffmpeg), from `/proc/self/stat` (`cutime` +
/// `cstime`, USER_HZ 100 as in [`process_cpu`]).
fn children_cpu() -> Option<Duration> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields.get(13)?.parse::<i64>().ok()?.max(0) as u64
        + fields.get(14)?.parse::<i64>().ok()?.max(0) as u64;
    Some(Duration::from_millis(ticks * 10))
}

/// The 1-minute load average (`/proc/loadavg`): a loaded machine's wall times mean little.
fn load_average() -> Option<String> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    text.split_whitespace().next().map(str::to_owned)
}

/// CPU time of this process, all threads (user + system), from `/proc/self/stat`: the wall
/// clock of a shared 2-core machine depends on what else runs, CPU time much less. `None`
/// where `/proc` is absent. Assumes the kernel's USER_HZ of 100 (every Linux we run on).
fn process_cpu() -> Option<Duration> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some(Duration::from_millis(ticks * 10))
}

/// `--ego-speed-labels DATASET`: the rule's frame agreement with the simulator (see the module
/// doc).
fn ego_speed_labels(dataset: &std::path::Path) -> anyhow::Result<()> {
    use crate::ingest::ego_speed::{SpeedRule, measure_agreement};
    let rule = SpeedRule::default();
    let agreement = measure_agreement(dataset, &rule)?;
    let pct = |x: f64| format!("{:5.1} %", 100.0 * x);
    println!(
        "bench --ego-speed-labels: {} ({} clips, {} frames): each clip's ego speed as its log, the rule's go/stop vs the simulator's behaviour",
        dataset.display(),
        agreement.clips,
        agreement.overall.frames
    );
    println!(
        "  {:<22} {:>8} {:>8} {:>7}",
        "scenario", "rule", "naive", "frames"
    );
    for (scenario, tally) in &agreement.per_scenario {
        println!(
            "  {:<22} {:>8} {:>8} {:>7}",
            scenario.as_str(),
            pct(tally.rule()),
            pct(tally.naive()),
            tally.frames
        );
    }
    println!(
        "  {:<22} {:>8} {:>8} {:>7}",
        "all",
        pct(agreement.overall.rule()),
        pct(agreement.overall.naive()),
        agreement.overall.frames
    );
    println!(
        "  (naive: stop when decelerating at {} m/s² or more, or slower than {} m/s, frame by frame)",
        crate::ingest::ego_speed::NAIVE_BRAKE_MPS2,
        crate::ingest::ego_speed::NAIVE_STANDING_MPS
    );
    Ok(())
}

/// `--ingest`: `causeway ingest` on an encoded video, as a multiple of real time (see the
/// module doc).
fn ingest_speed(args: &Args) -> anyhow::Result<()> {
    use std::sync::atomic::AtomicBool;

    use crate::ingest::footage::{FrameReader as _, encode_jpeg};
    use crate::ingest::perception::Perception;
    use crate::ingest::video::{self, VideoReader};
    use crate::ingest::{IngestControl, IngestOptions, ingest};

    const FPS: f64 = 30.0;
    const SIZE: (u32, u32) = (1280, 720);
    let seconds = args.ingest_seconds.max(4);
    let work = std::env::temp_dir().join(format!("causeway-bench-ingest-{}", std::process::id()));
    let _cleanup = RemoveOnDrop(work.clone());
    std::fs::create_dir_all(&work).with_context(|| format!("cannot create {}", work.display()))?;

    // Simulated clips at 30 fps, 4 s each, joined into one timeline.
    let started = Instant::now();
    let clips = seconds.div_ceil(4) as usize;
    let config = causeway_sim::SimConfig::from_toml(
        "[clip]\nfps = 30.0\nframes = 120\nonset_frame_min = 30\nonset_frame_max = 60\n",
    )?;
    let sim = work.join("sim");
    causeway_sim::generate(
        &sim,
        clips,
        5,
        &config,
        causeway_sim::GenerateOptions {
            name: None,
            preview: false,
            detections: false,
            progress: false,
            test_only: false,
        },
    )?;
    let (frames, speeds) = joined_frames(&sim)?;
    let sim_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let mp4 = work.join("drive.mp4");
    video::encode_h264(&frames, FPS, SIZE, &mp4, &work.join("frames"))?;
    let encode_s = started.elapsed().as_secs_f64();
    let csv = work.join("drive.csv");
    let mut text = String::from("time_s,speed_mps\n");
    for (i, v) in speeds.iter().enumerate() {
        text.push_str(&format!("{:.4},{v:.4}\n", i as f64 / FPS));
    }
    std::fs::write(&csv, text)?;
    let info = video::probe(&mp4)?;
    let duration = info.duration_s.unwrap_or(frames.len() as f64 / FPS);
    println!(
        "bench --ingest: {:.1} s of {}x{} H.264 at {:.0} fps ({:.1} MB, {:.1} Mbit/s), from {} simulated frames ({sim_s:.1} s to simulate, {encode_s:.1} s to encode)",
        duration,
        info.width,
        info.height,
        info.fps.unwrap_or(FPS),
        std::fs::metadata(&mp4)?.len() as f64 / 1e6,
        std::fs::metadata(&mp4)?.len() as f64 * 8.0 / 1e6 / duration,
        frames.len()
    );

    // The whole command, as a user runs it.
    let options = IngestOptions {
        ego_speed: vec![csv],
        detector: args.detector.clone(),
        ..IngestOptions::default()
    };
    let cancel = AtomicBool::new(false);
    let control = IngestControl {
        progress: &|_| {},
        cancel: &cancel,
    };
    let out = work.join("ingested");
    let cpu_started = process_cpu();
    let children_started = children_cpu();
    let load = load_average();
    let started = Instant::now();
    let summary = ingest(std::slice::from_ref(&mp4), &out, &options, &control)?;
    let total_s = started.elapsed().as_secs_f64();
    let ours = cpu_started
        .zip(process_cpu())
        .map(|(a, b)| b.saturating_sub(a).as_secs_f64());
    let ffmpeg = children_started
        .zip(children_cpu())
        .map(|(a, b)| b.saturating_sub(a).as_secs_f64());
    println!(
        "  ingest: {total_s:.2} s wall = {:.1}x real time (load average {} when it started); {summary}",
        duration / total_s,
        load.as_deref().unwrap_or("?")
    );
    if let (Some(ours), Some(ffmpeg)) = (ours, ffmpeg) {
        // What two idle cores could do: the CPU seconds spread over both, and never faster than
        // this process's own share (it runs frame by frame while ffmpeg decodes beside it).
        let idle_bound = ((ours + ffmpeg) / 2.0).max(ours / 2.0);
        println!(
            "  CPU: {ours:.2} s in this process + {ffmpeg:.2} s in ffmpeg = {:.2} s; on two otherwise idle cores at best {:.1}x real time",
            ours + ffmpeg,
            duration / idle_bound
        );
    }

    // Each stage alone, to say where the time goes.
    let card = crate::ingest::footage::driving_model_card()?;
    let fps = card.window.fps.unwrap_or(3.0);
    let size = causeway_core::ImageSize {
        width: info.width,
        height: info.height,
    };
    let started = Instant::now();
    let mut reader = VideoReader::open(&info, fps, size)?;
    let mut decoded = Vec::new();
    let mut jpegs = Vec::new();
    while let Some(frame) = reader.next_frame()? {
        if let crate::ingest::footage::Encoded::Jpeg(bytes) = frame.encoded {
            jpegs.push(bytes);
        }
        decoded.push(frame.image);
    }
    let read_s = started.elapsed().as_secs_f64();
    let n = decoded.len().max(1) as f64;
    let started = Instant::now();
    for bytes in &jpegs {
        image::load_from_memory_with_format(bytes, image::ImageFormat::Jpeg)?;
    }
    let jpeg_decode_s = started.elapsed().as_secs_f64();
    let mut perception = Perception::load(args.detector.as_deref())?;
    let started = Instant::now();
    let mut per_frame = Vec::with_capacity(decoded.len());
    for (i, image) in decoded.iter().enumerate() {
        per_frame.push((i as u32, perception.detect(image)?));
    }
    let detect_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let tracks = perception.track(fps, size, &per_frame).len();
    let track_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let mut our_jpeg_bytes = 0;
    for image in &decoded {
        our_jpeg_bytes += encode_jpeg(image)?.len();
    }
    let jpeg_encode_s = started.elapsed().as_secs_f64();
    let ffmpeg_bytes: usize = jpegs.iter().map(Vec::len).sum();
    let share = |s: f64| {
        format!(
            "{s:6.2} s ({:5.1} ms/frame, {:3.0} % of the ingest's wall time)",
            s * 1000.0 / n,
            100.0 * s / total_s
        )
    };
    println!("  stages alone, {} frames at {fps} fps:", decoded.len());
    println!(
        "    ffmpeg (H.264 decode, fps filter, MJPEG {:.0} kB/frame) + our JPEG decode, overlapped {}",
        ffmpeg_bytes as f64 / n / 1000.0,
        share(read_s)
    );
    println!(
        "    of which our JPEG decode alone                           {}",
        share(jpeg_decode_s)
    );
    println!(
        "    detector                                                 {}",
        share(detect_s)
    );
    println!(
        "    tracker ({tracks} tracks, one run over all frames)           {}",
        share(track_s)
    );
    println!(
        "    not in the pipeline: the image crate's JPEG encoder ({:.0} kB/frame) {}",
        our_jpeg_bytes as f64 / n / 1000.0,
        share(jpeg_encode_s)
    );
    Ok(())
}

/// Every frame of a simulated data set, clip after clip (train, val, test order), with the ego's
/// speed at each: one long drive for `--ingest`.
fn joined_frames(root: &std::path::Path) -> anyhow::Result<(Vec<PathBuf>, Vec<f64>)> {
    let manifest = io::read_manifest(root)?;
    let mut frames = Vec::new();
    let mut speeds = Vec::new();
    for id in manifest.splits.all() {
        let clip = io::read_clip(root, id)?;
        let dir = io::clip_dir(root, id);
        for frame in &clip.frames {
            frames.push(dir.join(&frame.image));
            speeds.push(frame.ego.map_or(0.0, |e| e.speed_mps));
        }
    }
    Ok((frames, speeds))
}

/// Removes a scratch directory when the bench ends, however it ends.
#[derive(Debug)]
struct RemoveOnDrop(PathBuf);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
