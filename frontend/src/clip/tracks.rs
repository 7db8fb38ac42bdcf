//! The track sidebar: every object of the clip, one row each — its fixed key, colour and
//! number, category, the frames where it is visible, its ground-truth and predicted role, and
//! a jump to its frames — plus the pure rules those rows are made of (an object's key, its
//! visible frame runs, the "not in this frame" sentence), tested natively.
//!
//! Why it is shaped so: an object keeps *one* key, colour and number for the whole clip,
//! whatever the frame (issue 25: keys that meant "the n-th object of this window" picked
//! different objects on different frames). Keys follow the clip's track-list order, the order
//! colours follow ([`crate::format::colour_in_clip`]): the user's key map's `object-N`
//! ([`causeway_core::keymap`]; by default 1–9, 0, then the letters no other shortcut binds);
//! objects past those are reached from their row here. Frames in words are 1-based, as the
//! screen counts them.

use causeway_core::TrackId;
use causeway_core::api::TrackInfo;
use leptos::prelude::*;

use super::ClipState;

/// The runs of consecutive frames (0-based, inclusive) in `frames`, in order.
pub fn visible_runs(frames: impl IntoIterator<Item = u32>) -> Vec<(u32, u32)> {
    let mut sorted: Vec<u32> = frames.into_iter().collect();
    sorted.sort_unstable();
    sorted.dedup();
    let mut runs: Vec<(u32, u32)> = Vec::new();
    for f in sorted {
        match runs.last_mut() {
            Some((_, end)) if *end + 1 == f => *end = f,
            _ => runs.push((f, f)),
        }
    }
    runs
}

/// Runs in words, 1-based as on screen: "11–28", "1–20, 25", "none".
pub fn runs_words(runs: &[(u32, u32)]) -> String {
    if runs.is_empty() {
        return "none".into();
    }
    runs.iter()
        .map(|&(a, b)| {
            if a == b {
                format!("{}", a + 1)
            } else {
                format!("{}–{}", a + 1, b + 1)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// "frames 11–28" / "frame 7" / "no frame".
pub fn frames_phrase(runs: &[(u32, u32)]) -> String {
    match runs {
        [] => "no frame".into(),
        [(a, b)] if a == b => format!("frame {}", a + 1),
        _ => format!("frames {}", runs_words(runs)),
    }
}

/// The sentence for a ground-truth object outside the shown frame: "pedestrian 2 is not in
/// this frame — visible in frames 11–28".
pub fn out_of_frame_sentence(name: &str, runs: &[(u32, u32)]) -> String {
    if runs.is_empty() {
        format!("{name} is not in this frame — it has a box in no frame of the clip")
    } else {
        format!(
            "{name} is not in this frame — visible in {}",
            frames_phrase(runs)
        )
    }
}

/// The visible runs of a track.
pub fn track_runs(t: &TrackInfo) -> Vec<(u32, u32)> {
    visible_runs(t.boxes.iter().map(|b| b.frame))
}

/// The frame a jump to an object goes to: the current frame when it is visible there, else
/// its visible frame nearest the current one (the earlier on a tie).
pub fn nearest_visible(runs: &[(u32, u32)], current: u32) -> Option<u32> {
    runs.iter()
        .map(|&(a, b)| current.clamp(a, b))
        .min_by_key(|&f| (f.abs_diff(current), f))
}

#[component]
pub fn TrackList(s: ClipState) -> impl IntoView {
    let rows: Vec<(TrackId, Vec<(u32, u32)>)> = s
        .detail
        .with_value(|d| d.tracks.iter().map(|t| (t.id, track_runs(t))).collect());
    let judged_pred = s.detail.with_value(|d| {
        d.results
            .as_ref()
            .and_then(|r| r.judgement.labelled.then_some(r.judgement.predicted))
            .flatten()
    });
    let count = rows.len();
    let body = rows
        .into_iter()
        .map(|(id, runs)| {
            let key = s.key_of(id);
            let colour = s.colour(id);
            let number = s.track_number(id);
            let category = s
                .category(id)
                .map(crate::format::category)
                .unwrap_or_else(|| "object".into());
            let frames = runs_words(&runs);
            let runs_for_jump = runs.clone();
            let visible_now = {
                let runs = runs.clone();
                move || {
                    let f = s.frame.get();
                    runs.iter().any(|&(a, b)| (a..=b).contains(&f))
                }
            };
            // Its ground-truth role (the label in effect) and its predicted role (the model's
            // answer in the shown window, and at the judged frame).
            let gt_role = move || s.label.state.with(|l| l.risk_objects.contains(&id));
            let pred_here = move || {
                s.window
                    .with(|w| w.as_ref().and_then(|w| w.abstaining_risk_object))
                    == Some(id)
            };
            let pred_judged = judged_pred == Some(id);
            let jump = move |_| {
                s.playing.set(false);
                if let Some(f) = nearest_visible(&runs_for_jump, s.frame.get_untracked()) {
                    s.frame.set(f);
                }
                s.hover.set(Some(id));
                crate::clip::label::give_focus_back();
            };
            let title = format!(
                "{category} {number}: visible in {}; {}",
                frames_phrase(&runs),
                key.as_ref()
                    .map(|k| format!("key {k}"))
                    .unwrap_or_else(|| "no key (past the keys: use this row)".into())
            );
            view! {
                <tr class="object-row" data-testid="track-row" data-track=id.0
                    class:hover=move || s.hover.get() == Some(id)
                    class:absent=move || !visible_now()
                    on:mouseenter=move |_| s.hover.set(Some(id)) on:mouseleave=move |_| s.hover.set(None)>
                    <td><kbd data-testid="track-key">{key.map(String::from).unwrap_or_else(|| "–".into())}</kbd></td>
                    <td class="who"><span class="swatch" style:background=colour></span>" "<span class="num">{number}</span>" "{category}</td>
                    <td class="frames num" data-testid="track-frames">{frames}</td>
                    <td class="roles" data-testid="track-roles" data-gt=move || gt_role().to_string()
                        data-pred-here=move || pred_here().to_string() data-pred-judged=pred_judged.to_string()
                        title="GT: a risk object of the label in effect · pred: the model's answer in the shown window · pred@J: its answer at the judged frame">
                        {move || gt_role().then(|| view! { <span class="role gt">"GT"</span> })}
                        {move || match (pred_here(), pred_judged) {
                            (true, _) => Some("pred"),
                            (false, true) => Some("pred@J"),
                            (false, false) => None,
                        }.map(|t| view! { <span class="role pred">{t}</span> })}
                    </td>
                    <td><button class="jump" data-testid="track-jump" title=title aria-label="show a frame where it is visible" on:click=jump>"›"</button></td>
                </tr>
            }
        })
        .collect_view();
    view! {
        <details class="track-list" data-testid="track-list" open>
            <summary>{format!("Objects of the clip ({count}) — one key, colour and number each")}</summary>
            <div class="track-scroll">
                <table>
                    <thead><tr><th>"key"</th><th>"object"</th><th>"visible in frames"</th><th>"role"</th><th></th></tr></thead>
                    <tbody>{body}</tbody>
                </table>
            </div>
        </details>
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visible_frames_read_as_one_based_runs() {
        let runs = visible_runs([12, 10, 11, 13, 27, 0]);
        assert_eq!(runs, [(0, 0), (10, 13), (27, 27)]);
        assert_eq!(runs_words(&runs), "1, 11–14, 28");
        assert_eq!(
            out_of_frame_sentence("pedestrian 2", &visible_runs(10..=27)),
            "pedestrian 2 is not in this frame — visible in frames 11–28"
        );
        assert_eq!(frames_phrase(&[(6, 6)]), "frame 7");
    }

    #[test]
    fn a_jump_goes_to_the_nearest_frame_where_the_object_is() {
        let runs = [(0, 19), (25, 29)];
        assert_eq!(nearest_visible(&runs, 26), Some(26));
        assert_eq!(nearest_visible(&runs, 21), Some(19));
        assert_eq!(nearest_visible(&runs, 23), Some(25));
        assert_eq!(nearest_visible(&[], 3), None);
    }
}
