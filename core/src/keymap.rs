//! The clip view's key map (issue 26 item 5): every action the keyboard can do, its default
//! keys, and the rules a remapped map must keep.
//!
//! Why it is shaped so: the browser (which reads keys), the server (which stores each user's
//! map and refuses a bad one) and the `?` overlay (which lists the map in effect) must agree
//! on the action names and the rules, so they live here, pure and wasm-safe.
//!
//! * **Actions are a closed list** ([`Action::all`]) with stable kebab-case names on the wire
//!   (`play-pause`, `object-3`); an unknown name is refused with the list of known ones.
//! * **Keys are named as the browser names the key**, normalised ([`normalise_key`]): a
//!   letter or digit by its physical key in lower case (`KeyN` → `n`: Shift gives `N`, `!`, …
//!   on many layouts and must not change which key it is), `Space`, `ArrowLeft`, …, or one
//!   punctuation character (`?`, `[`, `,`). Escape, Tab and Enter are never bound: Escape
//!   closes dialogs and the other two operate focused controls.
//! * **Shift is not a binding but a variant of the action** ([`Action::shift_does`]): Shift
//!   with a frame step steps 10, with the next-flip key goes to the previous flip, with an
//!   object's key adds the object. So remapping `frame-forward` moves its Shift variant too.
//! * **One key does one thing**: a map where two actions share a key is refused, naming the
//!   key and both actions ([`KeyMapError::Conflict`]).
//! * A user's map is stored as **overrides of the defaults** ([`KeyMap::overrides`]): an
//!   action the user never touched follows the defaults, also when a later version changes
//!   them.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

/// How many objects of a clip have a key of their own: 1–9, 0, then eleven letters.
pub const OBJECT_KEYS: u8 = 21;

/// The most keys one action may have.
pub const MAX_KEYS_PER_ACTION: usize = 4;

/// How far Shift with a frame step moves.
pub const SHIFT_STEP: u32 = 10;

/// Something the clip view's keyboard can do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Action {
    PlayPause,
    FrameBack,
    FrameForward,
    FirstFrame,
    LastFrame,
    NextClip,
    PreviousClip,
    NextFlip,
    MarkStart,
    MarkEnd,
    LabelMode,
    CauseTrafficLight,
    CauseStopSign,
    CauseOther,
    CauseNone,
    Ambiguous,
    Undo,
    History,
    WhatIfRemoveHovered,
    WhatIfReset,
    GroundTruthBoxes,
    Help,
    /// The object at this 1-based place of the clip's track list.
    Object(u8),
}

/// The named (non-character) keys a binding may use.
const NAMED_KEYS: &[&str] = &[
    "Space",
    "ArrowLeft",
    "ArrowRight",
    "ArrowUp",
    "ArrowDown",
    "Home",
    "End",
    "PageUp",
    "PageDown",
    "Backspace",
    "Delete",
    "Insert",
];

/// Keys that are never bound, with why.
const RESERVED_KEYS: &[(&str, &str)] = &[
    ("Escape", "Escape closes the overlay and dialogs"),
    ("Tab", "Tab moves the focus"),
    ("Enter", "Enter operates the focused control"),
];

/// The default letters of the 11th to 21st objects: the letters no other default binds.
const OBJECT_LETTERS: [&str; 11] = ["b", "c", "i", "m", "q", "s", "t", "v", "x", "y", "z"];
const OBJECT_DIGITS: [&str; 10] = ["1", "2", "3", "4", "5", "6", "7", "8", "9", "0"];

impl Action {
    /// Every action, in the order the overlay and the settings panel list them.
    pub fn all() -> Vec<Action> {
        let mut all = vec![
            Action::PlayPause,
            Action::FrameBack,
            Action::FrameForward,
            Action::FirstFrame,
            Action::LastFrame,
            Action::NextFlip,
            Action::NextClip,
            Action::PreviousClip,
            Action::MarkStart,
            Action::MarkEnd,
            Action::LabelMode,
            Action::CauseTrafficLight,
            Action::CauseStopSign,
            Action::CauseOther,
            Action::CauseNone,
            Action::Ambiguous,
            Action::Undo,
            Action::History,
            Action::WhatIfRemoveHovered,
            Action::WhatIfReset,
            Action::GroundTruthBoxes,
            Action::Help,
        ];
        all.extend((1..=OBJECT_KEYS).map(Action::Object));
        all
    }

    /// The wire name: `play-pause`, `object-3`.
    pub fn name(self) -> String {
        let fixed = match self {
            Action::PlayPause => "play-pause",
            Action::FrameBack => "frame-back",
            Action::FrameForward => "frame-forward",
            Action::FirstFrame => "first-frame",
            Action::LastFrame => "last-frame",
            Action::NextClip => "next-clip",
            Action::PreviousClip => "previous-clip",
            Action::NextFlip => "next-flip",
            Action::MarkStart => "mark-start",
            Action::MarkEnd => "mark-end",
            Action::LabelMode => "label-mode",
            Action::CauseTrafficLight => "cause-traffic-light",
            Action::CauseStopSign => "cause-stop-sign",
            Action::CauseOther => "cause-other",
            Action::CauseNone => "cause-none",
            Action::Ambiguous => "ambiguous",
            Action::Undo => "undo",
            Action::History => "history",
            Action::WhatIfRemoveHovered => "what-if-remove-hovered",
            Action::WhatIfReset => "what-if-reset",
            Action::GroundTruthBoxes => "ground-truth-boxes",
            Action::Help => "help",
            Action::Object(n) => return format!("object-{n}"),
        };
        fixed.to_owned()
    }

    /// The action a wire name names.
    pub fn parse(name: &str) -> Option<Action> {
        if let Some(n) = name.strip_prefix("object-") {
            // Digits only ("object-+3" and "object-03" are not names).
            if n.is_empty() || n.starts_with('0') || !n.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            return n
                .parse::<u8>()
                .ok()
                .filter(|n| (1..=OBJECT_KEYS).contains(n))
                .map(Action::Object);
        }
        Action::all()
            .into_iter()
            .find(|a| !matches!(a, Action::Object(_)) && a.name() == name)
    }

    /// The keys it has unless a user remapped it.
    pub fn default_keys(self) -> Vec<&'static str> {
        match self {
            Action::PlayPause => vec!["Space"],
            Action::FrameBack => vec!["ArrowLeft", "d", ","],
            Action::FrameForward => vec!["ArrowRight", "f", "."],
            Action::FirstFrame => vec!["Home"],
            Action::LastFrame => vec!["End"],
            Action::NextClip => vec!["j"],
            Action::PreviousClip => vec!["k"],
            Action::NextFlip => vec!["n"],
            Action::MarkStart => vec!["["],
            Action::MarkEnd => vec!["]"],
            Action::LabelMode => vec!["e"],
            Action::CauseTrafficLight => vec!["l"],
            Action::CauseStopSign => vec!["p"],
            Action::CauseOther => vec!["o"],
            // N is the next flip (issue 26); "nothing" moved to the minus key.
            Action::CauseNone => vec!["-"],
            Action::Ambiguous => vec!["a"],
            Action::Undo => vec!["u"],
            Action::History => vec!["h"],
            Action::WhatIfRemoveHovered => vec!["w"],
            Action::WhatIfReset => vec!["r"],
            Action::GroundTruthBoxes => vec!["g"],
            Action::Help => vec!["?"],
            Action::Object(n) => {
                let i = usize::from(n).saturating_sub(1);
                OBJECT_DIGITS
                    .get(i)
                    .or_else(|| OBJECT_LETTERS.get(i.wrapping_sub(OBJECT_DIGITS.len())))
                    .map(|k| vec![*k])
                    .unwrap_or_default()
            }
        }
    }

    /// What it does, in words.
    pub fn description(self) -> String {
        let fixed = match self {
            Action::PlayPause => {
                "play / pause (always: a focused checkbox or button never takes it)"
            }
            Action::FrameBack => "previous frame",
            Action::FrameForward => "next frame",
            Action::FirstFrame => "first frame",
            Action::LastFrame => "last frame",
            Action::NextClip => {
                "next clip in the clip list's order (its current filter and sort; the whole list, in the list's default order, when the clip was opened without one)"
            }
            Action::PreviousClip => "previous clip in the same order",
            Action::NextFlip => {
                "next flip frame: where removing one object (any object) turns the model's go into stop or stop into go"
            }
            Action::MarkStart => {
                "label: the driver stops from this frame (or drag the scrubber's handles)"
            }
            Action::MarkEnd => "label: the driver stops until this frame",
            Action::LabelMode => {
                "label mode on / off: in it a click on a box sets the risk object; outside it a click only inspects"
            }
            Action::CauseTrafficLight => "label: no object, a traffic light",
            Action::CauseStopSign => "label: no object, a stop sign",
            Action::CauseOther => "label: no object, another cause",
            Action::CauseNone => "label: nothing made the driver stop",
            Action::Ambiguous => "label: toggle ambiguous",
            Action::Undo => "undo the last label change",
            Action::History => "show the label's history",
            Action::WhatIfRemoveHovered => {
                "what-if: remove the hovered object (again: put it back)"
            }
            Action::WhatIfReset => "what-if: reset to no intervention",
            Action::GroundTruthBoxes => {
                "ground-truth boxes over a tracker's tracks (data sets made by causeway track)"
            }
            Action::Help => "this overlay; Esc closes it",
            Action::Object(n) => {
                return format!(
                    "object {n} of the track list (its key is on its row): in label mode sets it as the risk object; outside it, inspects it and shows a frame where it is visible"
                );
            }
        };
        fixed.to_owned()
    }

    /// What the action does with Shift held, if anything different.
    pub fn shift_does(self) -> Option<String> {
        match self {
            Action::FrameBack => Some(format!("{SHIFT_STEP} frames back")),
            Action::FrameForward => Some(format!("{SHIFT_STEP} frames forward")),
            Action::NextFlip => Some("the previous flip frame".into()),
            Action::Object(_) => Some("adds it to the risk objects (label mode)".into()),
            _ => None,
        }
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

/// Why a key or a map is refused. Each message names the thing and the reason.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyMapError {
    #[error("unknown action {name:?}: the actions are {known}")]
    UnknownAction { name: String, known: String },
    #[error(
        "action {action:?}: {key:?} is not a key name (a letter, a digit, one punctuation character, or one of {named})"
    )]
    BadKey {
        action: String,
        key: String,
        named: String,
    },
    #[error("action {action:?}: {key:?} cannot be bound: {why}")]
    ReservedKey {
        action: String,
        key: String,
        why: String,
    },
    #[error("action {action:?} has {count} keys; at most {MAX_KEYS_PER_ACTION}")]
    TooManyKeys { action: String, count: usize },
    #[error("key {key:?} is bound to both {first:?} and {second:?}: one key does one thing")]
    Conflict {
        key: String,
        first: String,
        second: String,
    },
}

/// A key name in its one spelling, or why it is none: a single letter in lower case, a digit,
/// one punctuation character, `Space` (also `" "` and `space`), or a named key (any case).
pub fn normalise_key(action: &str, key: &str) -> Result<String, KeyMapError> {
    if let Some((reserved, why)) = RESERVED_KEYS
        .iter()
        .find(|(r, _)| r.eq_ignore_ascii_case(key.trim()))
    {
        return Err(KeyMapError::ReservedKey {
            action: action.to_owned(),
            key: (*reserved).to_owned(),
            why: (*why).to_owned(),
        });
    }
    if key == " " {
        return Ok("Space".into());
    }
    let mut chars = key.chars();
    if let (Some(c), None) = (chars.next(), chars.next()) {
        if c.is_ascii_alphanumeric() {
            return Ok(c.to_ascii_lowercase().to_string());
        }
        if c.is_ascii_punctuation() {
            return Ok(c.to_string());
        }
    }
    NAMED_KEYS
        .iter()
        .find(|n| n.eq_ignore_ascii_case(key))
        .map(|n| (*n).to_owned())
        .ok_or_else(|| KeyMapError::BadKey {
            action: action.to_owned(),
            key: key.to_owned(),
            named: NAMED_KEYS.join(", "),
        })
}

/// The key a browser key event names, in [`normalise_key`]'s spelling: a letter or digit by
/// its physical key (`code` `KeyN`, `Digit3`, `Numpad3`), anything else by the character or
/// key name (`key`). `None` for a key no binding can name (Shift alone, F5, …).
pub fn key_of_event(key: &str, code: &str) -> Option<String> {
    let physical = code
        .strip_prefix("Key")
        .or_else(|| code.strip_prefix("Digit"))
        .or_else(|| code.strip_prefix("Numpad"));
    if let Some(p) = physical {
        let mut chars = p.chars();
        if let (Some(c), None) = (chars.next(), chars.next())
            && c.is_ascii_alphanumeric()
        {
            return Some(c.to_ascii_lowercase().to_string());
        }
    }
    normalise_key("", key).ok()
}

/// A validated map: every action with its keys, no key on two actions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyMap {
    bindings: BTreeMap<Action, Vec<String>>,
}

impl Default for KeyMap {
    fn default() -> Self {
        KeyMap::defaults()
    }
}

impl KeyMap {
    pub fn defaults() -> KeyMap {
        KeyMap {
            bindings: Action::all()
                .into_iter()
                .map(|a| (a, a.default_keys().into_iter().map(str::to_owned).collect()))
                .collect(),
        }
    }

    /// The defaults with `overrides` (action name → its keys; an empty list unbinds it)
    /// applied, validated: unknown actions, bad keys and conflicts are refused.
    pub fn with_overrides(
        overrides: &BTreeMap<String, Vec<String>>,
    ) -> Result<KeyMap, KeyMapError> {
        let mut map = KeyMap::defaults();
        for (name, keys) in overrides {
            let action = Action::parse(name).ok_or_else(|| KeyMapError::UnknownAction {
                name: name.clone(),
                known: known_actions(),
            })?;
            if keys.len() > MAX_KEYS_PER_ACTION {
                return Err(KeyMapError::TooManyKeys {
                    action: name.clone(),
                    count: keys.len(),
                });
            }
            let mut normalised: Vec<String> = Vec::with_capacity(keys.len());
            for k in keys {
                let k = normalise_key(name, k)?;
                if !normalised.contains(&k) {
                    normalised.push(k);
                }
            }
            map.bindings.insert(action, normalised);
        }
        map.check_conflicts()?;
        Ok(map)
    }

    fn check_conflicts(&self) -> Result<(), KeyMapError> {
        let mut owner: BTreeMap<&str, Action> = BTreeMap::new();
        // In the listing order, so the message names the earlier action first.
        for action in Action::all() {
            for key in self.keys(action) {
                if let Some(first) = owner.insert(key, action)
                    && first != action
                {
                    return Err(KeyMapError::Conflict {
                        key: key.clone(),
                        first: first.name(),
                        second: action.name(),
                    });
                }
            }
        }
        Ok(())
    }

    /// The keys of `action` (empty when unbound).
    pub fn keys(&self, action: Action) -> &[String] {
        self.bindings.get(&action).map_or(&[], Vec::as_slice)
    }

    /// The action a key (in [`normalise_key`]'s spelling) does.
    pub fn action_of(&self, key: &str) -> Option<Action> {
        self.bindings
            .iter()
            .find(|(_, keys)| keys.iter().any(|k| k == key))
            .map(|(a, _)| *a)
    }

    /// The key shown for the object at 0-based `position` of the track list: its first.
    pub fn object_key(&self, position: usize) -> Option<&str> {
        let n = u8::try_from(position + 1).ok()?;
        self.keys(Action::Object(n)).first().map(String::as_str)
    }

    /// Which 0-based track-list position a key selects.
    pub fn object_position(&self, key: &str) -> Option<usize> {
        match self.action_of(key)? {
            Action::Object(n) => Some(usize::from(n) - 1),
            _ => None,
        }
    }

    /// The actions whose keys differ from the defaults, with their keys: what is stored.
    pub fn overrides(&self) -> BTreeMap<String, Vec<String>> {
        let defaults = KeyMap::defaults();
        self.bindings
            .iter()
            .filter(|(a, keys)| defaults.keys(**a) != keys.as_slice())
            .map(|(a, keys)| (a.name(), keys.clone()))
            .collect()
    }

    /// Every action's keys by wire name.
    pub fn by_name(&self) -> BTreeMap<String, Vec<String>> {
        self.bindings
            .iter()
            .map(|(a, keys)| (a.name(), keys.clone()))
            .collect()
    }

    /// The wire form: the map in effect and which actions differ from the defaults.
    pub fn to_wire(&self) -> KeyBindings {
        KeyBindings {
            bindings: self.by_name(),
            customised: self.overrides().into_keys().collect(),
        }
    }
}

fn known_actions() -> String {
    let fixed: Vec<String> = Action::all()
        .into_iter()
        .filter(|a| !matches!(a, Action::Object(_)))
        .map(|a| a.name())
        .collect();
    format!("{}, object-1 … object-{OBJECT_KEYS}", fixed.join(", "))
}

/// A key as the overlay prints it: `Space`, `←`, `N`, `?`.
pub fn key_label(key: &str) -> String {
    match key {
        "ArrowLeft" => "←".into(),
        "ArrowRight" => "→".into(),
        "ArrowUp" => "↑".into(),
        "ArrowDown" => "↓".into(),
        k if k.chars().count() == 1 => k.to_uppercase(),
        k => k.to_owned(),
    }
}

/// `GET /api/preferences/keys`, and the answer to a PUT or DELETE.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct KeyBindings {
    /// Every action (wire name, e.g. `play-pause`, `object-3`) with its keys in effect for
    /// this user.
    pub bindings: BTreeMap<String, Vec<String>>,
    /// The actions whose keys this user changed from the defaults.
    pub customised: Vec<String>,
}

/// `PUT /api/preferences/keys`: action name → its keys (an empty list unbinds it). Actions
/// left out keep their defaults; the whole map must stay free of conflicts.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct KeyBindingsUpdate {
    pub bindings: BTreeMap<String, Vec<String>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn over(pairs: &[(&str, &[&str])]) -> BTreeMap<String, Vec<String>> {
        pairs
            .iter()
            .map(|(a, ks)| {
                (
                    (*a).to_owned(),
                    ks.iter().map(|k| (*k).to_owned()).collect(),
                )
            })
            .collect()
    }

    #[test]
    fn the_defaults_bind_the_issue_keys_with_no_key_on_two_actions() {
        let map = KeyMap::defaults();
        assert!(map.check_conflicts().is_ok());
        assert_eq!(map.action_of("Space"), Some(Action::PlayPause));
        for (k, a) in [
            ("ArrowLeft", Action::FrameBack),
            ("d", Action::FrameBack),
            ("ArrowRight", Action::FrameForward),
            ("f", Action::FrameForward),
            ("j", Action::NextClip),
            ("k", Action::PreviousClip),
            ("n", Action::NextFlip),
            ("?", Action::Help),
        ] {
            assert_eq!(map.action_of(k), Some(a), "{k}");
        }
        // The objects keep issue 25's keys: 1–9, 0, then the free letters.
        assert_eq!(map.object_key(0), Some("1"));
        assert_eq!(map.object_key(9), Some("0"));
        assert_eq!(map.object_key(10), Some("b"));
        assert_eq!(map.object_key(20), Some("z"));
        assert_eq!(map.object_key(21), None);
        assert_eq!(map.object_position("c"), Some(11));
        assert_eq!(map.object_position("j"), None);
        assert!(map.overrides().is_empty());
        assert!(map.to_wire().customised.is_empty());
    }

    #[test]
    fn every_action_name_round_trips_and_unknown_names_are_refused() {
        for a in Action::all() {
            assert_eq!(Action::parse(&a.name()), Some(a), "{a}");
        }
        for bad in [
            "object-0",
            "object-22",
            "object-03",
            "object-",
            "Play-Pause",
            "jump",
        ] {
            assert_eq!(Action::parse(bad), None, "{bad}");
        }
        let e = KeyMap::with_overrides(&over(&[("jump", &["q"])])).expect_err("an unknown action");
        assert!(matches!(e, KeyMapError::UnknownAction { .. }));
        let text = e.to_string();
        assert!(
            text.contains("\"jump\"") && text.contains("play-pause"),
            "{text}"
        );
    }

    #[test]
    fn a_remap_that_puts_one_key_on_two_actions_is_refused_naming_both() {
        // P is the stop-sign cause by default.
        let e = KeyMap::with_overrides(&over(&[("play-pause", &["p"])])).expect_err("a conflict");
        assert_eq!(
            e,
            KeyMapError::Conflict {
                key: "p".into(),
                first: "play-pause".into(),
                second: "cause-stop-sign".into()
            }
        );
        // Moving the stop sign away in the same map makes it valid.
        let map = KeyMap::with_overrides(&over(&[
            ("play-pause", &["p"]),
            ("cause-stop-sign", &["Space"]),
        ]))
        .expect("a swap is valid");
        assert_eq!(map.action_of("p"), Some(Action::PlayPause));
        assert_eq!(map.action_of("Space"), Some(Action::CauseStopSign));
        assert_eq!(
            map.overrides().into_keys().collect::<Vec<_>>(),
            ["cause-stop-sign", "play-pause"]
        );
    }

    #[test]
    fn keys_are_normalised_and_bad_or_reserved_keys_are_refused() {
        let map = KeyMap::with_overrides(&over(&[
            ("next-flip", &["N", "n", " "]),
            ("object-11", &["PageDown"]),
            ("play-pause", &["arrowup"]),
        ]))
        .expect("valid");
        assert_eq!(map.keys(Action::NextFlip), ["n", "Space"]);
        assert_eq!(map.keys(Action::PlayPause), ["ArrowUp"]);
        assert_eq!(map.object_position("PageDown"), Some(10));
        assert!(matches!(
            KeyMap::with_overrides(&over(&[("help", &["Escape"])])),
            Err(KeyMapError::ReservedKey { .. })
        ));
        assert!(matches!(
            KeyMap::with_overrides(&over(&[("help", &["Ctrl+S"])])),
            Err(KeyMapError::BadKey { .. })
        ));
        assert!(matches!(
            KeyMap::with_overrides(&over(&[("help", &["1", "2", "3", "4", "5"])])),
            Err(KeyMapError::TooManyKeys { .. })
        ));
        // An empty list unbinds: its old key is free for another action.
        let map =
            KeyMap::with_overrides(&over(&[("next-flip", &[]), ("help", &["n"])])).expect("valid");
        assert!(map.keys(Action::NextFlip).is_empty());
        assert_eq!(map.action_of("n"), Some(Action::Help));
    }

    #[test]
    fn a_key_event_is_read_by_its_physical_key_for_letters_and_digits() {
        assert_eq!(key_of_event("N", "KeyN").as_deref(), Some("n"));
        assert_eq!(key_of_event("!", "Digit1").as_deref(), Some("1"));
        assert_eq!(key_of_event("0", "Numpad0").as_deref(), Some("0"));
        assert_eq!(key_of_event("?", "Slash").as_deref(), Some("?"));
        assert_eq!(key_of_event(" ", "Space").as_deref(), Some("Space"));
        assert_eq!(
            key_of_event("ArrowLeft", "ArrowLeft").as_deref(),
            Some("ArrowLeft")
        );
        assert_eq!(key_of_event("Shift", "ShiftLeft"), None);
        assert_eq!(key_of_event("Escape", "Escape"), None);
        assert_eq!(key_label("ArrowLeft"), "←");
        assert_eq!(key_label("n"), "N");
    }
}
