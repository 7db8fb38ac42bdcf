//! Adding footage from the browser: a drop zone (and a file button) on the clips page that
//! uploads videos to `POST /api/uploads`, and the job queue beside it (`GET /api/jobs`) with
//! each job's progress, Cancel and Retry.
//!
//! Why it is shaped so:
//! * The upload is an `XMLHttpRequest`, not `fetch`: only XHR reports how much of the request
//!   body has been sent, and a 2 GiB video takes long enough that the bar matters. The body is
//!   the `File` itself (the browser streams it from disk), the CSRF header rides along.
//! * Files go one at a time (the server ingests one at a time anyway), in the order dropped.
//! * The queue is polled once a second only while a job is queued or running or an upload is
//!   in flight; rows are keyed by job id and only their text changes, so a button under the
//!   pointer is never rebuilt between press and release.
//! * When a job this page watched becomes `done`, [`imports`] changes: the clip grid reads it
//!   and fetches again, so the new clips appear without a reload; the row links to them.
//! * The sentences are plain functions ([`describe`], [`upload_line`]), tested natively.
//!   Only reviewers and admins see any of it (the server refuses others anyway).

use std::collections::HashMap;

use causeway_core::api::{ErrorBody, JobInfo, JobList, JobState};
use leptos::prelude::*;
use leptos::task::spawn_local;
use wasm_bindgen::JsCast as _;
use wasm_bindgen::closure::Closure;
use web_sys::{File, ProgressEvent, XmlHttpRequest};

use crate::api;
use crate::session::session;

/// How many jobs the panel lists before "show all".
const SHOWN_JOBS: usize = 4;

thread_local! {
    /// Bumped when a watched job's clips were imported. A global (not a context) so the clip
    /// grid, a sibling of the panel, can depend on it with one call.
    static IMPORTS: ArcRwSignal<u64> = ArcRwSignal::new(0);
}

/// Changes whenever a job's clips were imported: `.track()` it where clips are listed.
pub fn imports() -> ArcRwSignal<u64> {
    IMPORTS.with(Clone::clone)
}

/// An upload in flight.
#[derive(Debug, Clone, PartialEq)]
struct Sending {
    name: String,
    sent: f64,
    total: f64,
    /// Files dropped after this one, waiting.
    waiting: usize,
}

/// `2147483648` → "2.0 GiB" (one decimal; bytes below 1 KiB as they are).
pub fn human_bytes(n: f64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if n < 1024.0 {
        return format!("{n:.0} B");
    }
    let mut value = n / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// "Uploading drive.mp4: 12.3 MiB of 80.0 MiB (15 %)".
fn upload_line(s: &Sending) -> String {
    let percent = if s.total > 0.0 {
        format!(" ({:.0} %)", 100.0 * s.sent / s.total)
    } else {
        String::new()
    };
    let waiting = match s.waiting {
        0 => String::new(),
        1 => "; 1 more file waits".into(),
        n => format!("; {n} more files wait"),
    };
    format!(
        "Uploading {}: {} of {}{percent}{waiting}",
        s.name,
        human_bytes(s.sent),
        human_bytes(s.total)
    )
}

/// A job in one sentence: "Processing drive.mp4: detecting and tracking, clip 3 of 12 (frame
/// 71 of 360)". A failure's reason is shown under it, from [`JobInfo::error`].
pub fn describe(job: &JobInfo) -> String {
    let name = &job.file_name;
    let message = &job.progress.message;
    match job.state {
        JobState::Queued => {
            format!("{name}: waiting its turn (the server processes one video at a time)")
        }
        JobState::Running if job.cancel_requested => format!("Stopping {name}…"),
        JobState::Running if message.is_empty() => format!("Processing {name}"),
        JobState::Running => format!("Processing {name}: {message}"),
        JobState::Done => match job.clips {
            Some(1) => format!("{name}: 1 clip imported as {}", job.dataset),
            Some(n) => format!("{name}: {n} clips imported as {}", job.dataset),
            None => format!("{name}: done"),
        },
        JobState::Failed => format!("{name} failed; nothing was imported"),
        JobState::Cancelled => format!("{name}: cancelled; nothing was imported"),
        JobState::Interrupted => {
            format!("{name}: the server stopped during this job; nothing was imported")
        }
    }
}

/// The part of a running job done, when it says (0–1).
fn fraction(job: &JobInfo) -> Option<f64> {
    (job.state == JobState::Running && job.progress.total > 0)
        .then(|| (job.progress.done as f64 / job.progress.total as f64).clamp(0.0, 1.0))
}

/// "2026-12-20T19:41:36.780Z" → "2026-12-20 19:41 UTC".
fn when(iso: &str) -> String {
    match (iso.get(..10), iso.get(11..16)) {
        (Some(day), Some(time)) => format!("{day} {time} UTC"),
        _ => iso.to_owned(),
    }
}

/// Sets `signal` unless the panel is gone: `None` when it was disposed, so `?` ends the work of
/// a page that was left. (`try_set` itself answers the other way round: `Some(value)` back
/// when disposed.)
fn set_alive<T: Send + Sync + 'static>(signal: RwSignal<T>, value: T) -> Option<()> {
    match signal.try_set(value) {
        None => Some(()),
        Some(_) => None,
    }
}

/// A message from a failed JS call.
fn js_text(e: wasm_bindgen::JsValue) -> String {
    e.as_string().unwrap_or_else(|| format!("{e:?}"))
}

/// Waits `ms` milliseconds (the browser's timer).
async fn sleep_ms(ms: i32) {
    let promise = js_sys::Promise::new(&mut |resolve, _| {
        let _ = web_sys::window()
            .map(|w| w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, ms));
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}

/// Sends one file as the body of `POST /api/uploads`, reporting progress; the job it made,
/// or what went wrong in a sentence that names the file.
async fn send_file(
    file: &File,
    csrf: &str,
    sending: RwSignal<Option<Sending>>,
    current: StoredValue<Option<XmlHttpRequest>, LocalStorage>,
) -> Result<JobInfo, String> {
    let name = file.name();
    let url = format!("/api/uploads?filename={}", api::q(&name));
    let xhr = XmlHttpRequest::new().map_err(js_text)?;
    xhr.open_with_async("POST", &url, true).map_err(js_text)?;
    xhr.set_request_header("X-CSRF-Token", csrf)
        .map_err(js_text)?;
    xhr.set_request_header("Content-Type", "application/octet-stream")
        .map_err(js_text)?;
    let on_progress = Closure::<dyn FnMut(ProgressEvent)>::new(move |e: ProgressEvent| {
        if e.length_computable() {
            let _ = sending.try_update(|s| {
                if let Some(s) = s {
                    s.sent = e.loaded();
                    s.total = e.total();
                }
            });
        }
    });
    if let Ok(upload) = xhr.upload() {
        upload.set_onprogress(Some(on_progress.as_ref().unchecked_ref()));
    }
    let ended = js_sys::Promise::new(&mut |resolve, _| xhr.set_onloadend(Some(&resolve)));
    current.set_value(Some(xhr.clone()));
    xhr.send_with_opt_blob(Some(file)).map_err(js_text)?;
    let _ = wasm_bindgen_futures::JsFuture::from(ended).await;
    current.set_value(None);
    drop(on_progress);
    let status = xhr.status().unwrap_or(0);
    let text = xhr.response_text().ok().flatten().unwrap_or_default();
    match status {
        201 => serde_json::from_str::<JobInfo>(&text).map_err(|e| {
            format!("{name}: the server's answer did not have the expected shape ({e})")
        }),
        0 => Err(format!(
            "{name}: the upload stopped before the end (cancelled, or the connection to the server was lost); nothing was kept"
        )),
        _ => Err(match serde_json::from_str::<ErrorBody>(&text) {
            Ok(body) => {
                // The server names the file too ("notes.mp4: not a video …"): say it once.
                let message = body.error.message;
                let message = message
                    .strip_prefix(&format!("{name}: "))
                    .map_or(message.clone(), str::to_owned);
                format!("{name} was refused: {message}")
            }
            Err(_) => format!("{name} was refused: the server answered {status}"),
        }),
    }
}

/// The drop zone, the upload in flight and the job queue.
#[component]
pub fn UploadPanel() -> impl IntoView {
    let session = session();
    view! {
        <Show when=move || session.can_review()>
            <Uploads />
        </Show>
    }
}

#[component]
fn Uploads() -> impl IntoView {
    let session = session();
    let jobs = RwSignal::new(Vec::<JobInfo>::new());
    let cap = RwSignal::new(None::<u64>);
    let load_error = RwSignal::new(None::<String>);
    let sending = RwSignal::new(None::<Sending>);
    let notices = RwSignal::new(Vec::<String>::new());
    let dragging = RwSignal::new(false);
    let show_all = RwSignal::new(false);
    let polling = RwSignal::new(false);
    let waiting: StoredValue<Vec<File>, LocalStorage> = StoredValue::new_local(Vec::new());
    let current: StoredValue<Option<XmlHttpRequest>, LocalStorage> = StoredValue::new_local(None);
    // The state each job was last seen in: a job seen active and now done was imported.
    let seen = StoredValue::new(HashMap::<i64, JobState>::new());

    // One refresh of the queue; `None` once the panel is gone, else whether to keep polling.
    let refresh = move || async move {
        let answer = api::get::<JobList>("/api/jobs").await;
        let list = match answer {
            Ok(list) => list,
            Err(e) => {
                set_alive(load_error, Some(e.message))?;
                return Some(sending.try_get_untracked()?.is_some());
            }
        };
        let mut imported = false;
        seen.try_update_value(|seen| {
            for job in &list.jobs {
                let before = seen.insert(job.id, job.state);
                imported |= job.state == JobState::Done && before.is_some_and(JobState::is_active);
            }
        })?;
        if imported {
            imports().update(|n| *n += 1);
        }
        let active = list.jobs.iter().any(|j| j.state.is_active());
        set_alive(load_error, None)?;
        set_alive(cap, Some(list.max_upload_bytes))?;
        set_alive(jobs, list.jobs)?;
        Some(active || sending.try_get_untracked()?.is_some())
    };
    let poll = move || {
        if polling.get_untracked() {
            return;
        }
        polling.set(true);
        spawn_local(async move {
            while let Some(true) = refresh().await {
                sleep_ms(1000).await;
            }
            let _ = polling.try_set(false);
        });
    };
    poll();

    // Uploads the waiting files one after another.
    let pump = move || {
        if sending.get_untracked().is_some() {
            return;
        }
        spawn_local(async move {
            loop {
                let next = waiting
                    .try_update_value(|w| (!w.is_empty()).then(|| w.remove(0)))
                    .flatten();
                let Some(file) = next else { break };
                let left = waiting.try_with_value(Vec::len).unwrap_or(0);
                let name = file.name();
                let limit = cap.get_untracked();
                if let Some(limit) = limit.filter(|&l| file.size() > l as f64) {
                    notices.update(|n| {
                        n.push(format!(
                            "{name} is {}; this server accepts videos of at most {} (causeway serve --max-upload-bytes)",
                            human_bytes(file.size()),
                            human_bytes(limit as f64)
                        ))
                    });
                    continue;
                }
                if set_alive(
                    sending,
                    Some(Sending {
                        name: name.clone(),
                        sent: 0.0,
                        total: file.size(),
                        waiting: left,
                    }),
                )
                .is_none()
                {
                    return;
                }
                poll();
                let csrf = session
                    .info
                    .with_untracked(|i| i.as_ref().map(|i| i.csrf_token.clone()))
                    .unwrap_or_default();
                match send_file(&file, &csrf, sending, current).await {
                    Ok(job) => {
                        seen.update_value(|s| {
                            s.insert(job.id, job.state);
                        });
                        jobs.update(|js| js.insert(0, job));
                    }
                    Err(message) => notices.update(|n| n.push(message)),
                }
                if set_alive(sending, None).is_none() {
                    return;
                }
            }
            poll();
        });
    };
    let add_files = move |list: Option<web_sys::FileList>| {
        let Some(list) = list else { return };
        waiting.update_value(|w| {
            for i in 0..list.length() {
                if let Some(file) = list.get(i) {
                    w.push(file);
                }
            }
        });
        pump();
    };
    let on_drop = move |ev: leptos::ev::DragEvent| {
        ev.prevent_default();
        dragging.set(false);
        add_files(ev.data_transfer().and_then(|d| d.files()));
    };
    let on_choose = move |ev: leptos::ev::Event| {
        let input: web_sys::HtmlInputElement = event_target(&ev);
        add_files(input.files());
        // The same file chosen again must fire `change` again.
        input.set_value("");
    };
    let stop_upload = move |_| {
        waiting.update_value(Vec::clear);
        if let Some(xhr) = current.get_value() {
            let _ = xhr.abort();
        }
    };
    let act = move |id: i64, action: &'static str| {
        spawn_local(async move {
            let url = format!("/api/jobs/{id}/{action}");
            match api::send::<_, JobInfo>(api::Method::Post, &url, &serde_json::json!({})).await {
                Ok(job) => {
                    seen.update_value(|s| {
                        s.insert(job.id, job.state);
                    });
                    jobs.update(|js| {
                        if let Some(j) = js.iter_mut().find(|j| j.id == job.id) {
                            *j = job;
                        }
                    });
                    poll();
                }
                Err(e) => notices.update(|n| n.push(e.message)),
            }
        });
    };

    let shown_ids = move || {
        let all = show_all.get();
        jobs.with(|js| {
            js.iter()
                .take(if all { usize::MAX } else { SHOWN_JOBS })
                .map(|j| j.id)
                .collect::<Vec<_>>()
        })
    };
    let cap_text = move || {
        cap.get()
            .map(|c| format!(" Up to {} each.", human_bytes(c as f64)))
            .unwrap_or_default()
    };

    view! {
        <section class="uploads" data-testid="uploads">
            <div
                class="drop-zone"
                class:over=move || dragging.get()
                data-testid="drop-zone"
                on:dragenter=move |ev: leptos::ev::DragEvent| {
                    ev.prevent_default();
                    dragging.set(true);
                }
                on:dragover=move |ev: leptos::ev::DragEvent| ev.prevent_default()
                on:dragleave=move |_| dragging.set(false)
                on:drop=on_drop
            >
                <strong>"Add footage"</strong>
                <span>"Drop video files here, or"</span>
                <label class="button file-button">
                    "choose files…"
                    <input
                        type="file"
                        accept="video/*,.mp4,.m4v,.mov,.mkv,.webm,.avi,.ts,.mts"
                        multiple
                        data-testid="file-input"
                        on:change=on_choose
                    />
                </label>
                <span class="hint">
                    "The server cuts each video into 10 s clips, detects and tracks objects, and adds them here as a new data set to label."
                    {cap_text}
                </span>
            </div>
            {move || {
                sending
                    .get()
                    .map(|s| {
                        let width = if s.total > 0.0 { 100.0 * s.sent / s.total } else { 0.0 };
                        view! {
                            <div class="job sending" data-testid="upload-progress">
                                <span class="job-line">{upload_line(&s)}</span>
                                <span class="job-bar"><span class="fill" style=format!("width:{width:.1}%")></span></span>
                                <button class="danger" on:click=stop_upload>"Cancel upload"</button>
                            </div>
                        }
                    })
            }}
            {move || {
                notices
                    .get()
                    .into_iter()
                    .enumerate()
                    .map(|(i, n)| {
                        view! {
                            <p class="error upload-error" data-testid="upload-error">
                                {n}
                                " "
                                <button class="link" on:click=move |_| notices.update(|v| { if i < v.len() { v.remove(i); } })>"dismiss"</button>
                            </p>
                        }
                    })
                    .collect_view()
            }}
            {move || load_error.get().map(|e| view! { <p class="error">"The job list could not be loaded: "{e}</p> })}
            <ul class="jobs" data-testid="jobs">
                <For each=shown_ids key=|id| *id let:id>
                    <JobRow id=id jobs=jobs act=act />
                </For>
            </ul>
            {move || {
                let n = jobs.with(Vec::len);
                (n > SHOWN_JOBS)
                    .then(|| {
                        view! {
                            <button class="link" on:click=move |_| show_all.update(|a| *a = !*a)>
                                {move || if show_all.get() { "show fewer jobs".to_owned() } else { format!("show all {n} jobs") }}
                            </button>
                        }
                    })
            }}
        </section>
    }
}

/// One job of the queue; its text follows the job, its buttons stay put.
#[component]
fn JobRow(
    id: i64,
    jobs: RwSignal<Vec<JobInfo>>,
    act: impl Fn(i64, &'static str) + Copy + Send + Sync + 'static,
) -> impl IntoView {
    let job = Memo::new(move |_| jobs.with(|js| js.iter().find(|j| j.id == id).cloned()));
    let state = Memo::new(move |_| job.with(|j| j.as_ref().map(|j| j.state)));
    let text = move || job.with(|j| j.as_ref().map(describe).unwrap_or_default());
    let meta = move || {
        job.with(|j| {
            j.as_ref()
                .map(|j| {
                    let mut parts = vec![
                        j.media.clone(),
                        human_bytes(j.file_bytes as f64),
                        format!("by {}", j.created_by),
                        when(&j.created_at),
                    ];
                    parts.retain(|p| !p.is_empty());
                    parts.join(" · ")
                })
                .unwrap_or_default()
        })
    };
    let can_cancel = move || {
        job.with(|j| {
            j.as_ref()
                .is_some_and(|j| j.state.is_active() && !j.cancel_requested)
        })
    };
    let can_retry = move || state.get().is_some_and(JobState::can_retry);
    view! {
        <li class="job" data-testid="job" data-job=id data-state=move || state.get().map(|s| s.as_str()).unwrap_or("")>
            <span class="job-line" data-testid="job-line">{text}</span>
            {move || {
                job.with(|j| j.as_ref().and_then(fraction))
                    .map(|f| view! { <span class="job-bar"><span class="fill" style=format!("width:{:.1}%", f * 100.0)></span></span> })
            }}
            <button class="danger" class:hidden=move || !can_cancel() data-testid="job-cancel" on:click=move |_| act(id, "cancel")>
                "Cancel"
            </button>
            <button class:hidden=move || !can_retry() data-testid="job-retry" on:click=move |_| act(id, "retry")>
                "Retry"
            </button>
            {move || {
                (state.get() == Some(JobState::Done))
                    .then(|| {
                        let dataset = job.with_untracked(|j| j.as_ref().map(|j| j.dataset.clone())).unwrap_or_default();
                        view! {
                            <a class="button" data-testid="job-clips" href=format!("/clips?dataset={}", api::q(&dataset))>
                                "Show its clips"
                            </a>
                        }
                    })
            }}
            <span class="meta job-meta">{meta}</span>
            {move || {
                job.with(|j| j.as_ref().and_then(|j| j.error.clone()))
                    .map(|e| view! { <p class="error job-error" data-testid="job-error">{e}</p> })
            }}
        </li>
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use causeway_core::api::JobProgress;

    fn job(state: JobState) -> JobInfo {
        JobInfo {
            id: 3,
            kind: "ingest_video".into(),
            file_name: "drive.mp4".into(),
            file_bytes: 1_000_000,
            media: "1280×720 h264, 2 min 00 s at 30 fps".into(),
            state,
            progress: JobProgress {
                stage: "frames".into(),
                done: 71,
                total: 360,
                message: "detecting and tracking, clip 3 of 12 (frame 71 of 360)".into(),
            },
            cancel_requested: false,
            error: None,
            dataset: "drive-upload-3".into(),
            clips: None,
            created_by: "rita".into(),
            created_at: "2026-12-20T19:41:36.780Z".into(),
            started_at: None,
            finished_at: None,
        }
    }

    #[test]
    fn a_running_job_says_what_it_does_with_what() {
        assert_eq!(
            describe(&job(JobState::Running)),
            "Processing drive.mp4: detecting and tracking, clip 3 of 12 (frame 71 of 360)"
        );
        let stopping = JobInfo {
            cancel_requested: true,
            ..job(JobState::Running)
        };
        assert_eq!(describe(&stopping), "Stopping drive.mp4…");
        assert_eq!(fraction(&job(JobState::Running)), Some(71.0 / 360.0));
        assert_eq!(fraction(&job(JobState::Done)), None);
    }

    #[test]
    fn an_ended_job_says_how_it_ended_and_that_a_failure_imported_nothing() {
        let done = JobInfo {
            clips: Some(12),
            ..job(JobState::Done)
        };
        assert_eq!(
            describe(&done),
            "drive.mp4: 12 clips imported as drive-upload-3"
        );
        assert_eq!(
            describe(&job(JobState::Failed)),
            "drive.mp4 failed; nothing was imported"
        );
        assert!(describe(&job(JobState::Interrupted)).contains("the server stopped"));
        assert!(describe(&job(JobState::Queued)).contains("waiting its turn"));
    }

    #[test]
    fn sizes_and_upload_progress_read_as_a_person_says_them() {
        assert_eq!(human_bytes(2.0 * 1024.0 * 1024.0 * 1024.0), "2.0 GiB");
        assert_eq!(human_bytes(512.0), "512 B");
        let s = Sending {
            name: "drive.mp4".into(),
            sent: 12.3 * 1024.0 * 1024.0,
            total: 80.0 * 1024.0 * 1024.0,
            waiting: 2,
        };
        assert_eq!(
            upload_line(&s),
            "Uploading drive.mp4: 12.3 MiB of 80.0 MiB (15 %); 2 more files wait"
        );
        assert_eq!(when("2026-12-20T19:41:36.780Z"), "2026-12-20 19:41 UTC");
    }
}
