//! The presenter's narrated export (issue 26, item 1), in real headless Chromium against a real
//! `causeway serve` (the harness, `causeway_e2e`): "export GIF" and "export MP4" ask the server
//! for the file, say so while it renders and save it. The files (read back from the URLs the
//! buttons asked: the page's CSP keeps a script from reading its own blob: URLs) decode under
//! Debian's ffprobe with the documented frame count and size, fit issue 26's caps, and their
//! first frame shows the boxes and the bars where the documented layout (docs/export.md) puts
//! them. The first frames are kept as PNGs under `target/tmp/e2e-export/` to be looked at;
//! screenshots of the presenter under `target/e2e-screenshots/export/`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use anyhow::{Context, Result, bail, ensure};
use causeway_core::api::{ClipDetail, ClipList, WindowScores};
use causeway_core::decision::window_for_frame;
use causeway_core::narration::{self, FramedBox};
use causeway_e2e::{Browser, Server, VIEWER, screenshot_dir, serial, workspace};
use fantoccini::Locator;

/// The caps of issue 26 for a 10 s clip.
const GIF_CAP: usize = 5 * 1024 * 1024;
const MP4_CAP: usize = 1024 * 1024;

/// The documented layout (docs/export.md; server/src/narrate): a 960 px picture, a 30 px title
/// bar, the frame scaled to 640 px wide under it, the chart beside it with its plot area
/// 36 px in from its left, 30 px in from its right, 62 px below its top and 34 px above its
/// foot.
const WIDTH: u32 = 960;
const TITLE: f32 = 30.0;
const FRAME_W: f32 = 640.0;
const CHART_LEFT: f32 = FRAME_W + 36.0;
const CHART_RIGHT: f32 = 960.0 - 30.0;
const CHART_TOP: f32 = TITLE + 62.0;
/// Each step of the judged window is held 2 s: 6 ticks at 3 fps.
const HOLD_TICKS: u64 = 6;

const VIEWPORTS: [(u32, u32); 3] = [(1280, 720), (1920, 1080), (800, 900)];

fn out_dir() -> PathBuf {
    let dir = workspace().join("target/tmp/e2e-export");
    let _ = std::fs::create_dir_all(&dir);
    dir
}

/// A decoded picture, RGB.
struct Picture {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Picture {
    fn at(&self, x: f32, y: f32) -> [u8; 3] {
        let (x, y) = (
            (x.round().max(0.0) as u32).min(self.width - 1),
            (y.round().max(0.0) as u32).min(self.height - 1),
        );
        let i = ((y * self.width + x) * 3) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The share of the points on the segment `a`–`b` whose colour is within `tolerance` of
    /// `rgb` in every channel.
    fn share_near(&self, a: (f32, f32), b: (f32, f32), rgb: [u8; 3], tolerance: u8) -> f32 {
        let n = 40;
        let hits = (0..=n)
            .filter(|&i| {
                let t = i as f32 / n as f32;
                let c = self.at(a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
                c.iter()
                    .zip(rgb)
                    .all(|(&c, want)| c.abs_diff(want) <= tolerance)
            })
            .count();
        hits as f32 / (n + 1) as f32
    }
}

/// The first frame of `file`, decoded by ffmpeg: kept as `png` and returned as RGB.
fn first_frame(file: &Path, png: &Path) -> Result<Picture> {
    let out = Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-i"])
        .arg(file)
        .args(["-frames:v", "1"])
        .arg(png)
        .output()
        .context("ffmpeg (Debian's package) is installed")?;
    ensure!(
        out.status.success(),
        "ffmpeg: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new("ffmpeg")
        .args(["-v", "error", "-i"])
        .arg(file)
        .args(["-frames:v", "1", "-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
        .output()?;
    ensure!(
        out.status.success(),
        "ffmpeg: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (_, width, height, _, _) = probe(file)?;
    ensure!(
        out.stdout.len() == (width * height * 3) as usize,
        "{} bytes of RGB for {width}×{height}",
        out.stdout.len()
    );
    Ok(Picture {
        width: width as u32,
        height: height as u32,
        rgb: out.stdout,
    })
}

/// ffprobe: (codec, width, height, decoded frames, pixel format).
fn probe(file: &Path) -> Result<(String, u64, u64, u64, String)> {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=codec_name,width,height,nb_read_frames,pix_fmt",
        ])
        .args(["-of", "json"])
        .arg(file)
        .output()
        .context("ffprobe (Debian's ffmpeg package) is installed")?;
    ensure!(
        out.status.success(),
        "ffprobe: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    let s = &v["streams"][0];
    let n = |k: &str| {
        s[k].as_u64()
            .or_else(|| s[k].as_str().and_then(|t| t.parse().ok()))
            .with_context(|| format!("ffprobe gave no {k}: {v}"))
    };
    Ok((
        s["codec_name"].as_str().unwrap_or_default().to_owned(),
        n("width")?,
        n("height")?,
        n("nb_read_frames")?,
        s["pix_fmt"].as_str().unwrap_or_default().to_owned(),
    ))
}

/// The first window (frame 0's) and its boxes: a clip is usable when frame 0 shows a
/// ground-truth box and the model's answer, and its window scores at least one object.
fn first_frame_boxes(d: &ClipDetail) -> Option<(WindowScores, Vec<FramedBox>)> {
    let r = d.results.as_ref()?;
    let w = window_for_frame(&r.windows, |w| w.window.end_frame, 0)?.clone();
    let boxes = narration::boxes_at(d, 0, w.abstaining_risk_object, None);
    let usable = boxes.iter().any(|b| b.gt && b.colour_position.is_some())
        && boxes.iter().any(|b| b.pred)
        && w.scores.iter().any(|s| s.p_go_removed >= 0.1);
    usable.then_some((w, boxes))
}

/// Clicks an export button, waits for the saved file's link (rendering can take a while on
/// a debug build) and reads the file back from the URL the button asked.
async fn export(b: &Browser, format: &str) -> Result<Vec<u8>> {
    let button = b
        .wait_for(&format!("[data-testid=export-{format}]"))
        .await?;
    let url = button.attr("data-url").await?.context("no data-url")?;
    ensure!(
        url.contains(&format!("/export.{format}?model=")) && url.contains("&operator="),
        "the button asks for the shown model's export: {url}"
    );
    button.click().await?;
    // The busy state shows while the server renders (or the file is already there).
    let label = b
        .wait_for(&format!("[data-testid=export-{format}]"))
        .await?
        .text()
        .await?;
    let saved_already = !b
        .client
        .find_all(Locator::Css(&format!("[data-testid=export-{format}-link]")))
        .await?
        .is_empty();
    ensure!(
        label.starts_with("rendering") || saved_already,
        "the button says it is rendering: {label:?}"
    );
    let link = b
        .client
        .wait()
        .at_most(Duration::from_secs(120))
        .for_element(Locator::Css(&format!(
            "[data-testid=export-{format}-link], [data-testid=export-{format}-error]"
        )))
        .await
        .with_context(|| format!("the {format} export neither saved nor failed within 120 s"))?;
    if link.attr("data-testid").await?.as_deref() == Some(&format!("export-{format}-error")) {
        bail!("the {format} export failed: {}", link.text().await?);
    }
    let href = link.attr("href").await?.context("no href")?;
    ensure!(
        href.starts_with("blob:"),
        "the saved file is an object URL: {href}"
    );
    let saved = b.client.execute("return window.__saved;", vec![]).await?;
    ensure!(
        saved
            .as_array()
            .is_some_and(|a| a.iter().any(|s| s["href"] == href.as_str()
                && s["download"]
                    .as_str()
                    .is_some_and(|d| d.ends_with(&format!(".{format}"))))),
        "the page saved the file as a download named .{format}: {saved}"
    );
    // The page's CSP (`connect-src 'self'`) lets no script read a blob: URL back, so the file
    // is read from the URL the button asked: the server's cache answers, with the same bytes.
    let got = b
        .client
        .execute_async(
            r#"const [url, done] = arguments;
               fetch(url).then(async r => {
                 const bytes = new Uint8Array(await r.arrayBuffer()); let out = '';
                 for (let i = 0; i < bytes.length; i++) out += bytes[i].toString(16).padStart(2, '0');
                 done([r.status, r.headers.get('x-causeway-cache'), out]);
               }).catch(e => done([0, null, 'error: ' + e]));"#,
            vec![url.into()],
        )
        .await?;
    ensure!(
        got[0] == 200 && got[1] == "hit",
        "the button's URL answers 200 from the cache the button's request filled: {}",
        &got.to_string().chars().take(200).collect::<String>()
    );
    let hex = &got[2];
    let hex = hex.as_str().context("no bytes")?;
    ensure!(
        !hex.starts_with("error"),
        "cannot read the saved file: {hex}"
    );
    (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).context("hex"))
        .collect()
}

#[tokio::test]
async fn the_presenter_exports_a_narrated_gif_and_mp4_whose_first_frame_shows_boxes_and_bars()
-> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, VIEWER).await?;
    let list: ClipList = b.get_json("/api/clips?limit=100").await?;
    let mut chosen = None;
    for item in &list.items {
        let d: ClipDetail = b.get_json(&format!("/api/clips/{}", item.id)).await?;
        if let Some(found) = first_frame_boxes(&d) {
            chosen = Some((d, found));
            break;
        }
    }
    let (d, (w, boxes)) = chosen.context(
        "no clip of the test data set shows a ground-truth box and the model's answer on its first frame",
    )?;
    ensure!(
        d.frames.len() == 30,
        "a 10 s clip at 3 fps: {} frames",
        d.frames.len()
    );
    let r = d.results.as_ref().context("results")?;
    let judged = r.judgement.frame.min(d.frames.len() as u32 - 1);
    let steps = 1 + window_for_frame(&r.windows, |w| w.window.end_frame, judged)
        .context("a judged window")?
        .scores
        .len() as u64;
    b.client
        .goto(&format!("{}/present/{}", server.url, d.id))
        .await?;
    b.wait_for("[data-testid=export-gif]").await?;
    // Downloads are caught as they are clicked (headless Chromium would save them nowhere).
    b.client
        .execute(
            "window.__saved = []; HTMLAnchorElement.prototype.click = function () { window.__saved.push({ href: this.href, download: this.download }); };",
            vec![],
        )
        .await?;
    std::fs::create_dir_all(screenshot_dir().join("export"))?;
    let frame_h = 640.0 * d.image_height as f32 / d.image_width as f32;
    let scale = (
        FRAME_W / d.image_width as f32,
        frame_h / d.image_height as f32,
    );
    for (format, cap) in [("gif", GIF_CAP), ("mp4", MP4_CAP)] {
        let bytes = export(&b, format).await?;
        ensure!(
            bytes.len() <= cap,
            "{format}: {} bytes, over the cap of {cap}",
            bytes.len()
        );
        let file = out_dir().join(format!("{}.{format}", d.clip));
        std::fs::write(&file, &bytes)?;
        let (codec, width, height, frames, pix_fmt) = probe(&file)?;
        ensure!(
            width == u64::from(WIDTH) && height % 2 == 0,
            "{format}: {width}×{height}"
        );
        match format {
            "gif" => ensure!(
                codec == "gif" && frames == 30 + steps,
                "{format}: {codec}, {frames} frames (want 30 + {steps} steps)"
            ),
            _ => ensure!(
                codec == "h264" && pix_fmt == "yuv420p" && frames == 30 + steps * HOLD_TICKS,
                "{format}: {codec} {pix_fmt}, {frames} frames (want 30 + {steps} × {HOLD_TICKS})"
            ),
        }
        let png = out_dir().join(format!("first-frame-{format}.png"));
        let pic = first_frame(&file, &png)?;
        // Quantisation (GIF) and chroma subsampling (MP4) move colours a little.
        let tolerance = if format == "gif" { 40 } else { 60 };
        for bx in &boxes {
            let [x1, y1, y2] = [
                bx.bbox[0] * scale.0,
                bx.bbox[1] * scale.1 + TITLE,
                bx.bbox[3] * scale.1 + TITLE,
            ];
            if bx.gt && bx.colour_position.is_some() {
                // The red, solid outline 3 px outside the box: its left edge, whole.
                let red = narration::hex_rgb(narration::GT_RED).context("red")?;
                let share =
                    pic.share_near((x1 - 3.0, y1 + 2.0), (x1 - 3.0, y2 - 2.0), red, tolerance);
                ensure!(
                    share >= 0.6,
                    "{format}: the GT outline of track {} is missing ({share:.2} of its left edge is red)",
                    bx.track
                );
            }
            if bx.pred {
                // The green, dashed outline 6 px outside: its left edge, in dashes.
                let green = narration::hex_rgb(narration::PRED_GREEN).context("green")?;
                let share =
                    pic.share_near((x1 - 6.0, y1 - 4.0), (x1 - 6.0, y2 + 4.0), green, tolerance);
                ensure!(
                    share >= 0.3,
                    "{format}: the pred outline of track {} is missing ({share:.2} of its left edge is green)",
                    bx.track
                );
            }
        }
        // The bars: one per scored object, in its track's colour, where the layout puts them.
        let bottom = TITLE + frame_h - 34.0;
        let slot = (CHART_RIGHT - CHART_LEFT) / w.scores.len().max(1) as f32;
        let ids: Vec<_> = d.tracks.iter().map(|t| t.id).collect();
        let mut bars = 0;
        for (i, s) in w
            .scores
            .iter()
            .enumerate()
            .filter(|(_, s)| s.p_go_removed >= 0.1)
        {
            let position = ids
                .iter()
                .position(|&t| t == s.track)
                .context("a scored track")?;
            let x = CHART_LEFT + (i as f32 + 0.5) * slot;
            let top = bottom - s.p_go_removed * (bottom - CHART_TOP);
            let share = pic.share_near(
                (x, bottom - 3.0),
                (x, top + 3.0 + 0.1 * (bottom - top)),
                narration::track_rgb(position),
                tolerance,
            );
            ensure!(
                share >= 0.7,
                "{format}: the bar of track {} (P(go) {:.2}) is missing ({share:.2} of its column is its colour)",
                s.track,
                s.p_go_removed
            );
            bars += 1;
        }
        ensure!(bars > 0, "{format}: no bar was checked");
        // The Go line: black across the plot at the factual P(go).
        let go_y = bottom - w.factual_p_go.clamp(0.0, 1.0) * (bottom - CHART_TOP);
        let share = pic.share_near(
            (CHART_LEFT + 4.0, go_y),
            (CHART_RIGHT - 4.0, go_y),
            [0, 0, 0],
            tolerance,
        );
        ensure!(
            share >= 0.8,
            "{format}: the Go line is missing ({share:.2} of it is black)"
        );
        eprintln!(
            "e2e export: {} {format}: {} bytes, {width}×{height}, {frames} frames; first frame at {}",
            d.clip,
            bytes.len(),
            png.display()
        );
    }
    // The presenter with its saved exports, at every viewport.
    for (vw, vh) in VIEWPORTS {
        b.set_viewport(vw, vh).await?;
        tokio::time::sleep(Duration::from_millis(300)).await;
        b.screenshot(&format!("export/presenter-{vw}x{vh}")).await?;
    }
    b.close().await
}
