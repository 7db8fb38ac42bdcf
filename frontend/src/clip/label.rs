//! The label panel: who made the driver stop, in the reviewer's words, saved as you go — and,
//! since data set version 3, *where* it stops: the window, marked on the scrubber.
//!
//! Why it is shaped so: every change saves at once (`PUT …/label` with the version it was
//! based on). Saves are serialised — a change made while one is in flight is sent after it,
//! with the new version — so a reviewer never conflicts with themselves. A 409 means someone
//! else saved first: the panel shows their label and the reviewer keeps theirs (overwriting
//! knowingly, with the other's version) or takes the other's.
//!
//! A clip without ground truth (footage nobody has labelled) starts blank: no cause, no
//! window. A label of it is complete only with a cause and, unless the cause is "nothing", the
//! frames where the driver stops (the server refuses anything less with a 400). So an edit that
//! leaves the label incomplete is kept in the panel, which says what is still missing, and is
//! sent the moment it is complete — the reviewer may mark the window first or name the cause
//! first. The same rule covers marking a stop on a label that said "nothing": the cause must
//! be named again. The window is the label's own (`LabelState::window`); `None` keeps the data
//! set's, so on a clip that has ground truth the reviewer only marks one to correct it. The
//! window's arithmetic and the sentences are pure functions, tested natively.
//!
//! Labels change only on purpose (issue 25): a click on a box sets the risk object only in
//! *label mode* (the panel's toggle, key E, kept in the session across clips); outside it the
//! click inspects — the object is named with its numbers and nothing is saved. Every control
//! of the panel gives the focus back after a click ([`give_focus_back`]), so the next Space
//! plays the clip instead of toggling the control that kept the focus. Every change made by a
//! key or a click is announced by an undo toast (the undo route; the first version of a clip
//! with ground truth goes back to the data set's label, saved as the next version, since
//! labels are never deleted). The comment is saved as it is typed, debounced.

use causeway_core::api::{
    ClipDetail, ClipKey, LabelCause, LabelChange, LabelSaved, LabelState, LabelUpdate, ReviewLabel,
    UndoRequest,
};
use causeway_core::dataset::FrameRange;
use causeway_core::{Cause, TrackId};
use leptos::prelude::*;
use leptos::task::spawn_local;

use super::ClipState;
use crate::api;
use crate::format::percent;
use crate::session::session;

/// How long the comment waits after the last key before it is saved.
const COMMENT_DEBOUNCE_MS: u64 = 700;
/// How long an undo toast stays.
const TOAST_MS: u64 = 10_000;

/// What the undo toast offers after a save.
#[derive(Debug, Clone, PartialEq)]
pub struct Toast {
    /// The sentence: what was saved, or what an undo went back to.
    pub text: String,
    /// The version the toast is about; a newer save replaces the toast.
    pub version: u32,
    pub undo: ToastUndo,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ToastUndo {
    /// The undo route: back to the version before.
    Previous,
    /// The first version of a clip with ground truth: the data set's label again.
    DatasetLabel,
    /// Nothing to go back to (an undo itself, or a first label of footage).
    None,
}

/// The focused element loses the focus when it is a control that would take the next key
/// (a button, a checkbox or radio button, a link): the keyboard shortcuts get it back. Text
/// fields and selects keep it (the reviewer is typing or choosing).
pub fn give_focus_back() {
    use wasm_bindgen::JsCast;
    let Some(el) = document()
        .active_element()
        .and_then(|e| e.dyn_into::<web_sys::HtmlElement>().ok())
    else {
        return;
    };
    if keeps_focus(
        &el.tag_name(),
        &el.get_attribute("type").unwrap_or_default(),
    ) {
        return;
    }
    let _ = el.blur();
}

/// Does an element keep the focus after a click (it takes text or a choice)?
fn keeps_focus(tag: &str, kind: &str) -> bool {
    match tag.to_ascii_uppercase().as_str() {
        "TEXTAREA" | "SELECT" => true,
        "INPUT" => !matches!(
            kind.to_ascii_lowercase().as_str(),
            "checkbox" | "radio" | "button" | "submit" | "reset" | "range"
        ),
        "BODY" | "HTML" => true,
        _ => false,
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum LabelStatus {
    /// Nothing saved by a reviewer: the data set's ground truth is shown.
    Unreviewed,
    /// Nothing saved by a reviewer, and the data set has no ground truth for the clip.
    NeedsLabel,
    /// Edited, but not complete enough to save (the sentence says what is missing); nothing
    /// was sent.
    Incomplete(String),
    Saving,
    Saved,
    Conflict,
    Failed(String),
}

#[derive(Debug, Clone, Copy)]
pub struct LabelCtl {
    pub state: RwSignal<LabelState>,
    /// False while nobody has named a cause: a clip without ground truth before its first
    /// label, or a stop just marked on a label that said "nothing". `state.cause` means
    /// nothing then.
    pub cause_chosen: RwSignal<bool>,
    pub version: RwSignal<u32>,
    pub saved: RwSignal<Option<ReviewLabel>>,
    pub status: RwSignal<LabelStatus>,
    pub conflict: RwSignal<Option<ReviewLabel>>,
    pub history: RwSignal<Option<Result<Vec<LabelChange>, String>>>,
    /// The data set has ground truth for the clip (`ground_truth.cause`).
    pub has_ground_truth: bool,
    /// The data set's own window (`labelled_window`): the labels', or a speed log's.
    pub dataset_window: Option<FrameRange>,
    /// Label mode: a click on a box sets the risk object (the session's, shared by clips).
    pub mode: RwSignal<bool>,
    /// The object a click outside label mode picked, to show its numbers.
    pub inspected: RwSignal<Option<TrackId>>,
    pub toast: RwSignal<Option<Toast>>,
    /// The comment as typed, not saved yet (`None`: nothing pending).
    pub comment_draft: RwSignal<Option<String>>,
    /// The data set's label (what an undo of the first version goes back to).
    dataset_state: StoredValue<LabelState>,
    can_review: bool,
    /// A tracker made the shown tracks (numbers read "#12").
    tracked: bool,
    /// The next accepted save was a key's or a click's: announce it with a toast.
    announce: StoredValue<bool>,
    comment_generation: StoredValue<u64>,
    frame_count: u32,
    in_flight: StoredValue<bool>,
    dirty: StoredValue<bool>,
    clip: ClipKey,
}

/// The data set's ground truth as a label of the *shown* tracks: its risk objects themselves,
/// or on a tracked clip the shown tracks that stand for them at the judged frame
/// (`ground_truth.risk_tracks`) — never the ground truth's own ids, which name other tracks.
/// The window is left to the data set's (`None`).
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
        cause: d.ground_truth.cause.unwrap_or(Cause::None),
        window: None,
        ambiguous: false,
        comment: String::new(),
    }
}

/// The starting point of a clip without ground truth: no cause (its `cause` is a placeholder
/// while `cause_chosen` is false) and the data set's window when a speed log gave one, marked
/// as the label's own so that a save always carries it.
fn blank(d: &ClipDetail) -> LabelState {
    LabelState {
        risk_objects: Vec::new(),
        cause: Cause::None,
        window: d.labelled_window,
        ambiguous: false,
        comment: String::new(),
    }
}

/// The window after `[` at `frame`: it starts there; its end stays (pushed to `frame` when it
/// was before it). With no window yet it is that one frame.
pub fn with_start(current: Option<FrameRange>, frame: u32) -> FrameRange {
    FrameRange {
        start: frame,
        end: current.map_or(frame, |w| w.end.max(frame)),
    }
}

/// The window after `]` at `frame` (the mirror of [`with_start`]).
pub fn with_end(current: Option<FrameRange>, frame: u32) -> FrameRange {
    FrameRange {
        start: current.map_or(frame, |w| w.start.min(frame)),
        end: frame,
    }
}

/// Which handle of the window a drag moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edge {
    Start,
    End,
}

/// The window while one handle is dragged to `frame`: a handle stops at the other one (a drag
/// never turns the window round), so the window is always at least one frame.
pub fn dragged(w: FrameRange, edge: Edge, frame: u32) -> FrameRange {
    match edge {
        Edge::Start => FrameRange {
            start: frame.min(w.end),
            end: w.end,
        },
        Edge::End => FrameRange {
            start: w.start,
            end: frame.max(w.start),
        },
    }
}

/// What keeps a label from being saved, as the end of "Not saved yet: …"; `None` when it is
/// complete. A stop (any cause but "nothing", or a cause not named yet) needs a window: the
/// label's own, else the data set's (`dataset_window`) — footage has none, so there the
/// reviewer must mark one; the server refuses a stop without one.
pub fn missing(
    state: &LabelState,
    cause_chosen: bool,
    dataset_window: Option<FrameRange>,
) -> Option<String> {
    let stops = !cause_chosen || state.cause != Cause::None;
    let needs_window = stops && state.window.or(dataset_window).is_none();
    match (needs_window, cause_chosen) {
        (false, true) => None,
        (true, true) => {
            Some("mark where the driver stops ([ and ], or drag the scrubber's handles)".into())
        }
        (false, false) => {
            Some("name the cause (its chip or key, its box in label mode, or a cause below)".into())
        }
        (true, false) => {
            Some("mark where the driver stops ([ and ]) and name the cause (a box or below)".into())
        }
    }
}

/// The window a label puts in effect: none when it says nothing made the driver stop, else
/// its own, else the data set's (the server's rule, `evaluation::apply_label`).
pub fn effective_window(
    state: &LabelState,
    cause_chosen: bool,
    dataset_window: Option<FrameRange>,
) -> Option<FrameRange> {
    if cause_chosen && state.cause == Cause::None {
        None
    } else {
        state.window.or(dataset_window)
    }
}

/// Frames of a window as people count them (from 1): "frames 4–9", "frame 4".
pub fn frames_words(w: FrameRange) -> String {
    if w.start == w.end {
        format!("frame {}", w.start + 1)
    } else {
        format!("frames {}–{}", w.start + 1, w.end + 1)
    }
}

/// A cause as a reviewer says it.
pub fn cause_words(c: Cause) -> &'static str {
    match c {
        Cause::Object => "an object",
        Cause::TrafficLight => "a traffic light",
        Cause::StopSign => "a stop sign",
        Cause::Other => "something else (other)",
        Cause::None => "nothing (the driver does not stop)",
    }
}

impl LabelCtl {
    pub fn new(d: &ClipDetail) -> Self {
        let has_ground_truth = d.ground_truth.cause.is_some();
        let (state, version, status, chosen) = match &d.label {
            Some(l) => (l.state.clone(), l.version, LabelStatus::Saved, true),
            None if has_ground_truth => (from_dataset(d), 0, LabelStatus::Unreviewed, true),
            None => (blank(d), 0, LabelStatus::NeedsLabel, false),
        };
        let session = session();
        LabelCtl {
            mode: session.label_mode,
            inspected: RwSignal::new(None),
            toast: RwSignal::new(None),
            comment_draft: RwSignal::new(None),
            dataset_state: StoredValue::new(from_dataset(d)),
            can_review: session.can_review(),
            tracked: d.ground_truth.tracks.is_some(),
            announce: StoredValue::new(false),
            comment_generation: StoredValue::new(0),
            state: RwSignal::new(state),
            cause_chosen: RwSignal::new(chosen),
            version: RwSignal::new(version),
            saved: RwSignal::new(d.label.clone()),
            status: RwSignal::new(status),
            conflict: RwSignal::new(None),
            history: RwSignal::new(None),
            has_ground_truth,
            dataset_window: d.labelled_window,
            frame_count: d.frames.len() as u32,
            in_flight: StoredValue::new(false),
            dirty: StoredValue::new(false),
            clip: d.id,
        }
    }

    /// Does the clip have ground truth now: the data set's, or a saved reviewer's label?
    pub fn has_truth(&self) -> bool {
        self.has_ground_truth || self.version.get() > 0
    }

    /// The window in effect ([`effective_window`]; reactive).
    pub fn window(&self) -> Option<FrameRange> {
        let chosen = self.cause_chosen.get();
        self.state
            .with(|s| effective_window(s, chosen, self.dataset_window))
    }

    /// The same, read without subscribing (for handlers).
    pub fn window_untracked(&self) -> Option<FrameRange> {
        let chosen = self.cause_chosen.get_untracked();
        self.state
            .with_untracked(|s| effective_window(s, chosen, self.dataset_window))
    }

    /// Is the window in effect the reviewer's own mark (not the data set's)?
    pub fn window_is_marked(&self) -> bool {
        self.state
            .with(|s| s.window.is_some_and(|w| Some(w) != self.dataset_window))
    }

    fn edit(self, f: impl FnOnce(&mut LabelState, &mut bool)) {
        self.edit_as(true, f);
    }

    /// An edit; `announce`: a key's or a click's, shown with an undo toast once saved (a
    /// comment is not: it says "saved" beside the field).
    fn edit_as(self, announce: bool, f: impl FnOnce(&mut LabelState, &mut bool)) {
        if self.conflict.get_untracked().is_some() {
            return; // resolve the conflict first
        }
        if announce {
            self.announce.set_value(true);
        }
        let mut chosen = self.cause_chosen.get_untracked();
        self.state.update(|s| f(s, &mut chosen));
        self.cause_chosen.set(chosen);
        self.save();
    }

    /// A click on a box in the frame. In label mode (and for a reviewer) it sets the risk
    /// object as [`LabelCtl::set_risk`]; otherwise it inspects: the object is picked to show
    /// its numbers (a second click lets go of it) and nothing is saved.
    pub fn box_click(self, track: TrackId, add: bool) {
        if self.can_review && self.mode.get_untracked() {
            self.inspected.set(None);
            self.set_risk(track, add);
        } else {
            self.inspected
                .update(|i| *i = if *i == Some(track) { None } else { Some(track) });
        }
    }

    /// Label mode on or off (key E, the panel's toggle).
    pub fn toggle_mode(self) {
        self.mode.update(|m| *m = !*m);
    }

    /// A click on a box in label mode (or its number key): that object is the risk object; with Shift it is
    /// added to (or removed from) the set. Removing the last one leaves the cause to be named
    /// again: an empty set does not mean the driver did not stop.
    pub fn set_risk(self, track: TrackId, add: bool) {
        self.edit(|s, chosen| {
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
            *chosen = !s.risk_objects.is_empty();
            s.cause = if s.risk_objects.is_empty() {
                LabelCause::None
            } else {
                LabelCause::Object
            };
        });
    }

    /// No object: a traffic light, a stop sign, something else, or nothing made it stop.
    /// "Nothing" has no stop to mark, so it drops the label's window.
    pub fn set_cause(self, cause: LabelCause) {
        self.edit(|s, chosen| {
            s.risk_objects.clear();
            s.cause = cause;
            *chosen = true;
            if cause == LabelCause::None {
                s.window = None;
            }
        });
    }

    /// The driver stops in `w` (clamped to the clip). On a label that said "nothing", the
    /// cause is open again.
    pub fn set_window(self, w: FrameRange) {
        let last = self.frame_count.saturating_sub(1);
        let w = FrameRange {
            start: w.start.min(last),
            end: w.end.min(last),
        };
        if self.state.with_untracked(|s| s.window) == Some(w) {
            return;
        }
        self.edit(|s, chosen| {
            s.window = Some(w);
            if *chosen && s.cause == LabelCause::None {
                *chosen = false;
            }
        });
    }

    /// `[`: the stop starts at `frame`.
    pub fn mark_start(self, frame: u32) {
        self.set_window(with_start(self.window_untracked(), frame));
    }

    /// `]`: the stop ends at `frame`.
    pub fn mark_end(self, frame: u32) {
        self.set_window(with_end(self.window_untracked(), frame));
    }

    /// Drops the reviewer's window: the data set's is in effect again (none on footage).
    pub fn clear_window(self) {
        if self.state.with_untracked(|s| s.window.is_none()) {
            return;
        }
        self.edit(|s, _| s.window = None);
    }

    pub fn toggle_ambiguous(self) {
        self.edit(|s, _| s.ambiguous = !s.ambiguous);
    }

    pub fn set_comment(self, comment: String) {
        self.comment_draft.set(None);
        if self.state.with_untracked(|s| s.comment == comment) {
            return;
        }
        self.edit_as(false, |s, _| s.comment = comment);
    }

    /// The comment as a key was typed: saved once the typing pauses
    /// ([`COMMENT_DEBOUNCE_MS`]); a later key restarts the wait.
    pub fn type_comment(self, comment: String) {
        self.comment_draft.set(Some(comment.clone()));
        self.comment_generation.update_value(|g| *g += 1);
        let mine = self.comment_generation.get_value();
        set_timeout(
            move || {
                if self.comment_generation.try_get_value() == Some(mine) {
                    self.set_comment(comment);
                }
            },
            std::time::Duration::from_millis(COMMENT_DEBOUNCE_MS),
        );
    }

    /// The comment's own state, for the word beside the field.
    pub fn comment_words(&self) -> &'static str {
        if self.comment_draft.with(|d| d.is_some()) {
            return "typing…";
        }
        let typed = self.state.with(|s| !s.comment.is_empty());
        let saved_same = self.saved.with(|l| {
            l.as_ref().map(|l| l.state.comment.as_str())
                == Some(self.state.with(|s| s.comment.clone()).as_str())
        });
        match self.status.get() {
            LabelStatus::Saving => "saving…",
            LabelStatus::Saved if saved_same && typed => "saved",
            LabelStatus::Incomplete(_) if typed => "not saved yet (the label is incomplete)",
            LabelStatus::Failed(_) | LabelStatus::Conflict if typed => "not saved",
            _ => "",
        }
    }

    /// The toast's Undo: the version before, or on the first version of a clip with ground
    /// truth the data set's label again (saved as the next version: labels are never
    /// deleted).
    pub fn undo_from_toast(self) {
        let Some(t) = self.toast.get_untracked() else {
            return;
        };
        self.toast.set(None);
        if t.version != self.version.get_untracked() {
            return; // a newer save came in between: its own toast offers its undo
        }
        match t.undo {
            ToastUndo::Previous => self.undo(),
            ToastUndo::DatasetLabel => {
                let theirs = self.dataset_state.get_value();
                self.edit_as(false, move |s, chosen| {
                    *s = LabelState {
                        comment: s.comment.clone(),
                        ..theirs
                    };
                    *chosen = true;
                });
            }
            ToastUndo::None => {}
        }
    }

    fn show_toast(self, toast: Toast) {
        let version = toast.version;
        self.toast.set(Some(toast));
        set_timeout(
            move || {
                if self
                    .toast
                    .try_with_untracked(|t| t.as_ref().is_some_and(|t| t.version == version))
                    .unwrap_or(false)
                {
                    self.toast.set(None);
                }
            },
            std::time::Duration::from_millis(TOAST_MS),
        );
    }

    /// Why the current edit cannot be saved yet, if it cannot.
    fn missing_now(self) -> Option<Option<String>> {
        let chosen = self.cause_chosen.try_get_untracked()?;
        self.state
            .try_with_untracked(|s| missing(s, chosen, self.dataset_window))
    }

    fn save(self) {
        if let Some(Some(why)) = self.missing_now() {
            self.status.set(LabelStatus::Incomplete(why));
            return;
        }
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
                let (Some(s), Some(version), Some(missing)) = (
                    self.state.try_get_untracked(),
                    self.version.try_get_untracked(),
                    self.missing_now(),
                ) else {
                    break;
                };
                if let Some(why) = missing {
                    self.status.set(LabelStatus::Incomplete(why));
                    break;
                }
                let body = LabelUpdate {
                    risk_objects: s.risk_objects,
                    cause: s.cause,
                    window: s.window,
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
        if self.announce.try_get_value().unwrap_or(false) && !self.dirty.get_value() {
            self.announce.set_value(false);
            let undo = if saved.version > 1 {
                ToastUndo::Previous
            } else if self.has_ground_truth {
                ToastUndo::DatasetLabel
            } else {
                ToastUndo::None
            };
            let hash = if self.tracked { "#" } else { "" };
            self.show_toast(Toast {
                text: format!(
                    "Saved version {}: {}.",
                    saved.version,
                    state_words(&saved.label.state, hash)
                ),
                version: saved.version,
                undo,
            });
        }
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
            self.cause_chosen.set(true);
            self.version.set(theirs.version);
            self.saved.set(Some(theirs));
            self.conflict.set(None);
            self.status.set(LabelStatus::Saved);
        }
    }

    pub fn undo(self) {
        let version = self.version.get_untracked();
        if version <= 1 || self.in_flight.get_value() {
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
                    self.cause_chosen.set(true);
                    self.announce.set_value(false);
                    self.show_toast(Toast {
                        text: format!(
                            "Undone: version {} is version {}'s label again.",
                            saved.version,
                            version - 1
                        ),
                        version: saved.version,
                        undo: ToastUndo::None,
                    });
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
/// "gt " for the ground truth's own). `cause_chosen` false: the cause is still to be named.
fn state_words(s: &LabelState, prefix: &str) -> String {
    draft_words(s, true, prefix)
}

fn draft_words(s: &LabelState, cause_chosen: bool, prefix: &str) -> String {
    let what = match s.cause {
        _ if !cause_chosen => "cause not named yet".into(),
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
        c => cause_words(c).to_owned(),
    };
    let window = s
        .window
        .map(|w| format!(" · stops in {}", frames_words(w)))
        .unwrap_or_default();
    let amb = if s.ambiguous { ", ambiguous" } else { "" };
    let comment = if s.comment.is_empty() {
        String::new()
    } else {
        format!(" — “{}”", s.comment)
    };
    format!("{what}{window}{amb}{comment}")
}

/// The clip's ground truth in one sentence, as the presenter states it beside the model's
/// reading: a reviewer's label, else the data set's, else plainly none.
pub fn truth_words(d: &ClipDetail) -> String {
    let hash = if d.ground_truth.tracks.is_some() {
        "#"
    } else {
        ""
    };
    match (&d.label, d.ground_truth.cause) {
        (Some(l), _) => format!(
            "Ground truth (a reviewer's label, by {}): {}.",
            l.reviewer,
            state_words(&l.state, hash)
        ),
        (None, Some(cause)) => {
            let prefix = if d.ground_truth.tracks.is_some() {
                "gt "
            } else {
                ""
            };
            let own = LabelState {
                risk_objects: d.ground_truth.risk_objects.clone(),
                cause,
                window: d.labelled_window,
                ambiguous: false,
                comment: String::new(),
            };
            format!("Ground truth (the data set): {}.", state_words(&own, prefix))
        }
        (None, None) => "Ground truth: none yet — this clip needs a label. Everything above is the model's reading, not a fact.".into(),
    }
}

/// Was the other version saved by the logged-in user (another tab of theirs)?
fn same_user(reviewer: &str, me: Option<&str>) -> bool {
    me == Some(reviewer)
}

/// Who saved the other version, as the conflict banner names them: "you, in another tab"
/// when it was the logged-in user, else their name.
pub fn who_saved(reviewer: &str, me: Option<&str>) -> String {
    if same_user(reviewer, me) {
        "you, in another tab".to_owned()
    } else {
        reviewer.to_owned()
    }
}

fn when(at: &str) -> String {
    // ISO-8601 UTC: keep date and minutes.
    at.get(..16).unwrap_or(at).replace('T', " ") + " UTC"
}

#[component]
pub fn LabelPanel(s: ClipState) -> impl IntoView {
    let l = s.label;
    let session = session();
    let me = StoredValue::new(session.user());
    // The inspected object's numbers at the current window: P(go) without it, against the
    // factual P(go), and whether the label and the model name it.
    let inspector = move || {
        let t = l.inspected.get()?;
        let name = s.track_name(t);
        let numbers = s.window.with(|w| {
            w.as_ref().map(|w| {
                let removed = w
                    .scores
                    .iter()
                    .find(|x| x.track == t)
                    .map(|x| percent(x.p_go_removed as f64));
                let factual = percent(w.factual_p_go as f64);
                let frame = w.window.end_frame + 1;
                match removed {
                    Some(r) => format!("P(go) without it {r} (factual {factual}) in the window ending at frame {frame}"),
                    None => format!("not scored in the window ending at frame {frame} (factual P(go) {factual})"),
                }
            })
        });
        let predicted = s
            .window
            .with(|w| w.as_ref().and_then(|w| w.abstaining_risk_object))
            == Some(t);
        let labelled = l.state.with(|st| st.risk_objects.contains(&t));
        let roles = match (labelled, predicted) {
            (true, true) => " · the label and the model both name it",
            (true, false) => " · the label names it",
            (false, true) => " · the model names it",
            (false, false) => "",
        };
        let hint = if s.can_review {
            " Nothing was saved: to label with a click, turn label mode on (E)."
        } else {
            ""
        };
        Some(view! {
            <p class="inspector" data-testid="inspector" data-track=t.0>
                <strong>{format!("Inspecting {name}")}</strong>
                {format!(": {}{roles}.{hint}", numbers.unwrap_or_else(|| "no window scored here".into()))}
                " "
                <button class="link" on:click=move |_| l.inspected.set(None)>"close"</button>
            </p>
        })
    };
    let hash = if s.tracked { "#" } else { "" };
    let status = move || match l.status.get() {
        LabelStatus::Unreviewed if s.tracked => {
            "Not reviewed: the data set's ground truth, on the shown tracks.".to_owned()
        }
        LabelStatus::Unreviewed => "Not reviewed: showing the data set's ground truth.".to_owned(),
        LabelStatus::NeedsLabel => "Ground truth: none yet — needs a label.".to_owned(),
        LabelStatus::Incomplete(why) => format!("Not saved yet: {why}."),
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
        LabelStatus::Conflict => match l.conflict.get() {
            Some(c) if me.with_value(|me| same_user(&c.reviewer, me.as_deref())) => {
                "Not saved: you changed this label in another tab.".to_owned()
            }
            Some(c) => format!("Not saved: {} changed this label.", c.reviewer),
            None => "Not saved: someone else changed this label.".to_owned(),
        },
        LabelStatus::Failed(e) => format!("Not saved: {e}"),
    };
    let status_class = move || match l.status.get() {
        LabelStatus::Saved => "status ok",
        LabelStatus::Saving => "status busy",
        LabelStatus::Unreviewed => "status",
        LabelStatus::NeedsLabel | LabelStatus::Incomplete(_) => "status warn",
        _ => "status bad",
    };
    // What the data set says, in its own ids (the ground truth's tracks on a tracked clip), and
    // on a tracked clip which shown track stands for each risk object.
    let (dataset, cover, uncovered) = s.detail.with_value(|d| {
        let prefix = if s.tracked { "gt " } else { "" };
        let said = match d.ground_truth.cause {
            None => match d.labelled_window {
                Some(w) => format!(
                    "no ground truth (nobody has named a cause); its speed log has the driver stopping in {}",
                    frames_words(w)
                ),
                None => "no ground truth (nobody has labelled this clip)".to_owned(),
            },
            Some(cause) => {
                let own = LabelState {
                    risk_objects: d.ground_truth.risk_objects.clone(),
                    cause,
                    window: d.labelled_window,
                    ambiguous: false,
                    comment: String::new(),
                };
                state_words(&own, prefix)
            }
        };
        let cover = super::tracking::risk_cover(d, super::judged_frame(d));
        (
            said,
            super::tracking::cover_words(&cover, super::judged_frame(d)),
            super::tracking::any_uncovered(&cover),
        )
    });
    let chips = move || {
        let risk = l.state.with(|st| st.risk_objects.clone());
        s.window.get().map(|_| {
            s.objects()
                .into_iter()
                .map(|t| {
                    let on = risk.contains(&t);
                    view! {
                        <button class="chip" class:on=on data-testid="risk-chip" data-track=t.0 prop:disabled=!s.can_review
                            style:border-color=s.colour(t)
                            on:mouseenter=move |_| s.hover.set(Some(t)) on:mouseleave=move |_| s.hover.set(None)
                            on:click=move |ev: leptos::ev::MouseEvent| l.set_risk(t, ev.shift_key())>
                            {match s.key_of(t) { Some(k) => format!("{k} {}", s.track_name(t)), None => s.track_name(t) }}
                        </button>
                    }
                })
                .collect_view()
        })
    };
    let cause_button = move |cause: LabelCause, text: &'static str, key: &'static str| {
        view! {
            <button class="chip" class:on=move || l.cause_chosen.get() && l.state.with(|st| st.cause == cause) data-testid=format!("cause-{}", cause.as_str())
                title=format!("key {key}") on:click=move |_| l.set_cause(cause)>{text}</button>
        }
    };
    // Where the driver stops: the window in effect, whose it is, and buttons that do what
    // `[` / `]` do (for a mouse, and for a reviewer who has not read the keys).
    let window_words = move || match l.window() {
        Some(w) if l.window_is_marked() => format!("Stops in {} (marked)", frames_words(w)),
        Some(w) if l.has_ground_truth => format!("Stops in {} (the data set's)", frames_words(w)),
        Some(w) => format!("Stops in {} (from the speed log)", frames_words(w)),
        None if l.cause_chosen.get() && l.state.with(|st| st.cause == Cause::None) => {
            "No stop: the label says the driver does not stop".into()
        }
        None => "Where the driver stops: not marked yet".into(),
    };
    let window_attr = move |edge: Edge| {
        l.window()
            .map(|w| {
                match edge {
                    Edge::Start => w.start,
                    Edge::End => w.end,
                }
                .to_string()
            })
            .unwrap_or_default()
    };
    let clear_title = if l.has_ground_truth {
        "back to the data set's window"
    } else {
        "no window"
    };
    view! {
        // Every control of the panel gives the focus back once clicked (see `give_focus_back`).
        <div class="label-panel" data-testid="label-panel" on:click=move |_| give_focus_back()>
            <div class="label-head">
                <h2>"Why did the driver stop?"</h2>
                {s.can_review.then(|| view! {
                    <button class="mode-toggle" class:on=move || l.mode.get() data-testid="label-mode"
                        aria-pressed=move || l.mode.get().to_string()
                        title="label mode (key E): a click on a box sets the risk object; outside it a click only inspects"
                        on:click=move |_| l.toggle_mode()>
                        {move || if l.mode.get() { "Label mode: on (E)" } else { "Label mode: off (E)" }}
                    </button>
                })}
            </div>
            <p class=status_class data-testid="label-status" data-version=move || l.version.get()>{status}</p>
            {inspector}
            <Show when=move || l.conflict.with(|c| c.is_some())>
                <div class="conflict" data-testid="label-conflict">
                    {move || l.conflict.get().map(|c| view! {
                        <p data-testid="conflict-who" data-same-user=me.with_value(|me| same_user(&c.reviewer, me.as_deref())).to_string()>{format!("Saved by {}: version {} at {}, while you were editing: {}.", me.with_value(|me| who_saved(&c.reviewer, me.as_deref())), c.version, when(&c.updated_at), state_words(&c.state, hash))}</p>
                        <p>{format!("Yours: {}.", l.state.with(|st| draft_words(st, l.cause_chosen.get(), hash)))}</p>
                    })}
                    <button class="danger" data-testid="keep-mine" on:click=move |_| l.keep_mine()>"Keep mine (overwrite theirs)"</button>
                    <button data-testid="take-theirs" on:click=move |_| l.take_theirs()>"Take theirs"</button>
                </div>
            </Show>
            // Nothing to state before the first edit of a clip without ground truth: the status
            // line already says it has none.
            <Show when=move || l.status.with(|st| *st != LabelStatus::NeedsLabel)>
                <p class="current" data-testid="label-current">
                    {move || l.state.with(|st| draft_words(st, l.cause_chosen.get(), hash))}
                </p>
            </Show>
            {cover.map(|c| view! { <p class="cover" class:uncovered=uncovered data-testid="gt-cover">{c}</p> })}
            {if s.can_review {
                view! {
                    <div class="editor" data-testid="label-editor">
                        <div class="group window-group" data-testid="label-window" data-start=move || window_attr(Edge::Start) data-end=move || window_attr(Edge::End)>
                            <span class="meta">{window_words}</span>
                            <button title="the stop starts at the current frame (key [)" data-testid="mark-start" on:click=move |_| l.mark_start(s.frame.get_untracked())>"[ starts here"</button>
                            <button title="the stop ends at the current frame (key ])" data-testid="mark-end" on:click=move |_| l.mark_end(s.frame.get_untracked())>"ends here ]"</button>
                            // Only a mark of the reviewer's own can be cleared (back to the data
                            // set's window, or to none on footage).
                            <Show when=move || l.window_is_marked()>
                                <button class="link" title=clear_title data-testid="clear-window" on:click=move |_| l.clear_window()>"clear"</button>
                            </Show>
                        </div>
                        <div class="group"><span class="meta">{move || if l.mode.get() { "Risk object (click a box or a chip, or its key; Shift adds):" } else { "Risk object (a chip or its key; boxes take clicks in label mode; Shift adds):" }}</span>{chips}</div>
                        <div class="group">
                            <span class="meta">"No object:"</span>
                            {cause_button(LabelCause::TrafficLight, "traffic light", "L")}
                            {cause_button(LabelCause::StopSign, "stop sign", "P")}
                            {cause_button(LabelCause::Other, "other", "O")}
                            {cause_button(LabelCause::None, "nothing (no stop)", "N")}
                        </div>
                        <label class="check"><input type="checkbox" data-testid="ambiguous" prop:checked=move || l.state.with(|st| st.ambiguous) on:change=move |_| l.toggle_ambiguous() />"ambiguous (A)"</label>
                        <div class="comment-row">
                            <textarea placeholder="comment (saved as you type)" data-testid="comment" prop:value=move || l.state.with(|st| st.comment.clone())
                                on:input=move |ev| l.type_comment(event_target_value(&ev))
                                on:change=move |ev| l.set_comment(event_target_value(&ev))></textarea>
                            <span class="meta comment-state" data-testid="comment-state">{move || l.comment_words()}</span>
                        </div>
                        <div class="group">
                            // Labels are never deleted: the first one has nothing before it to go
                            // back to (the server refuses), so Undo waits for a second version.
                            <button data-testid="undo" prop:disabled=move || l.version.get() <= 1
                                title=move || if l.version.get() == 1 { "the first label has nothing before it to go back to: change it instead" } else { "go back to the previous version (U)" }
                                on:click=move |_| l.undo()>"Undo (U)"</button>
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
            {move || l.toast.get().map(|t| view! {
                <div class="toast" role="status" data-testid="undo-toast" data-version=t.version>
                    <span>{t.text.clone()}</span>
                    {match t.undo {
                        ToastUndo::None => None,
                        ToastUndo::Previous => Some(view! {
                            <button data-testid="toast-undo" title="back to the version before" on:click=move |_| l.undo_from_toast()>"Undo"</button>
                        }.into_any()),
                        ToastUndo::DatasetLabel => Some(view! {
                            <button data-testid="toast-undo" title="the first label of this clip: back to the data set's (saved as the next version; labels are never deleted)" on:click=move |_| l.undo_from_toast()>"Undo"</button>
                        }.into_any()),
                    }}
                    <button class="link" title="dismiss" on:click=move |_| l.toast.set(None)>"×"</button>
                </div>
            })}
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

#[cfg(test)]
mod tests {
    use super::*;

    fn range(start: u32, end: u32) -> FrameRange {
        FrameRange { start, end }
    }

    fn label(cause: Cause, window: Option<FrameRange>) -> LabelState {
        LabelState {
            risk_objects: if cause == Cause::Object {
                vec![TrackId(3)]
            } else {
                Vec::new()
            },
            cause,
            window,
            ambiguous: false,
            comment: String::new(),
        }
    }

    #[test]
    fn the_conflict_banner_names_the_same_user_as_their_other_tab() {
        assert_eq!(who_saved("rita", Some("rita")), "you, in another tab");
        assert_eq!(who_saved("rob", Some("rita")), "rob");
        assert_eq!(who_saved("rob", None), "rob");
    }

    #[test]
    fn buttons_and_checkboxes_give_the_focus_back_but_text_fields_keep_it() {
        for (tag, kind) in [
            ("BUTTON", ""),
            ("INPUT", "checkbox"),
            ("input", "RADIO"),
            ("A", ""),
        ] {
            assert!(!keeps_focus(tag, kind), "{tag} {kind}");
        }
        for (tag, kind) in [
            ("TEXTAREA", ""),
            ("SELECT", ""),
            ("INPUT", "text"),
            ("INPUT", ""),
        ] {
            assert!(keeps_focus(tag, kind), "{tag} {kind}");
        }
    }

    #[test]
    fn a_bracket_key_moves_its_edge_and_pushes_the_other_only_when_it_must() {
        assert_eq!(with_start(None, 4), range(4, 4));
        assert_eq!(with_end(None, 4), range(4, 4));
        assert_eq!(with_start(Some(range(2, 8)), 5), range(5, 8));
        assert_eq!(with_start(Some(range(2, 8)), 10), range(10, 10));
        assert_eq!(with_end(Some(range(2, 8)), 6), range(2, 6));
        assert_eq!(with_end(Some(range(5, 8)), 1), range(1, 1));
    }

    #[test]
    fn a_dragged_handle_stops_at_the_other_one() {
        assert_eq!(dragged(range(3, 7), Edge::Start, 1), range(1, 7));
        assert_eq!(dragged(range(3, 7), Edge::Start, 9), range(7, 7));
        assert_eq!(dragged(range(3, 7), Edge::End, 11), range(3, 11));
        assert_eq!(dragged(range(3, 7), Edge::End, 0), range(3, 3));
    }

    #[test]
    fn a_label_of_a_clip_without_ground_truth_waits_for_its_cause_and_its_window() {
        let blank = label(Cause::None, None);
        let both = missing(&blank, false, None).expect("a blank label is incomplete");
        assert!(
            both.contains("mark where") && both.contains("name the cause"),
            "{both}"
        );
        let object = label(Cause::Object, None);
        assert!(
            missing(&object, true, None).is_some_and(|m| m.starts_with("mark where")),
            "an object with no window"
        );
        let windowed = label(Cause::None, Some(range(2, 5)));
        assert!(
            missing(&windowed, false, None).is_some_and(|m| m.starts_with("name the cause")),
            "a window with no cause"
        );
        assert_eq!(
            missing(&label(Cause::Object, Some(range(2, 5))), true, None),
            None
        );
        // "Nothing" has no stop, so it needs no window.
        assert_eq!(missing(&label(Cause::None, None), true, None), None);
    }

    #[test]
    fn a_stop_without_a_marked_window_keeps_the_data_sets_and_nothing_has_none() {
        let theirs = Some(range(4, 6));
        assert_eq!(missing(&label(Cause::Object, None), true, theirs), None);
        assert!(missing(&label(Cause::None, Some(range(1, 2))), false, theirs).is_some());
        assert_eq!(
            effective_window(&label(Cause::Object, None), true, theirs),
            theirs
        );
        assert_eq!(
            effective_window(&label(Cause::Object, Some(range(1, 2))), true, theirs),
            Some(range(1, 2))
        );
        assert_eq!(
            effective_window(&label(Cause::None, None), true, theirs),
            None
        );
        // A stop just marked on a "nothing" label shows while its cause is still to be named.
        assert_eq!(
            effective_window(&label(Cause::None, Some(range(1, 2))), false, theirs),
            Some(range(1, 2))
        );
    }

    #[test]
    fn a_label_reads_with_its_window_counted_from_one() {
        let mut l = label(Cause::Object, Some(range(3, 8)));
        l.comment = "the van".into();
        assert_eq!(
            state_words(&l, "#"),
            "object #3 · stops in frames 4–9 — “the van”"
        );
        assert_eq!(
            draft_words(&label(Cause::None, Some(range(0, 0))), false, ""),
            "cause not named yet · stops in frame 1"
        );
        assert_eq!(
            state_words(&label(Cause::Other, None), ""),
            "something else (other)"
        );
    }
}
