//! The label panel: who made the driver stop, in the reviewer's words, saved as you go.
//!
//! Why it is shaped so: every change saves at once (`PUT …/label` with the version it was
//! based on). Saves are serialised — a change made while one is in flight is sent after it,
//! with the new version — so a reviewer never conflicts with themselves. A 409 means someone
//! else saved first: the panel shows their label and the reviewer keeps theirs (overwriting
//! knowingly, with the other's version) or takes the other's.

use causeway_core::api::{
    ClipDetail, ClipKey, LabelCause, LabelChange, LabelSaved, LabelState, LabelUpdate, ReviewLabel,
    UndoRequest,
};
use causeway_core::{Cause, TrackId};
use leptos::prelude::*;
use leptos::task::spawn_local;

use super::ClipState;
use crate::api;
use crate::format::{wire, words};

#[derive(Debug, Clone, PartialEq)]
pub enum LabelStatus {
    /// Nothing saved by a reviewer: the data set's ground truth is shown.
    Unreviewed,
    Saving,
    Saved,
    Conflict,
    Failed(String),
}

#[derive(Debug, Clone, Copy)]
pub struct LabelCtl {
    pub state: RwSignal<LabelState>,
    pub version: RwSignal<u32>,
    pub saved: RwSignal<Option<ReviewLabel>>,
    pub status: RwSignal<LabelStatus>,
    pub conflict: RwSignal<Option<ReviewLabel>>,
    pub history: RwSignal<Option<Result<Vec<LabelChange>, String>>>,
    in_flight: StoredValue<bool>,
    dirty: StoredValue<bool>,
    clip: ClipKey,
}

/// The data set's ground truth as a label of the *shown* tracks: its risk objects themselves,
/// or on a tracked clip the shown tracks that stand for them at the judged frame
/// (`ground_truth.risk_tracks`) — never the ground truth's own ids, which name other tracks.
fn from_dataset(d: &ClipDetail) -> LabelState {
    let mut risk_objects = if d.ground_truth.tracks.is_some() {
        d.ground_truth.risk_tracks.clone()
    } else {
        d.ground_truth.risk_objects.clone()
    };
    risk_objects.sort();
    risk_objects.dedup();
    LabelState {
        risk_objects,
        cause: dataset_cause(d.ground_truth.cause),
        ambiguous: false,
        comment: String::new(),
    }
}

fn dataset_cause(cause: Cause) -> LabelCause {
    match cause {
        Cause::Object => LabelCause::Object,
        Cause::TrafficLight => LabelCause::TrafficLight,
        Cause::StopSign => LabelCause::StopSign,
        _ => LabelCause::None,
    }
}

impl LabelCtl {
    pub fn new(d: &ClipDetail) -> Self {
        let (state, version, status) = match &d.label {
            Some(l) => (l.state.clone(), l.version, LabelStatus::Saved),
            None => (from_dataset(d), 0, LabelStatus::Unreviewed),
        };
        LabelCtl {
            state: RwSignal::new(state),
            version: RwSignal::new(version),
            saved: RwSignal::new(d.label.clone()),
            status: RwSignal::new(status),
            conflict: RwSignal::new(None),
            history: RwSignal::new(None),
            in_flight: StoredValue::new(false),
            dirty: StoredValue::new(false),
            clip: d.id,
        }
    }

    fn edit(self, f: impl FnOnce(&mut LabelState)) {
        if self.conflict.get_untracked().is_some() {
            return; // resolve the conflict first
        }
        self.state.update(f);
        self.save();
    }

    /// A click on a box (or its number key): that object is the risk object; with Shift it is
    /// added to (or removed from) the set.
    pub fn set_risk(self, track: TrackId, add: bool) {
        self.edit(|s| {
            if add {
                if let Some(i) = s.risk_objects.iter().position(|t| *t == track) {
                    s.risk_objects.remove(i);
                } else {
                    s.risk_objects.push(track);
                    s.risk_objects.sort();
                }
            } else {
                s.risk_objects = vec![track];
            }
            s.cause = if s.risk_objects.is_empty() {
                LabelCause::None
            } else {
                LabelCause::Object
            };
        });
    }

    /// No object: a traffic light, a stop sign, something else, or nothing made it stop.
    pub fn set_cause(self, cause: LabelCause) {
        self.edit(|s| {
            s.risk_objects.clear();
            s.cause = cause;
        });
    }

    pub fn toggle_ambiguous(self) {
        self.edit(|s| s.ambiguous = !s.ambiguous);
    }

    pub fn set_comment(self, comment: String) {
        if self.state.with_untracked(|s| s.comment == comment) {
            return;
        }
        self.edit(|s| s.comment = comment);
    }

    fn save(self) {
        if self.in_flight.get_value() {
            self.dirty.set_value(true);
            return;
        }
        self.in_flight.set_value(true);
        self.status.set(LabelStatus::Saving);
        spawn_local(async move {
            loop {
                self.dirty.set_value(false);
                // After an await the view may be gone: read with try_, stop when it is.
                let (Some(s), Some(version)) = (
                    self.state.try_get_untracked(),
                    self.version.try_get_untracked(),
                ) else {
                    break;
                };
                let body = LabelUpdate {
                    risk_objects: s.risk_objects,
                    cause: s.cause,
                    ambiguous: s.ambiguous,
                    comment: s.comment,
                    version,
                };
                let url = format!("/api/clips/{}/label", self.clip);
                match api::send::<_, LabelSaved>(api::Method::Put, &url, &body).await {
                    Ok(saved) => self.accept(saved),
                    Err(e) if e.is_conflict() => {
                        self.conflict.set(e.current);
                        self.status.set(LabelStatus::Conflict);
                        break;
                    }
                    Err(e) => {
                        self.status.set(LabelStatus::Failed(e.message));
                        break;
                    }
                }
                if !self.dirty.try_get_value().unwrap_or(false) {
                    break;
                }
            }
            self.in_flight.set_value(false);
        });
    }

    fn accept(self, saved: LabelSaved) {
        self.version.set(saved.version);
        self.saved.set(Some(saved.label));
        self.status.set(LabelStatus::Saved);
        if self
            .history
            .try_with_untracked(|h| h.is_some())
            .unwrap_or(false)
        {
            self.load_history();
        }
    }

    /// Overwrite the other reviewer's label with mine, knowing it is theirs.
    pub fn keep_mine(self) {
        if let Some(theirs) = self.conflict.get_untracked() {
            self.version.set(theirs.version);
            self.conflict.set(None);
            self.save();
        }
    }

    /// Drop my change and show theirs.
    pub fn take_theirs(self) {
        if let Some(theirs) = self.conflict.get_untracked() {
            self.state.set(theirs.state.clone());
            self.version.set(theirs.version);
            self.saved.set(Some(theirs));
            self.conflict.set(None);
            self.status.set(LabelStatus::Saved);
        }
    }

    pub fn undo(self) {
        let version = self.version.get_untracked();
        if version == 0 || self.in_flight.get_value() {
            return;
        }
        self.status.set(LabelStatus::Saving);
        spawn_local(async move {
            let url = format!("/api/clips/{}/label/undo", self.clip);
            match api::send::<_, LabelSaved>(api::Method::Post, &url, &UndoRequest { version })
                .await
            {
                Ok(saved) => {
                    self.state.set(saved.label.state.clone());
                    self.accept(saved);
                }
                Err(e) if e.is_conflict() => {
                    self.conflict.set(e.current);
                    self.status.set(LabelStatus::Conflict);
                }
                Err(e) => self.status.set(LabelStatus::Failed(e.message)),
            }
        });
    }

    pub fn load_history(self) {
        spawn_local(async move {
            let r =
                api::get::<Vec<LabelChange>>(&format!("/api/clips/{}/label/history", self.clip))
                    .await;
            self.history.set(Some(r.map_err(|e| e.message)));
        });
    }

    pub fn toggle_history(self) {
        if self.history.with_untracked(|h| h.is_some()) {
            self.history.set(None);
        } else {
            self.load_history();
        }
    }
}

/// A label in words; `prefix` goes before each track number ("#" for a tracker's tracks,
/// "gt " for the ground truth's own).
fn state_words(s: &LabelState, prefix: &str) -> String {
    let what = match s.cause {
        LabelCause::Object if s.risk_objects.is_empty() => "an object, but no shown track".into(),
        LabelCause::Object => format!(
            "object{} {}",
            if s.risk_objects.len() > 1 { "s" } else { "" },
            s.risk_objects
                .iter()
                .map(|t| format!("{prefix}{t}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        c => words(&wire(&c)),
    };
    let amb = if s.ambiguous { ", ambiguous" } else { "" };
    let comment = if s.comment.is_empty() {
        String::new()
    } else {
        format!(" — “{}”", s.comment)
    };
    format!("{what}{amb}{comment}")
}

fn when(at: &str) -> String {
    // ISO-8601 UTC: keep date and minutes.
    at.get(..16).unwrap_or(at).replace('T', " ") + " UTC"
}

#[component]
pub fn LabelPanel(s: ClipState) -> impl IntoView {
    let l = s.label;
    let hash = if s.tracked { "#" } else { "" };
    let status = move || match l.status.get() {
        LabelStatus::Unreviewed if s.tracked => {
            "Not reviewed: the data set's ground truth, on the shown tracks.".to_owned()
        }
        LabelStatus::Unreviewed => "Not reviewed: showing the data set's ground truth.".to_owned(),
        LabelStatus::Saving => "Saving…".to_owned(),
        LabelStatus::Saved => l
            .saved
            .get()
            .map(|lab| {
                format!(
                    "Saved · version {} by {} · {}",
                    lab.version,
                    lab.reviewer,
                    when(&lab.updated_at)
                )
            })
            .unwrap_or_else(|| "Saved".into()),
        LabelStatus::Conflict => "Not saved: someone else changed this label.".to_owned(),
        LabelStatus::Failed(e) => format!("Not saved: {e}"),
    };
    let status_class = move || match l.status.get() {
        LabelStatus::Saved => "status ok",
        LabelStatus::Saving => "status busy",
        LabelStatus::Unreviewed => "status",
        _ => "status bad",
    };
    // What the data set says, in its own ids (the ground truth's tracks on a tracked clip), and
    // on a tracked clip which shown track stands for each risk object.
    let (dataset, cover, uncovered) = s.detail.with_value(|d| {
        let own = LabelState {
            risk_objects: d.ground_truth.risk_objects.clone(),
            cause: dataset_cause(d.ground_truth.cause),
            ambiguous: false,
            comment: String::new(),
        };
        let prefix = if s.tracked { "gt " } else { "" };
        let cover = super::tracking::risk_cover(d, super::judged_frame(d));
        (
            state_words(&own, prefix),
            super::tracking::cover_words(&cover, super::judged_frame(d)),
            super::tracking::any_uncovered(&cover),
        )
    });
    let chips = move || {
        let risk = l.state.with(|st| st.risk_objects.clone());
        s.window.get().map(|_| {
            s.objects()
                .into_iter()
                .enumerate()
                .map(|(i, t)| {
                    let on = risk.contains(&t);
                    view! {
                        <button class="chip" class:on=on data-testid="risk-chip" data-track=t.0 prop:disabled=!s.can_review
                            style:border-color=s.colour(t)
                            on:mouseenter=move |_| s.hover.set(Some(t)) on:mouseleave=move |_| s.hover.set(None)
                            on:click=move |ev: leptos::ev::MouseEvent| l.set_risk(t, ev.shift_key())>
                            {if i < 9 { format!("{} {}", i + 1, s.track_name(t)) } else { s.track_name(t) }}
                        </button>
                    }
                })
                .collect_view()
        })
    };
    let cause_button = move |cause: LabelCause, text: &'static str, key: &'static str| {
        view! {
            <button class="chip" class:on=move || l.state.with(|st| st.cause == cause) data-testid=format!("cause-{}", cause.as_str())
                title=format!("key {key}") on:click=move |_| l.set_cause(cause)>{text}</button>
        }
    };
    view! {
        <div class="label-panel" data-testid="label-panel">
            <h2>"Why did the driver stop?"</h2>
            <p class=status_class data-testid="label-status" data-version=move || l.version.get()>{status}</p>
            <Show when=move || l.conflict.with(|c| c.is_some())>
                <div class="conflict" data-testid="label-conflict">
                    {move || l.conflict.get().map(|c| view! {
                        <p>{format!("{} saved version {} at {} while you were editing: {}.", c.reviewer, c.version, when(&c.updated_at), state_words(&c.state, hash))}</p>
                        <p>{format!("Yours: {}.", l.state.with(|st| state_words(st, hash)))}</p>
                    })}
                    <button class="danger" data-testid="keep-mine" on:click=move |_| l.keep_mine()>"Keep mine (overwrite theirs)"</button>
                    <button data-testid="take-theirs" on:click=move |_| l.take_theirs()>"Take theirs"</button>
                </div>
            </Show>
            <p class="current" data-testid="label-current">{move || l.state.with(|st| state_words(st, hash))}</p>
            {cover.map(|c| view! { <p class="cover" class:uncovered=uncovered data-testid="gt-cover">{c}</p> })}
            {if s.can_review {
                view! {
                    <div class="editor" data-testid="label-editor">
                        <div class="group"><span class="meta">"Risk object (click a box, key 1–9; Shift adds):"</span>{chips}</div>
                        <div class="group">
                            <span class="meta">"No object:"</span>
                            {cause_button(LabelCause::TrafficLight, "traffic light", "L")}
                            {cause_button(LabelCause::StopSign, "stop sign", "P")}
                            {cause_button(LabelCause::Other, "other", "O")}
                            {cause_button(LabelCause::None, "nothing (no stop)", "N")}
                        </div>
                        <label class="check"><input type="checkbox" data-testid="ambiguous" prop:checked=move || l.state.with(|st| st.ambiguous) on:change=move |_| l.toggle_ambiguous() />"ambiguous (A)"</label>
                        <textarea placeholder="comment (saved when you leave the field)" data-testid="comment" prop:value=move || l.state.with(|st| st.comment.clone())
                            on:change=move |ev| l.set_comment(event_target_value(&ev))></textarea>
                        <div class="group">
                            <button data-testid="undo" prop:disabled=move || l.version.get() == 0 on:click=move |_| l.undo()>"Undo (U)"</button>
                            <button class="link" data-testid="history-toggle" on:click=move |_| l.toggle_history()>"History (H)"</button>
                        </div>
                    </div>
                }
                .into_any()
            } else {
                view! {
                    <p class="hint" data-testid="read-only">"Read-only: your account is a viewer. "<button class="link" on:click=move |_| l.toggle_history()>"History"</button></p>
                }
                .into_any()
            }}
            <p class="meta" data-testid="dataset-says">{format!("Data set says: {dataset}.")}</p>
            {move || l.history.get().map(|h| match h {
                Err(e) => view! { <p class="error">{e}</p> }.into_any(),
                Ok(list) if list.is_empty() => view! { <p class="hint" data-testid="history">"No changes yet."</p> }.into_any(),
                Ok(list) => view! {
                    <ol class="history" data-testid="history">
                        {list.into_iter().rev().map(|c| view! {
                            <li>{format!("v{} · {} · {} · {}: {}", c.version, c.reviewer, when(&c.at), c.action, state_words(&c.after, hash))}</li>
                        }).collect_view()}
                    </ol>
                }.into_any(),
            })}
        </div>
    }
}
