//! The clip view's keyboard: one handler, driven by the user's key map
//! ([`causeway_core::keymap`], loaded and edited in [`crate::settings`], listed by the `?`
//! overlay), ignored while the user types in a field.
//!
//! Space (play / pause by default) works after any click (issue 25): a focused checkbox or
//! button never takes it, so it cannot toggle "ambiguous" by accident — the key down is taken
//! (`preventDefault`), the control loses the focus, and the key up that would activate a
//! button is swallowed too ([`swallow_space_up`]). Each object of the clip has one key for
//! the whole clip (the map's `object-N`, by its place in the track list: 1–9, 0, then free
//! letters by default), whatever the frame; it does what a click on its box does (label
//! mode: set it as the risk object, Shift adds; else inspect it and show a frame where it is
//! visible). `N` / `Shift+N` (by default) jump to the next / previous flip frame of any object
//! ([`causeway_core::flips`]).

use causeway_core::TrackId;
use causeway_core::api::LabelCause;
use causeway_core::flips::next_flip_frame;
use causeway_core::keymap::{Action, SHIFT_STEP, key_of_event};
use leptos::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::KeyboardEvent;

use super::ClipState;

/// True when the key goes to a text field, a select or the scrubber, not to the shortcuts.
/// A focused checkbox keeps only Enter and Tab: every other key is still a shortcut — Space
/// too, which plays the clip instead of toggling the box — so ticking "Ground-truth boxes"
/// does not switch the keyboard off. The
/// scrubber (a range input) likewise keeps only the keys that move it, so `[` and `]` mark
/// the window right after it was dragged to a frame.
pub fn typing_in_a_field(ev: &KeyboardEvent) -> bool {
    let Some(el) = ev
        .target()
        .and_then(|t| t.dyn_into::<web_sys::Element>().ok())
    else {
        return false;
    };
    match el.tag_name().as_str() {
        "INPUT" => {
            let kind = el.get_attribute("type").unwrap_or_default();
            if is_toggle_input(&kind) {
                operates_a_toggle(&ev.key())
            } else if kind.eq_ignore_ascii_case("range") {
                operates_a_range(&ev.key())
            } else {
                true
            }
        }
        "TEXTAREA" | "SELECT" => true,
        _ => false,
    }
}

/// A checkbox or radio button: a field that takes no text.
fn is_toggle_input(kind: &str) -> bool {
    kind.eq_ignore_ascii_case("checkbox") || kind.eq_ignore_ascii_case("radio")
}

/// The keys a focused checkbox or radio button keeps: never Space (play / pause).
fn operates_a_toggle(key: &str) -> bool {
    matches!(key, "Enter" | "Tab")
}

/// Swallows the key up of a Space the shortcuts took: a button activates on Space's key up,
/// so a button that still had the focus would be pressed as well. Call it from a `keyup`
/// listener on the window.
pub fn swallow_space_up(ev: &KeyboardEvent) {
    let bound = crate::settings::keymap().action_of("Space").is_some();
    if ev.key() == " " && bound && !typing_in_a_field(ev) {
        ev.prevent_default();
    }
}

/// The keys a focused range input acts on itself.
fn operates_a_range(key: &str) -> bool {
    matches!(
        key,
        "ArrowLeft"
            | "ArrowRight"
            | "ArrowUp"
            | "ArrowDown"
            | "Home"
            | "End"
            | "PageUp"
            | "PageDown"
            | "Tab"
    )
}

/// Handles one key press in the clip view by the user's key map ([`crate::settings::keymap`]);
/// returns whether it was a shortcut. Shift varies an action ([`Action::shift_does`]): a
/// frame step moves [`SHIFT_STEP`] frames, the next-flip key goes to the previous flip, an
/// object's key adds the object.
pub fn handle(s: ClipState, ev: &KeyboardEvent, next_clip: impl Fn(i32)) -> bool {
    if typing_in_a_field(ev) || ev.ctrl_key() || ev.meta_key() || ev.alt_key() {
        return false;
    }
    let Some(action) =
        key_of_event(&ev.key(), &ev.code()).and_then(|k| crate::settings::keymap().action_of(&k))
    else {
        return false;
    };
    let n = s.frame_count();
    let step = |d: i64| {
        s.playing.set(false);
        s.frame
            .update(|f| *f = (*f as i64 + d).clamp(0, n as i64 - 1) as u32);
    };
    let shift = ev.shift_key();
    let frames = if shift { i64::from(SHIFT_STEP) } else { 1 };
    let review = s.can_review;
    match action {
        Action::PlayPause => {
            // The focused control (if any) gives the key back: it must not take the next one.
            super::label::give_focus_back();
            s.playing.update(|p| *p = !*p);
        }
        Action::FrameBack => step(-frames),
        Action::FrameForward => step(frames),
        Action::FirstFrame => step(-(n as i64)),
        Action::LastFrame => step(n as i64),
        Action::NextClip => next_clip(1),
        Action::PreviousClip => next_clip(-1),
        Action::NextFlip => {
            let frames = super::flip_lane::flip_frames_of(s);
            if let Some(f) = next_flip_frame(&frames, s.frame.get_untracked(), !shift) {
                s.playing.set(false);
                s.frame.set(f);
            }
        }
        // The shell opens the overlay (on every page).
        Action::Help => return false,
        Action::Undo if review => s.label.undo(),
        Action::History => s.label.toggle_history(),
        Action::GroundTruthBoxes if s.tracked => s.show_gt.update(|on| *on = !*on),
        Action::LabelMode if review => s.label.toggle_mode(),
        Action::Ambiguous if review => s.label.toggle_ambiguous(),
        Action::CauseTrafficLight if review => s.label.set_cause(LabelCause::TrafficLight),
        Action::CauseStopSign if review => s.label.set_cause(LabelCause::StopSign),
        Action::CauseOther if review => s.label.set_cause(LabelCause::Other),
        Action::CauseNone if review => s.label.set_cause(LabelCause::None),
        Action::WhatIfRemoveHovered if review => {
            if let Some(t) = s.hover.get_untracked() {
                s.toggle_removed(t);
            }
        }
        Action::WhatIfReset if review => s.removed.set(Vec::new()),
        Action::MarkStart if review => s.label.mark_start(s.frame.get_untracked()),
        Action::MarkEnd if review => s.label.mark_end(s.frame.get_untracked()),
        Action::Object(place) => {
            let Some(track) = s.track_at(usize::from(place) - 1) else {
                return false;
            };
            pick_object(s, track, shift);
        }
        _ => return false,
    }
    true
}

/// An object's key: what a click on its box does ([`super::label::LabelCtl::box_click`]),
/// and outside label mode the player moves to a frame where the object is visible (its box
/// may not be in this one).
fn pick_object(s: ClipState, track: TrackId, add: bool) {
    s.label.box_click(track, add);
    s.hover.set(Some(track));
    if !s.label.mode.get_untracked() {
        let runs = s.detail.with_value(|d| {
            d.tracks
                .iter()
                .find(|t| t.id == track)
                .map(super::tracks::track_runs)
                .unwrap_or_default()
        });
        if let Some(f) = super::tracks::nearest_visible(&runs, s.frame.get_untracked()) {
            s.playing.set(false);
            s.frame.set(f);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_focused_checkbox_never_takes_space_or_the_letter_shortcuts() {
        assert!(is_toggle_input("checkbox") && is_toggle_input("RADIO"));
        assert!(!is_toggle_input("text") && !is_toggle_input("range") && !is_toggle_input(""));
        assert!(operates_a_toggle("Enter"));
        assert!(
            !operates_a_toggle(" "),
            "Space is play / pause, never a toggle"
        );
        assert!(!operates_a_toggle("g") && !operates_a_toggle("ArrowRight"));
    }

    #[test]
    fn a_focused_scrubber_keeps_its_arrows_but_not_the_window_keys() {
        assert!(operates_a_range("ArrowLeft") && operates_a_range("End"));
        assert!(!operates_a_range("[") && !operates_a_range("]") && !operates_a_range(" "));
    }
}
