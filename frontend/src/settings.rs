//! The user's key map (issue 26 item 5): loaded from the server once per login, shared as a
//! context, listed by the `?` overlay, and edited on the settings page (`/settings`).
//!
//! Why it is shaped so: the map and its rules are core's ([`causeway_core::keymap`]), so the
//! panel refuses exactly what the server refuses, before sending. The map is one signal
//! ([`KeyMapCtx`]) that the clip view's handler and every key hint read, so a saved change
//! applies at once, without a reload; the server stores it per user, so the same login in
//! another browser gets it too. Editing works on a draft: a key is captured by pressing it
//! ("press the new key"), a key another action holds is refused and named (never silently
//! moved), and nothing reaches the server until Save. Reset deletes the stored map.

use std::collections::BTreeMap;

use causeway_core::keymap::{
    Action, KeyBindings, KeyBindingsUpdate, KeyMap, OBJECT_KEYS, key_label, key_of_event,
};
use leptos::prelude::*;
use leptos::task::spawn_local;
use web_sys::KeyboardEvent;

use crate::api;
use crate::session::session;

const KEYS_API: &str = "/api/preferences/keys";

thread_local! {
    // The context, also for key handlers: a window listener runs outside any reactive owner,
    // where `use_context` finds nothing (and would silently answer the defaults).
    static CONTEXT: std::cell::Cell<Option<KeyMapCtx>> = const { std::cell::Cell::new(None) };
}

fn context() -> Option<KeyMapCtx> {
    CONTEXT.with(|c| c.get()).or_else(use_context::<KeyMapCtx>)
}

/// The key map in effect, shared by every page.
#[derive(Debug, Clone, Copy)]
pub struct KeyMapCtx {
    pub map: RwSignal<KeyMap>,
    /// The actions this user changed from the defaults (as the server last said).
    pub customised: RwSignal<Vec<String>>,
    /// Whose map is loaded (so a login as someone else reloads it).
    loaded_for: RwSignal<Option<String>>,
    /// The settings page waits for a key to bind: no shortcut may take it.
    capturing: RwSignal<bool>,
}

/// Provides the key map context and loads the logged-in user's map whenever the user changes.
/// Call once, after the session context is provided.
pub fn provide_keymap() {
    let ctx = KeyMapCtx {
        map: RwSignal::new(KeyMap::defaults()),
        customised: RwSignal::new(Vec::new()),
        loaded_for: RwSignal::new(None),
        capturing: RwSignal::new(false),
    };
    provide_context(ctx);
    CONTEXT.with(|c| c.set(Some(ctx)));
    let session = session();
    Effect::new(move |_| {
        let user = session
            .info
            .with(|i| i.as_ref().and_then(|i| i.user.clone()));
        if user == ctx.loaded_for.get_untracked() {
            return;
        }
        ctx.loaded_for.set(user.clone());
        if user.is_none() {
            ctx.map.set(KeyMap::defaults());
            ctx.customised.set(Vec::new());
            return;
        }
        spawn_local(async move {
            if let Ok(b) = api::get::<KeyBindings>(KEYS_API).await {
                apply(ctx, &b);
            }
        });
    });
}

/// Takes the server's answer as the map in effect (it was validated there; a map this build
/// cannot read keeps the defaults).
fn apply(ctx: KeyMapCtx, b: &KeyBindings) {
    ctx.map
        .set(KeyMap::with_overrides(&b.bindings).unwrap_or_default());
    ctx.customised.set(b.customised.clone());
}

/// A key's name as a hint prints it (`b`, `1`, `Insert`): shown with `{}` or turned into a
/// `String`; a type of its own so a hint cannot mix it up with other text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyName(pub String);

impl std::fmt::Display for KeyName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<KeyName> for String {
    fn from(k: KeyName) -> String {
        k.0
    }
}

/// The key map in effect, read without tracking (the defaults outside the app's context).
pub fn keymap() -> KeyMap {
    context().map(|c| c.map.get_untracked()).unwrap_or_default()
}

/// The key map in effect, tracked: a hint that reads it follows a remap.
pub fn keymap_tracked() -> KeyMap {
    context().map(|c| c.map.get()).unwrap_or_default()
}

/// Is this key press the help key of the map in effect (and no key is being captured)?
pub fn is_help_key(ev: &KeyboardEvent) -> bool {
    let capturing = context().is_some_and(|c| c.capturing.get_untracked());
    !capturing
        && key_of_event(&ev.key(), &ev.code())
            .and_then(|k| keymap().action_of(&k))
            .is_some_and(|a| a == Action::Help)
}

/// The keys of an action as printed: "← / D / ,", or "none" when unbound.
pub fn keys_text(map: &KeyMap, action: Action) -> String {
    let keys = map.keys(action);
    if keys.is_empty() {
        "none".into()
    } else {
        keys.iter()
            .map(|k| key_label(k))
            .collect::<Vec<_>>()
            .join(" / ")
    }
}

/// The first key of an action as printed, for a button's hint ("next clip (J)").
pub fn key_hint(action: Action) -> String {
    keymap_tracked()
        .keys(action)
        .first()
        .map(|k| key_label(k))
        .unwrap_or_else(|| "no key".into())
}

/// The `?` overlay: the map in effect, one row per action; the objects' keys in one row.
#[component]
pub fn KeyboardHelp() -> impl IntoView {
    let session = session();
    let rows = move || {
        let map = keymap_tracked();
        let mut rows: Vec<(String, String)> = Vec::new();
        for a in Action::all() {
            if matches!(a, Action::Object(_) | Action::MarkEnd) {
                continue;
            }
            if a == Action::MarkStart {
                // One row for the pair, as the labellers know it: "[ / ]".
                rows.push((
                    format!(
                        "{} / {}",
                        keys_text(&map, Action::MarkStart),
                        keys_text(&map, Action::MarkEnd)
                    ),
                    "label: the driver stops from / until this frame (or drag the scrubber's handles)".into(),
                ));
                continue;
            }
            let what = match a.shift_does() {
                Some(s) => format!("{}; with Shift: {s}", a.description()),
                None => a.description(),
            };
            rows.push((keys_text(&map, a), what));
        }
        let objects: Vec<String> = (1..=OBJECT_KEYS)
            .filter_map(|n| map.keys(Action::Object(n)).first().map(|k| key_label(k)))
            .collect();
        rows.push((
            objects.join(" "),
            "each object's own key for the whole clip, in the order of the track list (its key is on its row): in label mode it sets the risk object (Shift adds it); outside it, inspects the object and shows a frame where it is visible".into(),
        ));
        rows
    };
    view! {
        <div class="overlay" on:click=move |_| session.help_open.set(false)>
            <div class="dialog" data-testid="help" on:click=|ev| ev.stop_propagation()>
                <h2>"Keyboard shortcuts"</h2>
                <table class="keys">
                    {move || rows().into_iter().map(|(k, what)| view! {
                        <tr data-testid="help-row"><td><kbd>{k}</kbd></td><td>{what}</td></tr>
                    }).collect_view()}
                </table>
                <p class="hint">
                    "These are your keys: change them under "
                    <a href="/settings" on:click=move |_| session.help_open.set(false)>"Settings"</a>
                    ". Esc closes this."
                </p>
            </div>
        </div>
    }
}

/// A refusal of the draft, worded for the row it happened on.
fn conflict_text(map: &KeyMap, action: Action, key: &str) -> Option<String> {
    let holder = map.action_of(key).filter(|h| *h != action)?;
    Some(format!(
        "{} is already the key of “{}” ({}): change that one first, or pick another key.",
        key_label(key),
        holder.description(),
        holder.name()
    ))
}

/// `/settings`: every action with its keys; change, clear, save, reset.
#[component]
pub fn SettingsPage() -> impl IntoView {
    let ctx = expect_context::<KeyMapCtx>();
    let session = session();
    let draft = RwSignal::new(ctx.map.get_untracked());
    // The saved map may arrive after the page opened: the draft follows it until edited.
    let edited = RwSignal::new(false);
    Effect::new(move |_| {
        let saved = ctx.map.get();
        if !edited.get_untracked() {
            draft.set(saved);
        }
    });
    let capturing = RwSignal::new(None::<Action>);
    Effect::new(move |_| ctx.capturing.set(capturing.get().is_some()));
    on_cleanup(move || ctx.capturing.set(false));
    let problem = RwSignal::new(None::<(Action, String)>);
    let status = RwSignal::new(None::<(bool, String)>);
    let busy = RwSignal::new(false);

    let set_keys = move |action: Action, keys: Vec<String>| {
        let mut overrides: BTreeMap<String, Vec<String>> = draft.get_untracked().by_name();
        overrides.insert(action.name(), keys);
        match KeyMap::with_overrides(&overrides) {
            Ok(m) => {
                draft.set(m);
                edited.set(true);
                problem.set(None);
                status.set(None);
            }
            Err(e) => problem.set(Some((action, e.to_string()))),
        }
    };
    // While capturing, the next key press is the new key (Esc cancels); it never reaches the
    // app's own shortcuts (`?` opening the overlay).
    let capture = window_event_listener(leptos::ev::keydown, move |ev| {
        let Some(action) = capturing.get_untracked() else {
            return;
        };
        ev.prevent_default();
        ev.stop_immediate_propagation();
        if ev.key() == "Escape" {
            capturing.set(None);
            return;
        }
        let Some(key) = key_of_event(&ev.key(), &ev.code()) else {
            if !matches!(ev.key().as_str(), "Shift" | "Control" | "Alt" | "Meta") {
                problem.set(Some((
                    action,
                    format!("{:?} cannot be a shortcut: pick a letter, a digit, one punctuation key, Space, an arrow, Home, End, PageUp, PageDown, Backspace, Delete or Insert.", ev.key()),
                )));
                capturing.set(None);
            }
            return;
        };
        capturing.set(None);
        let map = draft.get_untracked();
        if let Some(text) = conflict_text(&map, action, &key) {
            problem.set(Some((action, text)));
            return;
        }
        set_keys(action, vec![key]);
    });
    on_cleanup(move || capture.remove());

    let save = move |_| {
        busy.set(true);
        let body = KeyBindingsUpdate {
            bindings: draft.get_untracked().overrides(),
        };
        spawn_local(async move {
            match api::send::<_, KeyBindings>(api::Method::Put, KEYS_API, &body).await {
                Ok(b) => {
                    apply(ctx, &b);
                    edited.set(false);
                    status.set(Some((
                        true,
                        "Saved. Your keys follow your login to any browser.".into(),
                    )));
                }
                Err(e) => status.set(Some((false, format!("Not saved: {}", e.message)))),
            }
            busy.set(false);
        });
    };
    let reset = move |_| {
        busy.set(true);
        spawn_local(async move {
            match api::send::<_, KeyBindings>(api::Method::Delete, KEYS_API, &serde_json::json!({}))
                .await
            {
                Ok(b) => {
                    apply(ctx, &b);
                    edited.set(false);
                    draft.set(KeyMap::defaults());
                    problem.set(None);
                    status.set(Some((
                        true,
                        "Reset: every key is back to its default.".into(),
                    )));
                }
                Err(e) => status.set(Some((false, format!("Not reset: {}", e.message)))),
            }
            busy.set(false);
        });
    };
    let discard = move |_| {
        draft.set(ctx.map.get_untracked());
        edited.set(false);
        problem.set(None);
        status.set(None);
    };
    let who = move || {
        session
            .info
            .with(|i| i.as_ref().and_then(|i| i.user.clone()))
            .unwrap_or_default()
    };
    let rows = Action::all()
        .into_iter()
        .map(|action| {
            let name = action.name();
            let what = match action.shift_does() {
                Some(s) => format!("{} · Shift: {s}", action.description()),
                None => action.description(),
            };
            let is_default = move || {
                draft.with(|d| d.keys(action) == KeyMap::defaults().keys(action))
            };
            let row_problem = move || problem.get().filter(|(a, _)| *a == action).map(|(_, t)| t);
            view! {
                <tr data-testid="binding-row" data-action=name.clone()
                    class:capturing=move || capturing.get() == Some(action)
                    class:changed=move || !is_default()>
                    <td class="what">{what}</td>
                    <td class="keys-cell">
                        {move || {
                            let keys = draft.with(|d| d.keys(action).to_vec());
                            if keys.is_empty() {
                                view! { <span class="meta" data-testid="binding-keys" data-keys="">"no key"</span> }.into_any()
                            } else {
                                let joined = keys.join(" ");
                                view! { <span data-testid="binding-keys" data-keys=joined>
                                    {keys.iter().map(|k| view! { <kbd>{key_label(k)}</kbd> }).collect_view()}
                                </span> }.into_any()
                            }
                        }}
                        {move || row_problem().map(|t| view! { <p class="error conflict" data-testid="binding-conflict">{t}</p> })}
                    </td>
                    <td class="row-actions">
                        <button data-testid="binding-change" on:click=move |_| { problem.set(None); capturing.set(Some(action)); }>
                            {move || if capturing.get() == Some(action) { "press the new key… (Esc cancels)" } else { "change" }}
                        </button>
                        <button data-testid="binding-clear" title="no key for this action" on:click=move |_| set_keys(action, Vec::new())>"clear"</button>
                        <button data-testid="binding-default" title="this action's default keys"
                            prop:disabled=is_default
                            on:click=move |_| set_keys(action, action.default_keys().into_iter().map(str::to_owned).collect())>"default"</button>
                    </td>
                </tr>
            }
        })
        .collect_view();
    view! {
        <section class="settings" data-testid="settings">
            <div class="settings-head">
                <h1>"Keys"</h1>
                <p class="meta">{move || format!("The clip view's shortcuts for {}: stored on the server, so they follow this login to any browser. Press “change”, then the new key. One key does one thing: a key that another action has is refused.", who())}</p>
                <div class="settings-actions">
                    <button class="primary" data-testid="keys-save" prop:disabled=move || busy.get() || !edited.get() on:click=save>"Save"</button>
                    <button data-testid="keys-discard" prop:disabled=move || !edited.get() on:click=discard>"Discard changes"</button>
                    <button data-testid="keys-reset" prop:disabled=busy on:click=reset>"Reset to defaults"</button>
                    {move || edited.get().then(|| view! { <span class="meta" data-testid="keys-unsaved">"unsaved changes"</span> })}
                    {move || status.get().map(|(ok, t)| view! { <span class=if ok { "ok" } else { "error" } data-testid="keys-status">{t}</span> })}
                </div>
            </div>
            <table class="bindings">
                <thead><tr><th>"action"</th><th>"keys"</th><th></th></tr></thead>
                <tbody>{rows}</tbody>
            </table>
        </section>
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_another_action_holds_is_refused_and_named() {
        let map = KeyMap::defaults();
        let text = conflict_text(&map, Action::PlayPause, "n").expect("a conflict");
        assert!(
            text.contains("next-flip") && text.starts_with("N "),
            "{text}"
        );
        // Its own key is no conflict.
        assert_eq!(conflict_text(&map, Action::NextFlip, "n"), None);
        assert_eq!(conflict_text(&map, Action::NextFlip, ";"), None);
        assert_eq!(keys_text(&map, Action::FrameBack), "← / D / ,");
    }
}
