//! The clip view's keyboard: one table of keys (listed by the `?` overlay, `app::SHORTCUTS`)
//! and one handler, ignored while the user types in a field.
//!
//! Space is always play / pause (issue 25): a focused checkbox or button never takes it, so
//! the shortcut works after any click and cannot toggle "ambiguous" by accident — the key
//! down is taken (`preventDefault`), the control loses the focus, and the key up that would
//! activate a button is swallowed too ([`swallow_space_up`]). Each object of the clip has one
//! fixed key for the whole clip ([`super::tracks::object_key`]: 1–9, 0, then free letters),
//! whatever the frame; it does what a click on its box does (label mode: set it as the risk
//! object, Shift adds; else inspect it and show a frame where it is visible).

use causeway_core::TrackId;
use causeway_core::api::LabelCause;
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
    if ev.key() == " " && !typing_in_a_field(ev) {
        ev.prevent_default();
    }
}

/// The key an object key press names: the physical key (Shift gives `!`, `@`, … on many
/// layouts), as a lower-case digit or letter.
fn object_key_of(code: &str) -> Option<char> {
    let c = code
        .strip_prefix("Digit")
        .or_else(|| code.strip_prefix("Numpad"))
        .or_else(|| code.strip_prefix("Key"))?;
    let mut chars = c.chars();
    match (chars.next(), chars.next()) {
        (Some(ch), None) if ch.is_ascii_alphanumeric() => Some(ch.to_ascii_lowercase()),
        _ => None,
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

/// Handles one key press in the clip view; returns whether it was a shortcut.
pub fn handle(s: ClipState, ev: &KeyboardEvent, next_clip: impl Fn(i32)) -> bool {
    if typing_in_a_field(ev) || ev.ctrl_key() || ev.meta_key() || ev.alt_key() {
        return false;
    }
    let n = s.frame_count();
    let step = |d: i64| {
        s.playing.set(false);
        s.frame
            .update(|f| *f = (*f as i64 + d).clamp(0, n as i64 - 1) as u32);
    };
    let jump = s.window_len() as i64;
    match ev.key().as_str() {
        " " => {
            // The focused control (if any) gives the key back: it must not take the next one.
            super::label::give_focus_back();
            s.playing.update(|p| *p = !*p);
        }
        "ArrowLeft" if ev.shift_key() => step(-jump),
        "ArrowRight" if ev.shift_key() => step(jump),
        "ArrowLeft" | "," | "d" | "D" => step(-1),
        "ArrowRight" | "." | "f" | "F" => step(1),
        "Home" => step(-(n as i64)),
        "End" => step(n as i64),
        "j" | "J" => next_clip(1),
        "k" | "K" => next_clip(-1),
        "u" | "U" if s.can_review => s.label.undo(),
        "h" | "H" => s.label.toggle_history(),
        "g" | "G" if s.tracked => s.show_gt.update(|on| *on = !*on),
        "e" | "E" if s.can_review => s.label.toggle_mode(),
        "a" | "A" if s.can_review => s.label.toggle_ambiguous(),
        "l" | "L" if s.can_review => s.label.set_cause(LabelCause::TrafficLight),
        "p" | "P" if s.can_review => s.label.set_cause(LabelCause::StopSign),
        "o" | "O" if s.can_review => s.label.set_cause(LabelCause::Other),
        "n" | "N" if s.can_review => s.label.set_cause(LabelCause::None),
        "w" | "W" if s.can_review => {
            if let Some(t) = s.hover.get_untracked() {
                s.toggle_removed(t);
            }
        }
        "r" | "R" if s.can_review => s.removed.set(Vec::new()),
        "[" if s.can_review => s.label.mark_start(s.frame.get_untracked()),
        "]" if s.can_review => s.label.mark_end(s.frame.get_untracked()),
        _ => {
            let Some(track) = object_key_of(&ev.code()).and_then(|k| s.track_of_key(k)) else {
                return false;
            };
            pick_object(s, track, ev.shift_key());
        }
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
    fn object_keys_are_read_from_the_physical_key() {
        assert_eq!(object_key_of("Digit3"), Some('3'));
        assert_eq!(object_key_of("Numpad0"), Some('0'));
        assert_eq!(object_key_of("KeyB"), Some('b'));
        assert_eq!(object_key_of("Space"), None);
        assert_eq!(object_key_of("ShiftLeft"), None);
    }

    #[test]
    fn a_focused_scrubber_keeps_its_arrows_but_not_the_window_keys() {
        assert!(operates_a_range("ArrowLeft") && operates_a_range("End"));
        assert!(!operates_a_range("[") && !operates_a_range("]") && !operates_a_range(" "));
    }
}
