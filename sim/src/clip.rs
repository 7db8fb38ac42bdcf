//! One clip, end to end: propose a scenario, simulate the ego, cut the clip around the
//! go→stop change, compute counterfactuals, check everything against the scenario's intent,
//! render. A proposal whose simulated outcome disagrees with its intent (the ego did not
//! react, reacted to something else, the cause was never visible, …) is redrawn from the same
//! seeded stream, a bounded number of times, so no clip is ever mislabelled.

use causeway_core::{
    BevAgent, Cause, Clip, ClipId, Counterfactual, Detections, EgoState, Frame, FrameRange,
    Scenario, Track, TrackBox, TrackId,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::camera::{CameraModel, MountPose};
use crate::config::SimConfig;
use crate::counterfactual::{FrameSeries, Resimulator};
use crate::ego::{self, Binding, EgoRun};
use crate::occlusion::{self, AgentView};
use crate::render::{self, Scene};
use crate::scenario::{self, Intent, Spec};

/// Proposals tried per clip before giving up with an error.
pub const MAX_ATTEMPTS: u32 = 60;
/// A track is present in a frame when at least this share of it is visible…
pub const MIN_VISIBILITY: f32 = 0.25;
/// …and its box is at least this tall and wide (pixels at 180 px of image height; the limits
/// scale with the resolution, see [`min_box`]).
pub const MIN_BOX_H: f32 = 4.0;
pub const MIN_BOX_W: f32 = 2.0;

/// The smallest present box, `(w, h)` pixels, for an image `height` pixels tall.
pub fn min_box(height: u32) -> (f32, f32) {
    let s = height as f32 / 180.0;
    (MIN_BOX_W * s, MIN_BOX_H * s)
}

/// Time grid shared by all clips of a configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    pub dt: f64,
    pub steps_per_frame: usize,
    pub episode_steps: usize,
    /// Trajectory samples per agent (episode plus the planner's look-ahead).
    pub trajectory_steps: usize,
    pub frames: usize,
}

impl Timing {
    pub fn new(cfg: &SimConfig) -> Self {
        let c = &cfg.clip;
        let steps_per_frame = ((1.0 / (c.fps * c.sim_dt_s)).round() as usize).max(1);
        let dt = 1.0 / (c.fps * steps_per_frame as f64);
        let episode_steps = (c.episode_s / dt).ceil() as usize;
        let look_ahead = ((cfg.ego.yield_horizon_s + 10.0) / dt).ceil() as usize;
        Self {
            dt,
            steps_per_frame,
            episode_steps,
            trajectory_steps: episode_steps + look_ahead,
            frames: c.frames as usize,
        }
    }
}

/// Everything produced for one clip.
#[derive(Debug, Clone)]
pub struct ClipOutput {
    pub clip: Clip,
    /// JPEG bytes per frame.
    pub jpegs: Vec<Vec<u8>>,
    pub detections: Option<Detections>,
    pub preview_png: Option<Vec<u8>>,
    pub attempts: u32,
    /// The ego's cause acted through another agent reacting to it (the chain scenario).
    pub chain: bool,
}

#[derive(Debug, Clone, Copy, Default)]
pub struct ClipOptions {
    pub detections: bool,
    pub preview: bool,
}

/// The RNG of clip `index`: independent of every other clip, so clips can be generated in any
/// order (in parallel) with identical results.
pub fn clip_rng(seed: u64, index: usize, purpose: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ purpose.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    rng.set_stream(index as u64);
    rng
}

pub fn clip_id(index: usize) -> ClipId {
    // Always valid: ASCII letters, digits and '-'.
    ClipId::parse(format!("clip-{index:05}")).unwrap_or_else(|_| unreachable!("clip ids are ASCII"))
}

/// A simulated, checked, not yet rendered clip.
#[derive(Debug)]
pub struct Accepted {
    pub spec: Spec,
    pub run: EgoRun,
    pub frame_steps: Vec<usize>,
    pub window: Option<FrameRange>,
    pub factual: FrameSeries,
    /// (removed agent indices, series) for every agent, then the group if any.
    pub counterfactuals: Vec<(Vec<usize>, FrameSeries, bool)>,
    pub scenes: Vec<Scene>,
    pub views: Vec<Vec<AgentView>>,
}

fn present(v: &AgentView, min: (f32, f32)) -> bool {
    v.visibility >= MIN_VISIBILITY
        && v.bbox[3] - v.bbox[1] >= min.1
        && v.bbox[2] - v.bbox[0] >= min.0
}

fn pose_at(run: &EgoRun, k: usize) -> MountPose {
    let s = run.steps.get(k).or(run.steps.last());
    s.map_or(
        MountPose {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
        },
        |s| MountPose {
            x: s.x,
            y: s.y,
            heading: s.heading,
        },
    )
}

/// Tries one proposal; `None` when it must be redrawn.
pub fn try_accept(
    spec: Spec,
    timing: &Timing,
    cfg: &SimConfig,
    cam: &CameraModel,
    rng: &mut ChaCha8Rng,
) -> Result<Accepted, &'static str> {
    let n = timing.frames;
    let spf = timing.steps_per_frame;
    let span = (n - 1) * spf;
    let none = vec![false; spec.agents.len()];
    let mut spec = spec;
    let run = ego::simulate(
        &spec.world,
        &spec.agents,
        &none,
        &spec.ego,
        timing.dt,
        timing.episode_steps,
    );
    // Reactive agents: what they did in the factual run is what is drawn and recorded (the
    // planner reads only their start pose, so re-simulations are unaffected).
    for (a, r) in spec.agents.iter_mut().zip(&run.realised) {
        if let Some(tr) = r {
            a.trajectory = tr.clone();
        }
    }
    let last_start = timing
        .episode_steps
        .checked_sub(span + 1)
        .ok_or("episode shorter than a clip")?;

    let (start, onset_frame) = if spec.intent == Intent::Go {
        let mut found = None;
        for _ in 0..8 {
            let s0 = rng.random_range(0..=last_start);
            if run.steps[s0..=s0 + span].iter().all(|s| !s.reacting) {
                found = Some(s0);
                break;
            }
        }
        (found.ok_or("go: no reaction-free stretch")?, None)
    } else {
        let k_on = run
            .steps
            .iter()
            .position(|s| s.reacting)
            .ok_or("the ego never reacted")?;
        let binding = run.steps[k_on].binding;
        // The ego may first brake for an agent that is itself reacting to the cause (the
        // chain: a lead stopping for a walker); the counterfactuals then prove which is which.
        let through = |i: usize, j: usize| i == j || spec.agents[j].reaction.watches() == Some(i);
        let matches = match (&spec.intent, binding) {
            (Intent::Object(i), Binding::Agent(j)) => through(*i, j),
            (Intent::Group(g), Binding::Agent(j)) => g.contains(&j),
            // A queue's lead may bind first; the counterfactuals prove the light is the cause.
            (Intent::Control(_), _) => true,
            _ => false,
        };
        if !matches {
            return Err("the ego first reacted to something else");
        }
        let f_on = rng.random_range(cfg.clip.onset_frame_min..=cfg.clip.onset_frame_max) as usize;
        let r = rng.random_range(0..spf);
        let s0 = (k_on + r)
            .checked_sub(f_on * spf)
            .ok_or("reaction too early")?;
        if s0 > last_start {
            return Err("reaction too late");
        }
        (s0, Some(f_on))
    };
    let frame_steps: Vec<usize> = (0..n).map(|i| start + i * spf).collect();
    let factual = FrameSeries::from_run(&run, &frame_steps);
    let window = match onset_frame {
        None => None,
        Some(f_on) => {
            let stops = factual.behaviour[f_on..]
                .iter()
                .take_while(|b| **b == causeway_core::Behaviour::Stop)
                .count();
            if stops < 3 {
                return Err("fewer than 3 stop frames after the change");
            }
            Some(FrameRange {
                start: f_on as u32,
                end: (f_on + stops - 1) as u32,
            })
        }
    };
    let (w0, w1) = window.map_or((0, n as u32 - 1), |w| (w.start, w.end));

    // Counterfactuals, for every agent (the checks need them all; only tracks are written).
    let resim = Resimulator {
        world: &spec.world,
        agents: &spec.agents,
        params: &spec.ego,
        dt: timing.dt,
        steps: timing.episode_steps,
        factual: &run,
    };
    let mut counterfactuals = Vec::with_capacity(spec.agents.len() + 1);
    let mut risk = Vec::new();
    for i in 0..spec.agents.len() {
        let cf = FrameSeries::from_run(&resim.without(&[i]), &frame_steps);
        let still = cf.stops_within(w0, w1);
        if window.is_some() && !still {
            risk.push(i);
        }
        counterfactuals.push((vec![i], cf, still));
    }
    let ok = match &spec.intent {
        Intent::Go => counterfactuals.iter().all(|c| !c.2),
        Intent::Object(i) => risk == [*i],
        Intent::Control(_) => risk.is_empty(),
        Intent::Group(g) => {
            let cf = FrameSeries::from_run(&resim.without(g), &frame_steps);
            let still = cf.stops_within(w0, w1);
            counterfactuals.push((g.clone(), cf, still));
            // Minimal: every member alone still stops the ego (no member is unneeded).
            let minimal = g.len() <= 2
                || g.iter().all(|&m| {
                    let others: Vec<usize> = g.iter().copied().filter(|&o| o != m).collect();
                    FrameSeries::from_run(&resim.without(&others), &frame_steps)
                        .stops_within(w0, w1)
                });
            risk.is_empty() && !still && minimal
        }
    };
    if !ok {
        return Err("counterfactual risk set differs from the intent");
    }

    // Layout every frame; the cause must be visible in the labelled window.
    let mut scenes = Vec::with_capacity(n);
    let mut views = Vec::with_capacity(n);
    for &k in &frame_steps {
        let scene = render::build_scene(
            cam,
            pose_at(&run, k),
            &spec.world,
            &spec.agents,
            k,
            k as f64 * timing.dt,
            &spec.lighting,
        );
        views.push(occlusion::agent_views(&scene));
        scenes.push(scene);
    }
    if let Some(w) = window {
        let frames: Vec<usize> = (w.start as usize..=w.end as usize).collect();
        let seen_in = |c: usize, frames: &[usize]| {
            frames
                .iter()
                .filter(|&&f| {
                    views[f]
                        .iter()
                        .any(|v| v.agent == c && present(v, min_box(cam.height)))
                })
                .count()
        };
        let visible = match &spec.intent {
            // A single cause must be seen in at least half the window.
            Intent::Object(c) => seen_in(*c, &frames) >= frames.len().div_ceil(2).max(2),
            // Group members hide each other: every member must be a track, at least two must
            // be seen in the window.
            Intent::Group(g) => {
                let all: Vec<usize> = (0..n).collect();
                g.iter().all(|&c| seen_in(c, &all) > 0)
                    && g.iter().filter(|&&c| seen_in(c, &frames) > 0).count() >= 2
            }
            _ => true,
        };
        if !visible {
            return Err("a cause is not visible enough in the labelled window");
        }
    }
    Ok(Accepted {
        spec,
        run,
        frame_steps,
        window,
        factual,
        counterfactuals,
        scenes,
        views,
    })
}

fn r3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

fn r2f(v: f32) -> f32 {
    (v * 100.0).round() / 100.0
}

/// Simulates and checks clip `index` without rendering pixels (the label side only).
pub fn simulate_clip(
    cfg: &SimConfig,
    seed: u64,
    index: usize,
    scenario: Scenario,
) -> anyhow::Result<(Accepted, u32)> {
    // Under domain randomisation the clip has its own camera, noise and density.
    let cfg = &*cfg.for_clip(seed, index);
    let timing = Timing::new(cfg);
    let cam = CameraModel::from_config(&cfg.camera);
    let mut rng = clip_rng(seed, index, 0);
    for attempt in 1..=MAX_ATTEMPTS {
        let spec = scenario::build(scenario, cfg, &mut rng, timing.dt, timing.trajectory_steps);
        match try_accept(spec, &timing, cfg, &cam, &mut rng) {
            Ok(acc) => return Ok((acc, attempt)),
            Err(reason) => tracing::debug!(clip = index, attempt, reason, "proposal redrawn"),
        }
    }
    anyhow::bail!(
        "clip {index} ({}): no proposal out of {MAX_ATTEMPTS} produced the intended labels; \
         the configuration may make this scenario impossible (e.g. clip.onset_frame_* or ego speeds)",
        scenario.as_str()
    )
}

/// Clip `index` as its `clip.json` record (tracks with their boxes, labels, counterfactuals),
/// without painting a pixel: what a boxes-only method reads, at a fraction of the cost.
pub fn label_clip(
    cfg: &SimConfig,
    seed: u64,
    index: usize,
    scenario: Scenario,
) -> anyhow::Result<(Clip, Accepted, u32)> {
    // Derived once here; the derived config has no ranges, so simulate_clip's own
    // derivation borrows it unchanged.
    let cfg = &*cfg.for_clip(seed, index);
    let (acc, attempts) = simulate_clip(cfg, seed, index, scenario)?;
    let clip = clip_record(cfg, index, scenario, &acc);
    Ok((clip, acc, attempts))
}

/// Generates clip `index` of a data set: labels, counterfactuals, rendered JPEG frames.
pub fn generate_clip(
    cfg: &SimConfig,
    seed: u64,
    index: usize,
    scenario: Scenario,
    opts: ClipOptions,
) -> anyhow::Result<ClipOutput> {
    let cfg = &*cfg.for_clip(seed, index);
    let (clip, acc, attempts) = label_clip(cfg, seed, index, scenario)?;
    let timing = Timing::new(cfg);
    let spec = &acc.spec;
    let n = timing.frames;

    let mut jpegs = Vec::with_capacity(n);
    let mut rgbs = Vec::with_capacity(if opts.preview { n } else { 0 });
    for (f, scene) in acc.scenes.iter().enumerate() {
        let rgb = render::paint(scene, &spec.lighting, f as u64);
        jpegs.push(render::encode_jpeg(
            &rgb,
            scene.width,
            scene.height,
            cfg.camera.jpeg_quality,
        )?);
        if opts.preview {
            rgbs.push(rgb);
        }
    }
    let detections = opts.detections.then(|| {
        crate::detections::detect(
            &clip,
            &cfg.detections,
            cfg.camera.width,
            cfg.camera.height,
            &mut clip_rng(seed, index, 1),
        )
    });
    let preview_png = if opts.preview {
        Some(crate::preview::contact_sheet(&clip, &rgbs, &acc, cfg)?)
    } else {
        None
    };
    let chain = match spec.intent {
        Intent::Object(c) => spec.agents.iter().any(|a| a.reaction.watches() == Some(c)),
        _ => false,
    };
    Ok(ClipOutput {
        clip,
        jpegs,
        detections,
        preview_png,
        attempts,
        chain,
    })
}

/// The `clip.json` record of an accepted simulation.
fn clip_record(cfg: &SimConfig, index: usize, scenario: Scenario, acc: &Accepted) -> Clip {
    let id = clip_id(index);
    let spec = &acc.spec;
    let mut tracks: Vec<Track> = Vec::new();
    for (ai, agent) in spec.agents.iter().enumerate() {
        let boxes: Vec<TrackBox> = acc
            .views
            .iter()
            .enumerate()
            .filter_map(|(f, vs)| {
                vs.iter()
                    .find(|v| v.agent == ai && present(v, min_box(cfg.camera.height)))
                    .map(|v| TrackBox {
                        frame: f as u32,
                        bbox: v.bbox.map(r2f),
                        visibility: r2f(v.visibility),
                        score: None,
                    })
            })
            .collect();
        if !boxes.is_empty() {
            tracks.push(Track {
                id: agent.id,
                category: agent.category(),
                boxes,
            });
        }
    }
    let is_track = |ai: usize| tracks.iter().any(|t| t.id == spec.agents[ai].id);
    let ids = |v: &[usize]| -> Vec<TrackId> {
        let mut ids: Vec<TrackId> = v.iter().map(|&i| spec.agents[i].id).collect();
        ids.sort();
        ids
    };
    let counterfactuals: Vec<Counterfactual> = acc
        .counterfactuals
        .iter()
        .filter(|(removed, _, _)| removed.len() > 1 || removed.iter().all(|&i| is_track(i)))
        .map(|(removed, series, still)| Counterfactual {
            removed: ids(removed),
            ego_still_stops: *still,
            behaviour: series.behaviour.clone(),
            speed_mps: series.speed.iter().map(|v| r3(*v)).collect(),
        })
        .collect();
    let (cause, risk_objects) = match &spec.intent {
        Intent::Go => (Cause::None, Vec::new()),
        Intent::Object(i) => (Cause::Object, ids(&[*i])),
        Intent::Group(g) => (Cause::Object, ids(g)),
        Intent::Control(c) => (*c, Vec::new()),
    };
    let frames: Vec<Frame> = acc
        .frame_steps
        .iter()
        .enumerate()
        .map(|(f, &k)| {
            let s = acc.run.steps[k];
            Frame {
                index: f as u32,
                timestamp_s: r3(f as f64 / cfg.clip.fps),
                image: causeway_core::io::frame_file_name(f as u32, "jpg"),
                ego: Some(EgoState {
                    speed_mps: r3(s.speed),
                    yaw_rate_rps: r3(s.yaw_rate),
                    x_m: r3(s.x),
                    y_m: r3(s.y),
                    heading_rad: r3(s.heading),
                }),
                behaviour: Some(acc.factual.behaviour[f]),
                bev: spec
                    .agents
                    .iter()
                    .map(|a| {
                        let p = a.trajectory.at(k);
                        BevAgent {
                            id: a.id,
                            category: a.category(),
                            x_m: r3(p.x),
                            y_m: r3(p.y),
                            heading_rad: r3(p.heading),
                            speed_mps: r3(p.speed),
                            length_m: r3(a.length),
                            width_m: r3(a.width),
                            height_m: r3(a.height),
                        }
                    })
                    .collect(),
            }
        })
        .collect();
    Clip {
        id,
        scenario,
        cause: Some(cause),
        labelled_window: acc.window,
        risk_objects,
        frames,
        tracks,
        counterfactuals,
        ground_truth: None,
    }
}
