//! One clip: the frame player with its boxes, the paper's Fig. 5 risk chart, what-if removals,
//! the timeline and the label panel, all keyed on the frame index.
//!
//! Why it is shaped so: one [`ClipState`] (a bundle of `Copy` signals) is created when the
//! clip's detail arrives and handed to every panel, so the frame, the hovered object, the
//! removal set and the label are each one signal that every panel reads — hovering a bar
//! highlights its box because both read `hover`. The detail itself never changes while the
//! view is open (a new model or operator reloads the view).
//!
//! Truth first (issue 25): the view shows the clip's verdict and margin as the server judged
//! them (`ClipResults::judgement`, the clip list's rule, which skips windows where the labelled
//! cause is not visible as the evaluation table does), each with a one-line reason; the judged
//! frame is marked and named on the scrubber; a ground-truth object outside the shown frame is
//! named with the frames where it is visible; and the track sidebar ([`tracks`]) lists every
//! object with its one fixed key, colour and number for the whole clip.

mod compare; // model A against model B (issue 26, H)
mod flip_lane;
pub mod keys;
pub mod label;
mod player;
mod risk_chart;
mod timeline;
mod tracking;
pub mod tracks;
mod whatif;

use causeway_core::TrackId;
use causeway_core::api::{ClipDetail, ClipKey, ClipList, TrackInfo, WindowScores};
use causeway_core::dataset::FrameRange;
use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;
use crate::format::{colour_in_clip, wire, words};
use crate::route;
use crate::session::session;

pub use risk_chart::RiskChart;
pub use tracking::tracker_name;
pub use whatif::WhatIf;

/// Everything the clip's panels share.
#[derive(Debug, Clone, Copy)]
pub struct ClipState {
    pub detail: StoredValue<ClipDetail>,
    pub frame: RwSignal<u32>,
    pub playing: RwSignal<bool>,
    pub speed: RwSignal<f64>,
    pub hover: RwSignal<Option<TrackId>>,
    /// The what-if removal set (sorted).
    pub removed: RwSignal<Vec<TrackId>>,
    pub whatif: RwSignal<WhatIf>,
    pub tried: RwSignal<Vec<whatif::Tried>>,
    /// The window whose numbers the chart shows: the one ending at the current frame.
    pub window: Memo<Option<WindowScores>>,
    pub label: label::LabelCtl,
    pub loaded: RwSignal<u32>,
    pub can_review: bool,
    /// A tracker made the shown tracks and the ground truth has its own (two id spaces, see
    /// [`tracking`]).
    pub tracked: bool,
    /// Draw every ground-truth track's box over the shown ones (tracked clips; key G).
    pub show_gt: RwSignal<bool>,
}

impl ClipState {
    /// A read-only state that rests on one frame, for a view that shows the clip's panels
    /// without playing or labelling it (the presenter reuses the risk chart with it).
    pub fn still(d: ClipDetail, frame: u32) -> ClipState {
        let windows = d
            .results
            .as_ref()
            .map(|r| r.windows.clone())
            .unwrap_or_default();
        let label = label::LabelCtl::new(&d);
        let tracked = d.ground_truth.tracks.is_some();
        let frame = RwSignal::new(frame);
        ClipState {
            detail: StoredValue::new(d),
            frame,
            playing: RwSignal::new(false),
            speed: RwSignal::new(1.0),
            hover: RwSignal::new(None),
            removed: RwSignal::new(Vec::new()),
            whatif: RwSignal::new(WhatIf::Off),
            tried: RwSignal::new(Vec::new()),
            window: Memo::new(move |_| window_at(&windows, frame.get())),
            label,
            loaded: RwSignal::new(0),
            can_review: false,
            tracked,
            show_gt: RwSignal::new(false),
        }
    }
    pub fn frame_count(&self) -> u32 {
        self.detail.with_value(|d| d.frames.len() as u32)
    }
    pub fn threshold(&self) -> f32 {
        self.detail.with_value(|d| {
            d.results
                .as_ref()
                .map(|r| r.threshold)
                .unwrap_or(causeway_core::decision::DEFAULT_THRESHOLD)
        })
    }
    /// The object's one colour for the whole clip (by its place in the clip's track list).
    pub fn colour(&self, track: TrackId) -> String {
        self.detail
            .with_value(|d| colour_in_clip(d.tracks.iter().map(|t| t.id), track))
    }
    /// The object's one key for the whole clip (the user's key map, `object-N` by its place in
    /// the track list), if it has one. Tracked: a hint that reads it follows a remap.
    pub fn key_of(&self, track: TrackId) -> Option<crate::settings::KeyName> {
        let position = self
            .detail
            .with_value(|d| d.tracks.iter().position(|t| t.id == track))?;
        crate::settings::keymap_tracked()
            .object_key(position)
            .map(|k| crate::settings::KeyName(k.to_owned()))
    }
    /// The object at this place of the clip's track list (what an object key selects).
    pub fn track_at(&self, position: usize) -> Option<TrackId> {
        self.detail
            .with_value(|d| d.tracks.get(position).map(|t| t.id))
    }
    pub fn category(&self, track: TrackId) -> Option<causeway_core::Category> {
        self.detail
            .with_value(|d| d.tracks.iter().find(|t| t.id == track).map(|t| t.category))
    }
    /// "pedestrian 3", for hovers and lists; "pedestrian #3" when a tracker made the tracks
    /// (a tracker's id, never to be read as the ground truth's track 3).
    pub fn track_name(&self, track: TrackId) -> String {
        let hash = if self.tracked { "#" } else { "" };
        match self.category(track) {
            Some(c) => format!("{} {hash}{track}", crate::format::category(c)),
            None => format!("object {hash}{track}"),
        }
    }
    /// The number printed for a track: "9", or "#9" for a tracker's id.
    pub fn track_number(&self, track: TrackId) -> String {
        if self.tracked {
            format!("#{track}")
        } else {
            track.to_string()
        }
    }
    /// Is the label in effect the data set's own, untouched by a reviewer? On a tracked clip
    /// its risk objects are then drawn from the ground truth's own boxes, not the shown
    /// tracks'.
    pub fn dataset_label_in_effect(&self) -> bool {
        self.label
            .status
            .with(|st| *st == label::LabelStatus::Unreviewed)
    }
    /// The objects of the current window in the one order every panel shares (see
    /// [`window_objects`]); reactive on the window.
    pub fn objects(&self) -> Vec<TrackId> {
        self.window.with(|w| self.objects_of(w.as_ref()))
    }
    /// The same, read without subscribing (for key handlers).
    pub fn window_tracks(&self) -> Vec<TrackId> {
        self.window.with_untracked(|w| self.objects_of(w.as_ref()))
    }
    fn objects_of(&self, w: Option<&WindowScores>) -> Vec<TrackId> {
        w.map(|w| self.detail.with_value(|d| window_objects(&d.tracks, w)))
            .unwrap_or_default()
    }
    pub fn toggle_removed(&self, track: TrackId) {
        self.removed.update(|r| {
            if let Some(i) = r.iter().position(|t| *t == track) {
                r.remove(i);
            } else {
                r.push(track);
                r.sort();
            }
        });
    }
}

/// The objects of window `w`, in the one order the chart's slots, the number keys, the label
/// chips and the what-if list share: the objects the server scored, in its order, then the
/// objects of the window's last frame it did not score, by track number.
///
/// Why not the scores alone: the pixel-attention baseline's causality test removes only the
/// objects its attention covers, so its windows have objects without a score. A reviewer must
/// still be able to label them, and remove them in a what-if; and appending them keeps the
/// keys of the scored objects what they are for every other model.
pub fn window_objects(tracks: &[TrackInfo], w: &WindowScores) -> Vec<TrackId> {
    let mut objects: Vec<TrackId> = w.scores.iter().map(|s| s.track).collect();
    let end = w.window.end_frame;
    let mut untested: Vec<TrackId> = tracks
        .iter()
        .filter(|t| t.boxes.iter().any(|b| b.frame == end))
        .map(|t| t.id)
        .filter(|id| !objects.contains(id))
        .collect();
    untested.sort();
    objects.extend(untested);
    objects
}

/// The window the chart shows at `frame`: the one ending there, else the nearest earlier one,
/// else the first.
pub fn window_at(windows: &[WindowScores], frame: u32) -> Option<WindowScores> {
    causeway_core::decision::window_for_frame(windows, |w| w.window.end_frame, frame).cloned()
}

/// The frame a clip is judged at, by the same rule as the server's list
/// ([`causeway_core::decision::judged_frame`]), in the window in effect when the clip was
/// loaded: a reviewer's, else the data set's.
pub fn judged_frame(d: &ClipDetail) -> u32 {
    let window = match &d.label {
        Some(l) => label::effective_window(&l.state, true, d.labelled_window),
        None => d.labelled_window,
    };
    judged_frame_in(d, window)
}

/// The frame the clip's verdict reads: the server's judgement (the clip list's rule, which
/// skips windows where the labelled cause is not visible, as the evaluation table does), else
/// the labelled window's judged frame ([`judged_frame`]).
pub fn verdict_frame(d: &ClipDetail) -> u32 {
    match &d.results {
        Some(r) if r.judgement != causeway_core::api::ClipJudgement::default() => r.judgement.frame,
        _ => judged_frame(d),
    }
}

/// The judged frame if `window` were the one in effect (the reviewer is moving it). Frames the
/// data set has no go/stop for (footage) count as unknown, never as `go` or `stop`.
pub fn judged_frame_in(d: &ClipDetail, window: Option<FrameRange>) -> u32 {
    causeway_core::decision::judged_frame(window, d.frames.len(), |f| {
        d.frames.get(f as usize).and_then(|fr| fr.behaviour)
    })
}

/// `?model=&operator=` of the current URL, to carry to another clip or page.
pub fn carried_query(pairs: &[(String, String)]) -> String {
    let kept: Vec<(String, String)> = pairs
        .iter()
        .filter(|(k, _)| {
            // `model_b`: the model compared with (issue 26, H), kept by J / K too.
            k == "model" || k == "operator" || k == "model_b" || k == crate::session::FILTER_KEY
        })
        .cloned()
        .collect();
    route::encode_query(&kept)
}

fn with_query(path: String, q: &str) -> String {
    if q.is_empty() {
        path
    } else {
        format!("{path}?{q}")
    }
}

#[component]
pub fn ClipView(id: ClipKey) -> impl IntoView {
    let loc = route::location();
    let which = Memo::new(move |_| carried_query(&loc.pairs()));
    let detail = RwSignal::new(None::<Result<ClipDetail, api::ApiError>>);
    Effect::new(move |_| {
        let q = which.get();
        detail.set(None);
        spawn_local(async move {
            let got = api::get::<ClipDetail>(&with_query(format!("/api/clips/{id}"), &q)).await;
            // An old integer URL becomes the clip's named one (issue 25; see `route`).
            if let Ok(d) = &got {
                route::show_clip_name(d.id, &d.dataset, &d.clip);
            }
            detail.set(Some(got));
        });
    });
    view! {
        <section class="clip-view">
            {move || match detail.get() {
                None => view! { <p class="loading">"Loading the clip (scoring it first if no model has yet — a few seconds)…"</p> }.into_any(),
                Some(Err(e)) => view! { <p class="error">{e.message}" "<a href="/clips">"Back to the clips."</a></p> }.into_any(),
                Some(Ok(d)) => view! { <ClipLoaded d=d /> }.into_any(),
            }}
        </section>
    }
}

#[component]
fn ClipLoaded(d: ClipDetail) -> impl IntoView {
    let session = session();
    let loc = route::location();
    let id = d.id;
    let pairs = loc.pairs_untracked();
    // A clip nobody has said anything about opens at its first frame, to be watched from the
    // start; any other at the frame it is judged at.
    let unmarked =
        d.ground_truth.cause.is_none() && d.label.is_none() && d.labelled_window.is_none();
    // `?frame=` counts from 1, as the screen does ("frame 7 / 12").
    let start = route::get(&pairs, "frame")
        .and_then(|f| f.parse::<u32>().ok())
        .and_then(|f| f.checked_sub(1))
        .filter(|f| (*f as usize) < d.frames.len())
        .unwrap_or_else(|| if unmarked { 0 } else { verdict_frame(&d) });
    let windows = d
        .results
        .as_ref()
        .map(|r| r.windows.clone())
        .unwrap_or_default();
    let label = label::LabelCtl::new(&d);
    let tracked = d.ground_truth.tracks.is_some();
    let detail = StoredValue::new(d);
    let frame = RwSignal::new(start);
    let s = ClipState {
        detail,
        frame,
        playing: RwSignal::new(false),
        speed: RwSignal::new(1.0),
        hover: RwSignal::new(None),
        removed: RwSignal::new(Vec::new()),
        whatif: RwSignal::new(WhatIf::Off),
        tried: RwSignal::new(Vec::new()),
        window: Memo::new(move |_| window_at(&windows, frame.get())),
        label,
        loaded: RwSignal::new(0),
        can_review: session.can_review(),
        tracked,
        show_gt: RwSignal::new(tracked && route::get(&pairs, "gt") == Some("1")),
    };
    whatif::run(s);
    // The frame in the URL, whenever the player rests.
    Effect::new(move |_| {
        let f = s.frame.get();
        if !s.playing.get() {
            route::replace_query(&route::with(
                &route::location().pairs_untracked(),
                "frame",
                &(f + 1).to_string(),
            ));
        }
    });
    // The ground-truth overlay in the URL too (a view to share), only while it is on.
    Effect::new(move |_| {
        let on = s.show_gt.get();
        let pairs = route::location().pairs_untracked();
        if on != (route::get(&pairs, "gt") == Some("1")) {
            route::replace_query(&route::with(&pairs, "gt", if on { "1" } else { "" }));
        }
    });
    // J / K: the clip list of the current filter.
    // Each with its name, so J / K go to the named URL (and open it without resolving it).
    let neighbours = RwSignal::new(Vec::<(ClipKey, String, causeway_core::ClipId)>::new());
    let filter = session.last_filter.get_untracked();
    spawn_local(async move {
        let sep = if filter.is_empty() { "" } else { "&" };
        if let Ok(list) = api::get::<ClipList>(&format!("/api/clips?{filter}{sep}limit=1000")).await
        {
            for i in &list.items {
                route::remember_clip(i.id, &i.dataset, &i.clip);
            }
            neighbours.set(
                list.items
                    .into_iter()
                    .map(|i| (i.id, i.dataset, i.clip))
                    .collect(),
            );
        }
    });
    let go_to = move |delta: i32| {
        let ids = neighbours.get_untracked();
        let Some(pos) = ids.iter().position(|(k, _, _)| *k == id) else {
            return;
        };
        let next = pos as i64 + delta as i64;
        if next >= 0 && (next as usize) < ids.len() {
            let q = carried_query(&route::location().pairs_untracked());
            let (key, dataset, clip) = &ids[next as usize];
            route::navigate(&with_query(route::clip_path(*key, dataset, clip), &q));
        }
    };
    let handle = window_event_listener(leptos::ev::keydown, move |ev| {
        if session.help_open.get_untracked() {
            return;
        }
        if keys::handle(s, &ev, go_to) {
            ev.prevent_default();
        }
    });
    let space_up = window_event_listener(leptos::ev::keyup, move |ev| keys::swallow_space_up(&ev));
    on_cleanup(move || {
        handle.remove();
        space_up.remove();
    });

    let position = move || {
        let ids = neighbours.get();
        match ids.iter().position(|(k, _, _)| *k == id) {
            Some(p) => format!("{} of {} in the filter", p + 1, ids.len()),
            None if ids.is_empty() => String::new(),
            None => "not in the current filter".into(),
        }
    };
    let back = move || {
        let f = session.last_filter.get();
        if f.is_empty() {
            "/clips".to_owned()
        } else {
            format!("/clips?{f}")
        }
    };
    let present_path = detail.with_value(|d| route::present_path(d.id, &d.dataset, &d.clip));
    let present = move || with_query(present_path.clone(), &carried_query(&loc.pairs()));
    let (title, meta) = detail.with_value(|d| {
        (
            d.clip.to_string(),
            format!(
                "{} · {} · {} · {} frames at {} fps",
                d.dataset,
                words(&wire(&d.scenario)),
                wire(&d.split),
                d.frames.len(),
                d.fps
            ),
        )
    });
    view! {
        <div class="clip-head">
            <a href=back>"← clips"</a>
            <h1>{title}</h1>
            <span class="meta">{meta}</span>
            <Show when=move || !s.label.has_truth()>
                <span class="badge needs-label" data-testid="needs-label-badge" title="the data set has no ground truth for this clip, and no reviewer has labelled it">
                    "no ground truth — needs a label"
                </span>
            </Show>
            <span class="spacer"></span>
            <ModelPicker s=s />
            <button title=move || format!("previous clip ({})", crate::settings::key_hint(causeway_core::keymap::Action::PreviousClip)) on:click=move |_| go_to(-1)>{move || format!("‹ {}", crate::settings::key_hint(causeway_core::keymap::Action::PreviousClip))}</button>
            <span class="meta">{position}</span>
            <button title=move || format!("next clip ({})", crate::settings::key_hint(causeway_core::keymap::Action::NextClip)) on:click=move |_| go_to(1)>{move || format!("{} ›", crate::settings::key_hint(causeway_core::keymap::Action::NextClip))}</button>
            <a class="button" href=present>"Present"</a>
        </div>
        {detail.with_value(|d| d.results.is_none()).then(|| view! {
            <p class="error">"No results for this model and operator on this clip, and the server could not compute them (is a model served?)."</p>
        })}
        <VerdictBar s=s />
        <div class="clip-main">
            // The timeline stacks under the player in its own column, so the chart column's
            // what-if and track list (tall on a clip with many objects) never push it below the
            // fold at 1280×720.
            <div class="cell-player">
                <player::FramePlayer s=s />
                <OutOfFrame s=s />
                <div class="cell-timeline"><timeline::Timeline s=s /></div>
            </div>
            <div class="cell-chart">
                <risk_chart::RiskChart s=s />
                <compare::ComparePanel s=s />
                <whatif::WhatIfPanel s=s />
                <tracks::TrackList s=s />
            </div>
            <div class="cell-label"><crate::queue::BlindBanner id=detail.with_value(|d| d.id) /><label::LabelPanel s=s /></div>
        </div>
    }
}

/// The clip's verdict and margin, each with its one-line reason (issue 25). The judgement is
/// the server's for the label as the clip was loaded; a label changed since says so.
#[component]
fn VerdictBar(s: ClipState) -> impl IntoView {
    let judged = s.detail.with_value(|d| {
        d.results.as_ref().map(|r| {
            let j = &r.judgement;
            let (kind, text) = crate::caption::verdict_sentence(
                d,
                j.verdict,
                j.labelled,
                j.predicted,
                j.frame,
            );
            let moved = (j.labelled && j.verdict.is_some() && j.frame != j.labelled_frame).then(|| {
                format!(
                    "The labelled window points at frame {}, where the labelled cause is not visible: as in the evaluation table, the verdict reads frame {} instead, the nearest where it is.",
                    j.labelled_frame + 1,
                    j.frame + 1
                )
            });
            (
                kind,
                text,
                crate::caption::margin_sentence(j.margin, causeway_core::api::LOW_MARGIN),
                moved,
                j.frame,
            )
        })
    });
    let Some((kind, text, margin, moved, frame)) = judged else {
        return view! {
            <div class="verdict-bar" data-testid="verdict" data-verdict="no-result">
                <span class="verdict-text">"No verdict: no results for this model on this clip."</span>
            </div>
        }
        .into_any();
    };
    let loaded = s.label.state.get_untracked();
    let changed = move || s.label.state.with(|l| *l != loaded);
    let go = move |_| {
        s.playing.set(false);
        s.frame.set(frame);
        label::give_focus_back();
    };
    view! {
        <div class="verdict-bar">
            <p class="verdict-line" data-testid="verdict" data-verdict=kind>
                <span class=format!("badge verdict {kind}")>{kind}</span>
                " "
                <button class="linkish" data-testid="verdict-frame" on:click=go>{format!("frame {} ›", frame + 1)}</button>
                " "
                <span class="verdict-text">{text}</span>
                <Show when=changed>
                    <span class="meta">" (judged against the label as the clip opened; reload to judge the changed label)"</span>
                </Show>
            </p>
            {moved.map(|m| view! { <p class="verdict-moved" data-testid="verdict-moved">{m}</p> })}
            <p class="verdict-margin" data-testid="margin">{margin}</p>
        </div>
    }
    .into_any()
}

/// The ground truth's risk objects that are not in the shown frame, each named with the frames
/// where it is visible ("pedestrian 2 is not in this frame — visible in frames 11–28").
#[component]
fn OutOfFrame(s: ClipState) -> impl IntoView {
    move || {
        let f = s.frame.get();
        let dataset_label = s.tracked && s.dataset_label_in_effect();
        let risk = s.label.state.with(|l| l.risk_objects.clone());
        let notes: Vec<String> = s.detail.with_value(|d| {
            // A tracked clip whose label is the data set's: its risk objects are the ground
            // truth's own tracks ("gt 3"), with their own boxes.
            let (ids, tracks, prefix): (Vec<TrackId>, &[TrackInfo], &str) =
                match &d.ground_truth.tracks {
                    Some(gt) if dataset_label => {
                        (d.ground_truth.risk_objects.clone(), gt.as_slice(), "gt ")
                    }
                    _ => (
                        risk.clone(),
                        d.tracks.as_slice(),
                        if s.tracked { "#" } else { "" },
                    ),
                };
            ids.iter()
                .filter_map(|id| {
                    let t = tracks.iter().find(|t| t.id == *id)?;
                    if t.boxes.iter().any(|b| b.frame == f) {
                        return None;
                    }
                    let name = format!("{} {prefix}{id}", crate::format::category(t.category));
                    Some(tracks::out_of_frame_sentence(
                        &crate::caption::capitalised(&name),
                        &tracks::track_runs(t),
                    ))
                })
                .collect()
        });
        (!notes.is_empty()).then(|| view! {
            <div class="out-of-frame">
                {notes.into_iter().map(|n| view! { <p class="note gt-note" data-testid="gt-out-of-frame">{n}</p> }).collect_view()}
            </div>
        })
    }
}

/// Model × operator of the numbers shown; another one reloads the clip. Each model says what
/// it was trained with beside its name (issue 28), from the server's model list.
#[component]
fn ModelPicker(s: ClipState) -> impl IntoView {
    let models = crate::supervision::model_list();
    let options: Vec<(String, String, String, String)> = s.detail.with_value(|d| {
        d.available
            .iter()
            .map(|(m, op)| {
                (
                    format!("{}|{}", m.name, op.as_str()),
                    m.name.clone(),
                    m.sha256.clone(),
                    op.as_str().to_owned(),
                )
            })
            .collect()
    });
    let shown_sha = s.detail.with_value(|d| {
        d.results
            .as_ref()
            .map(|r| r.provenance.model.sha256.clone())
            .unwrap_or_default()
    });
    // "name — simulator-supervised", once the list is in; the bare name until then.
    let named = move |name: &str, sha: &str| {
        models.with(|list| match crate::supervision::of_model(list, sha) {
            Some(supervision) => crate::supervision::option_label(name, &supervision),
            None => name.to_owned(),
        })
    };
    let current = s.detail.with_value(|d| {
        d.results
            .as_ref()
            .map(|r| {
                format!(
                    "{}|{}",
                    r.provenance.model.name,
                    r.provenance.operator.as_str()
                )
            })
            .unwrap_or_default()
    });
    if options.len() <= 1 {
        let (name, op) = current
            .split_once('|')
            .map(|(m, op)| (m.to_owned(), op.to_owned()))
            .unwrap_or_default();
        let label = move || {
            if name.is_empty() {
                String::new()
            } else {
                format!("{} · {op}", named(&name, &shown_sha))
            }
        };
        return view! { <span class="meta" data-testid="model">{label}</span> }.into_any();
    }
    view! {
        <select data-testid="model" on:change=move |ev| {
            let v = event_target_value(&ev);
            if let Some((m, op)) = v.split_once('|') {
                let pairs = route::with(&route::with(&route::location().pairs_untracked(), "model", m), "operator", op);
                route::navigate(&format!("{}?{}", route::location().path.get_untracked(), route::encode_query(&pairs)));
            }
        }>
            {options.into_iter().map(|(v, m, sha, op)| {
                let sel = v == current;
                view! { <option value=v selected=sel>{move || format!("{} · {op}", named(&m, &sha))}</option> }
            }).collect_view()}
        </select>
    }
    .into_any()
}

#[cfg(test)]
mod tests {
    use super::*;
    use causeway_core::Category;
    use causeway_core::dataset::TrackBox;
    use causeway_core::inference::{TrackScore, WindowRef};

    fn track(id: u32, frames: &[u32]) -> TrackInfo {
        TrackInfo {
            id: TrackId(id),
            category: Category::Pedestrian,
            boxes: frames
                .iter()
                .map(|&frame| TrackBox {
                    frame,
                    bbox: [0.0, 0.0, 10.0, 10.0],
                    visibility: 1.0,
                    score: None,
                })
                .collect(),
        }
    }

    fn window(end_frame: u32, scored: &[u32]) -> WindowScores {
        WindowScores {
            window: WindowRef { end_frame, len: 3 },
            factual_p_go: 0.2,
            scores: scored
                .iter()
                .map(|&t| TrackScore {
                    track: TrackId(t),
                    p_go_removed: 0.5,
                })
                .collect(),
            risk_object: None,
            abstaining_risk_object: None,
        }
    }

    #[test]
    fn objects_a_method_left_unscored_follow_the_scored_ones_so_every_panel_can_reach_them() {
        // Tracks 2, 9, 5 are in the last frame (frame 4); 7 left before it. The method scored
        // 9 and 2, in that order.
        let tracks = [
            track(2, &[2, 3, 4]),
            track(7, &[2, 3]),
            track(9, &[4]),
            track(5, &[3, 4]),
        ];
        let ids = |v: Vec<TrackId>| v.into_iter().map(|t| t.0).collect::<Vec<_>>();
        assert_eq!(ids(window_objects(&tracks, &window(4, &[9, 2]))), [9, 2, 5]);
        // A method that scores every object keeps exactly its order (the keys do not move).
        assert_eq!(
            ids(window_objects(&tracks, &window(4, &[5, 9, 2]))),
            [5, 9, 2]
        );
    }
}
