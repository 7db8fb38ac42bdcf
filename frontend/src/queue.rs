//! The disagreement queue (`/queue`, issue 26 item 3): clips where the model and a reviewer's
//! label disagree, clips where two reviewers disagree, the caller's blind second labels to do,
//! and for an admin the adjudication buttons and the double-labelling setting.
//!
//! Why it is shaped so: one request (`GET /api/disagreements`) brings everything the page shows,
//! so the lists cannot be of different moments; an adjudication or a new share reloads it. The
//! model's side is always worded as the model's ("the model picks #3"), beside the label, and
//! each row says which measure ranks it (the score gap for a risk-object disagreement,
//! |P(go) − threshold| for go/stop), because the two are not the same number. Blindness is
//! the server's: this page shows what it is sent. [`BlindBanner`] is the clip view's notice
//! that the clip is a blind second label.

use causeway_core::agreement::{
    AdjudicateRequest, Adjudication, AdjudicationPick, DisagreementQueue, DoubleLabelSettings,
    DoubleLabelStatus, DoubleLabelUpdate, ModelDisagreement, ModelDisagreementKind,
    ReviewerDisagreement,
};
use causeway_core::api::{ClipKey, LabelCause, LabelState, LabelUpdate, ModelInfo, Role};
use causeway_core::{Cause, TrackId};
use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;
use crate::route;
use crate::session::session;

/// A label in words: "#3", "#2 and #5", "a traffic light", "nothing (the driver went)".
pub fn label_words(state: &LabelState) -> String {
    match state.cause {
        Cause::Object => {
            let ids: Vec<String> = state
                .risk_objects
                .iter()
                .map(|t| format!("#{}", t.0))
                .collect();
            match ids.len() {
                0 => "an object".to_owned(),
                1 => format!("object {}", ids[0]),
                _ => format!("objects {}", ids.join(" and ")),
            }
        }
        Cause::TrafficLight => "a traffic light".to_owned(),
        Cause::StopSign => "a stop sign".to_owned(),
        Cause::Other => "something else".to_owned(),
        Cause::None => "nothing: the driver went".to_owned(),
    }
}

/// The model's answer in the model's words.
fn model_words(row: &ModelDisagreement) -> String {
    match row.kind {
        ModelDisagreementKind::GoStop => match row.model_p_go {
            Some(p) if p >= 0.5 => format!("the model says go (P(go) {p:.2})"),
            Some(p) => format!("the model says stop (P(go) {p:.2})"),
            None => "the model has no P(go) here".to_owned(),
        },
        ModelDisagreementKind::RiskObject => match row.model_pick {
            Some(t) => format!("the model picks #{}", t.0),
            None => "the model names no single object".to_owned(),
        },
    }
}

fn rank_words(row: &ModelDisagreement) -> (String, &'static str) {
    match row.kind {
        ModelDisagreementKind::RiskObject => (
            format!("gap {:.2}", row.rank_value),
            "the model's top risk score minus the next object's: how far its pick stands out",
        ),
        ModelDisagreementKind::GoStop => (
            format!("|P(go) − 0.5| {:.2}", row.rank_value),
            "how far the model's P(go) is from the 0.5 threshold: how sure it is of go or stop",
        ),
    }
}

#[component]
pub fn QueuePage() -> impl IntoView {
    let s = session();
    let loc = route::location();
    let queue = RwSignal::new(None::<Result<DisagreementQueue, api::ApiError>>);
    let notice = RwSignal::new(None::<Result<String, String>>);
    let models = crate::supervision::model_list();
    let reload = move || {
        let pairs = loc.pairs_untracked();
        let query: Vec<(String, String)> = ["dataset", "model"]
            .into_iter()
            .filter_map(|k| route::get(&pairs, k).map(|v| (k.to_owned(), v.to_owned())))
            .collect();
        spawn_local(async move {
            let url = if query.is_empty() {
                "/api/disagreements".to_owned()
            } else {
                format!("/api/disagreements?{}", route::encode_query(&query))
            };
            queue.set(Some(api::get(&url).await));
        });
    };
    // Loads the queue, and again whenever the model (or data set) in the address changes.
    Effect::new(move |_| {
        loc.query.track();
        reload();
    });
    let is_admin = move || s.role() == Some(Role::Admin);
    view! {
        <section class="queue" data-testid="queue-page">
            <h1>"Disagreements"</h1>
            <p class="meta">"Clips where the model and a reviewer's label disagree, and clips where two reviewers' labels disagree. Each row opens its clip."</p>
            <QueueModelPicker models=models />
            {move || notice.get().map(|n| match n {
                Ok(m) => view! { <p class="ok" data-testid="queue-notice">{m}</p> }.into_any(),
                Err(m) => view! { <p class="error" data-testid="queue-notice">{m}</p> }.into_any(),
            })}
            {move || match queue.get() {
                None => view! { <p class="loading">"Loading the queue…"</p> }.into_any(),
                Some(Err(e)) if e.status == 403 => view! {
                    <p class="empty">"The queue shows reviewers' labels side by side, so it is open to reviewers and admins. "{e.message}</p>
                }.into_any(),
                Some(Err(e)) => view! { <p class="error">{e.message}</p> }.into_any(),
                Some(Ok(q)) => view! {
                    <BlindList q=q.clone() />
                    <ReviewerList rows=q.reviewer_disagreements.clone() admin=is_admin() notice=notice reload=reload />
                    <ModelList q=q.clone() />
                    {is_admin().then(|| view! { <SharePanel settings=q.settings.clone() notice=notice reload=reload /> })}
                }.into_any(),
            }}
        </section>
    }
}

/// Which model's answers the first list holds (`?model=`, as on the clip grid).
#[component]
fn QueueModelPicker(models: RwSignal<Vec<ModelInfo>>) -> impl IntoView {
    let loc = route::location();
    view! {
        <label class="select-filter queue-model">
            <span>"Model"</span>
            <select
                data-testid="queue-model"
                on:change=move |ev| {
                    let pairs = route::with(&loc.pairs_untracked(), "model", &event_target_value(&ev));
                    route::replace_query(&pairs);
                }
            >
                <option value="" selected=move || route::get(&loc.pairs(), "model").is_none()>"first served model"</option>
                {move || {
                    let current = route::get(&loc.pairs(), "model").map(str::to_owned);
                    models
                        .get()
                        .into_iter()
                        .filter(|m| !m.stale)
                        .map(|m| {
                            let value: String = m.sha256.chars().take(12).collect();
                            let sel = current.as_deref().is_some_and(|c| c == value || c == m.name);
                            let label = crate::supervision::option_label(&m.name, &m.supervision);
                            view! { <option value=value selected=sel>{label}</option> }
                        })
                        .collect_view()
                }}
            </select>
        </label>
    }
}

#[component]
fn BlindList(q: DisagreementQueue) -> impl IntoView {
    (!q.blind_for_you.is_empty()).then(|| {
        let items = q
            .blind_for_you
            .iter()
            .map(|c| {
                let href = route::clip_path(c.id, &c.dataset, &c.clip);
                view! { <li><a href=href data-testid="blind-clip">{c.clip.to_string()}</a></li> }
            })
            .collect_view();
        view! {
            <div class="queue-block" data-testid="blind-list">
                <h2>{format!("Blind second labels for you ({})", q.blind_for_you.len())}</h2>
                <p class="meta">"Someone else labelled these clips first. Label them without seeing that label: it is shown to you once yours is saved."</p>
                <ul class="blind-list">{items}</ul>
            </div>
        }
    })
}

#[component]
fn ModelList(q: DisagreementQueue) -> impl IntoView {
    let model = q
        .model
        .as_ref()
        .map(|m| m.name.clone())
        .unwrap_or_else(|| "no model".into());
    let rows = q.model_disagreements.clone();
    let count = rows.len();
    let body = rows
        .into_iter()
        .map(|row| {
            let href = route::clip_path(row.id, &row.dataset, &row.clip);
            let (rank, rank_title) = rank_words(&row);
            let kind = match row.kind {
                ModelDisagreementKind::RiskObject => "risk object",
                ModelDisagreementKind::GoStop => "go / stop",
            };
            view! {
                <tr data-testid="model-row" data-clip=row.clip.to_string()>
                    <td><a href=href>{row.clip.to_string()}</a></td>
                    <td>{crate::format::words(row.scenario.as_str())}</td>
                    <td>{kind}</td>
                    <td>{format!("{} labelled {}", row.label.reviewer, label_words(&row.label.state))}</td>
                    <td>{model_words(&row)}</td>
                    <td class="num" title=rank_title>{rank}</td>
                </tr>
            }
        })
        .collect_view();
    view! {
        <div class="queue-block" data-testid="model-list">
            <h2>{format!("The model against a reviewer's label ({count})")}</h2>
            <p class="meta">{format!("Answers of {model} at each clip's judged window. Ranked by how sure the model is: for a risk object, its pick's risk score minus the next object's (gap); for go / stop, how far its P(go) is from 0.5. Largest first.")}</p>
            {if count == 0 {
                view! { <p class="empty">"No reviewed clip where the model disagrees with the label."</p> }.into_any()
            } else {
                view! {
                    <table class="queue-table model-table">
                        <thead><tr><th>"clip"</th><th>"scenario"</th><th>"on"</th><th>"reviewer's label (ground truth)"</th><th>"the model"</th><th title="what ranks the row">"rank"</th></tr></thead>
                        <tbody>{body}</tbody>
                    </table>
                }.into_any()
            }}
        </div>
    }
}

#[component]
fn ReviewerList(
    rows: Vec<ReviewerDisagreement>,
    admin: bool,
    notice: RwSignal<Option<Result<String, String>>>,
    reload: impl Fn() + Copy + Send + Sync + 'static,
) -> impl IntoView {
    let count = rows.len();
    let body = rows
        .into_iter()
        .map(|row| view! { <ReviewerRow row=row admin=admin notice=notice reload=reload /> })
        .collect_view();
    view! {
        <div class="queue-block" data-testid="reviewer-list">
            <h2>{format!("Two reviewers disagree ({count})")}</h2>
            <p class="meta">"A is the first label (the ground truth until an admin decides), B the blind second one."{admin.then_some(" Adjudicate: the label you pick, or the one you write, becomes the ground truth (audited).")}</p>
            {if count == 0 {
                view! { <p class="empty">"No open disagreement between two reviewers."</p> }.into_any()
            } else {
                view! {
                    <table class="queue-table">
                        <thead><tr><th>"clip"</th><th>"A (first)"</th><th>"B (blind second)"</th><th>"differ on"</th>{admin.then(|| view! { <th>"adjudicate"</th> })}</tr></thead>
                        <tbody>{body}</tbody>
                    </table>
                }.into_any()
            }}
        </div>
    }
}

#[component]
fn ReviewerRow(
    row: ReviewerDisagreement,
    admin: bool,
    notice: RwSignal<Option<Result<String, String>>>,
    reload: impl Fn() + Copy + Send + Sync + 'static,
) -> impl IntoView {
    let href = route::clip_path(row.id, &row.dataset, &row.clip);
    let differ = match (row.risk_object_differs, row.go_stop_differs) {
        (true, true) => "risk object and go / stop",
        (true, false) => "risk object",
        _ => "go / stop",
    };
    let writing = RwSignal::new(false);
    let new_cause = RwSignal::new("object".to_owned());
    let new_objects = RwSignal::new(String::new());
    let new_comment = RwSignal::new(String::new());
    let new_ambiguous = RwSignal::new(false);
    let id = row.id;
    let clip_name = row.clip.to_string();
    let (first_name, second_name) = (row.first.reviewer.clone(), row.second.reviewer.clone());
    let submit = move |pick: AdjudicationPick, label: Option<LabelUpdate>| {
        let clip_name = clip_name.clone();
        let who = match pick {
            AdjudicationPick::First => format!("{first_name}'s label"),
            AdjudicationPick::Second => format!("{second_name}'s label"),
            AdjudicationPick::New => "your label".to_owned(),
        };
        spawn_local(async move {
            let url = format!("/api/clips/{}/adjudication", id.0);
            match api::send::<_, Adjudication>(
                api::Method::Post,
                &url,
                &AdjudicateRequest { pick, label },
            )
            .await
            {
                Ok(done) => {
                    notice.set(Some(Ok(format!(
                        "Clip {clip_name}: {who} ({}) is now the ground truth, label version {}.",
                        label_words(&done.ground_truth),
                        done.ground_truth_version
                    ))));
                    reload();
                }
                Err(e) => notice.set(Some(Err(format!("Clip {clip_name}: {}", e.message)))),
            }
        });
    };
    let submit_new = {
        let submit = submit.clone();
        move || {
            let cause = LabelCause::parse(&new_cause.get_untracked()).unwrap_or(LabelCause::Object);
            let objects: Result<Vec<TrackId>, String> = new_objects
                .get_untracked()
                .split([',', ' '])
                .filter(|s| !s.trim().is_empty())
                .map(|s| {
                    s.trim()
                        .trim_start_matches('#')
                        .parse::<u32>()
                        .map(TrackId)
                        .map_err(|_| format!("{s:?} is not an object number"))
                })
                .collect();
            match objects {
                Err(m) => notice.set(Some(Err(m))),
                Ok(risk_objects) => submit(
                    AdjudicationPick::New,
                    Some(LabelUpdate {
                        risk_objects: if cause == LabelCause::Object {
                            risk_objects
                        } else {
                            Vec::new()
                        },
                        cause,
                        window: None,
                        ambiguous: new_ambiguous.get_untracked(),
                        comment: new_comment.get_untracked().trim().to_owned(),
                        version: 0,
                    }),
                ),
            }
        }
    };
    let pick_first = submit.clone();
    let pick_second = submit.clone();
    view! {
        <tr data-testid="reviewer-row" data-clip=row.clip.to_string()>
            <td><a href=href>{row.clip.to_string()}</a></td>
            <td>{format!("{}: {}", row.first.reviewer, label_words(&row.first.state))}</td>
            <td>{format!("{}: {}", row.second.reviewer, label_words(&row.second.state))}</td>
            <td>{differ}</td>
            {admin.then(|| view! {
                <td class="adjudicate">
                    <button data-testid="pick-first" on:click=move |_| pick_first(AdjudicationPick::First, None)>{format!("Use A ({})", row.first.reviewer)}</button>
                    <button data-testid="pick-second" on:click=move |_| pick_second(AdjudicationPick::Second, None)>{format!("Use B ({})", row.second.reviewer)}</button>
                    <button data-testid="pick-new" on:click=move |_| writing.update(|w| *w = !*w)>"Write a new one"</button>
                    <Show when=move || writing.get()>
                        <div class="new-label">
                            <select data-testid="new-cause" on:change=move |ev| new_cause.set(event_target_value(&ev))>
                                <option value="object" selected=true>"an object"</option>
                                <option value="traffic_light">"a traffic light"</option>
                                <option value="stop_sign">"a stop sign"</option>
                                <option value="other">"something else"</option>
                                <option value="none">"nothing (the driver went)"</option>
                            </select>
                            <input data-testid="new-objects" placeholder="object numbers, e.g. 2 5" prop:value=new_objects on:input=move |ev| new_objects.set(event_target_value(&ev)) />
                            <input data-testid="new-comment" class="new-comment" placeholder="why (kept in the audit)" prop:value=new_comment on:input=move |ev| new_comment.set(event_target_value(&ev)) />
                            <label class="new-ambiguous"><input type="checkbox" data-testid="new-ambiguous" prop:checked=new_ambiguous on:change=move |ev| new_ambiguous.set(event_target_checked(&ev)) />"ambiguous"</label>
                            <button data-testid="save-new" on:click={
                                let submit_new = submit_new.clone();
                                move |_| submit_new()
                            }>"Make it the ground truth"</button>
                        </div>
                    </Show>
                </td>
            })}
        </tr>
    }
}

#[component]
fn SharePanel(
    settings: DoubleLabelSettings,
    notice: RwSignal<Option<Result<String, String>>>,
    reload: impl Fn() + Copy + Send + Sync + 'static,
) -> impl IntoView {
    let percent = RwSignal::new(format!(
        "{}",
        (settings.share * 100.0 * 10.0).round() / 10.0
    ));
    let save = move |_| {
        let text = percent.get_untracked();
        let Ok(value) = text.trim().trim_end_matches('%').parse::<f64>() else {
            notice.set(Some(Err(format!("{text:?} is not a percentage"))));
            return;
        };
        spawn_local(async move {
            match api::send::<_, DoubleLabelSettings>(
                api::Method::Put,
                "/api/settings/double-labelling",
                &DoubleLabelUpdate {
                    share: value / 100.0,
                },
            )
            .await
            {
                Ok(s) => {
                    notice.set(Some(Ok(format!(
                        "{value}% of clips are now labelled twice ({} clips).",
                        s.assigned_clips
                    ))));
                    reload();
                }
                Err(e) => notice.set(Some(Err(e.message))),
            }
        });
    };
    let changed = settings
        .updated_by
        .as_ref()
        .map(|by| {
            format!(
                "Last set by {by} at {}.",
                settings.updated_at.clone().unwrap_or_default()
            )
        })
        .unwrap_or_else(|| "Never set.".to_owned());
    view! {
        <div class="queue-block admin-panel" data-testid="share-panel">
            <h2>"Double labelling (admin)"</h2>
            <p class="meta">"The share of clips a second reviewer labels blind, not seeing the first label. The same clips are chosen every time (by a hash of the clip's name); raising the share only adds clips."</p>
            <label>"Share of clips labelled twice "
                <input class="share" data-testid="share-input" inputmode="decimal" prop:value=percent on:input=move |ev| percent.set(event_target_value(&ev)) />
                " %"
            </label>
            <button data-testid="share-save" on:click=save>"Save"</button>
            <p class="meta" data-testid="share-status">{format!("Now {:.1} %: {} clips chosen. {changed}", settings.share * 100.0, settings.assigned_clips)}</p>
        </div>
    }
}

/// The clip view's notice when the caller is the clip's blind second reviewer.
#[component]
pub fn BlindBanner(id: ClipKey) -> impl IntoView {
    let status = RwSignal::new(None::<DoubleLabelStatus>);
    spawn_local(async move {
        if let Ok(s) =
            api::get::<DoubleLabelStatus>(&format!("/api/clips/{}/double-label", id.0)).await
        {
            status.set(Some(s));
        }
    });
    move || {
        status.get().filter(|s| s.blind_second_label).map(|s| {
            let words = if s.second_saved {
                "Blind second label: this is your own label. Now that it is saved, the first reviewer's is in the disagreement queue."
            } else {
                "Blind second label: the first reviewer's label is hidden until you save yours."
            };
            view! { <p class="blind-banner" data-testid="blind-banner">{words}</p> }
        })
    }
}
