//! The handlers: each parses its input, checks the caller's role and calls one service
//! function. Nothing here computes a number.

use std::sync::Arc;

use axum::body::Body;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::{Extension, Json};
use causeway_core::api::{
    ClipDetail, ClipKey, ClipList, ClipRef, DatasetInfo, ErrorBody, InterventionRequest,
    InterventionResponse, LabelChange, LabelSaved, LabelUpdate, MetricsResponse, ModelInfo, Role,
    Timeline, UndoRequest, UserInfo,
};
use causeway_core::{Operator, Split};
use serde::Deserialize;

use super::AppState;
use super::auth::Caller;
use super::error::{ApiError, ApiResult};
use super::extract::{ApiJson, ApiPath, ApiQuery};
use crate::db;
use crate::service::clips::{ClipQuery, parse_operator};
use crate::service::labels::ExportFormat;

fn clip_key(id: &str) -> ApiResult<ClipKey> {
    ClipKey::parse(id).ok_or_else(|| ApiError::NotFound(format!("no clip with id {id:?}")))
}

/// `?model=&operator=`.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ModelQuery {
    /// A model name or sha256 prefix (≥ 6); default: the first served model.
    pub model: Option<String>,
    /// conv-mask (default), rgb-mask or feature.
    pub operator: Option<String>,
}

impl ModelQuery {
    fn operator(&self) -> ApiResult<Option<Operator>> {
        Ok(parse_operator("operator", self.operator.as_deref())?)
    }
}

#[utoipa::path(get, path = "/api/datasets", tag = "catalogue",
    responses((status = 200, description = "the imported data sets with their clip counts per split", body = Vec<DatasetInfo>)))]
pub async fn datasets(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
) -> ApiResult<Json<Vec<DatasetInfo>>> {
    caller.require(Role::Viewer)?;
    let service = &state.service;
    let view = label_view(&state, &caller).await?;
    let mut out = Vec::new();
    for row in db::datasets::list(service.db().pool()).await? {
        let clips = service.dataset_clips(row.id).await?;
        let labels = view.apply(
            db::reviews::all_labels(service.db().pool(), Some(&row.name)).await?,
            Some(&row.name),
        );
        let reviewed: std::collections::HashSet<_> =
            labels.iter().map(|(_, clip, _)| clip).collect();
        let labelled = clips
            .clips
            .iter()
            .filter(|c| c.clip.is_labelled() || reviewed.contains(&c.clip.id))
            .count() as u64;
        let mut splits = Vec::new();
        for split in [Split::Train, Split::Val, Split::Test] {
            let n = clips.clips.iter().filter(|c| c.split == split).count() as u64;
            if n > 0 {
                splits.push((split, n));
            }
        }
        out.push(DatasetInfo {
            clips: clips.clips.len() as u64,
            splits,
            generator: serde_json::to_value(&row.manifest.generator)
                .ok()
                .and_then(|g| {
                    let name = g.get("name")?.as_str()?.to_owned();
                    let version = g.get("version").and_then(|v| v.as_str()).unwrap_or("");
                    Some(format!("{name} {version}").trim().to_owned())
                }),
            tracking: row.manifest.tracking.clone(),
            source: row.manifest.source.clone(),
            labelled_clips: labelled,
            name: row.name,
            imported_at: row.imported_at,
        });
    }
    Ok(Json(out))
}

#[utoipa::path(get, path = "/api/models", tag = "catalogue",
    responses((status = 200, description = "the registered models, served ones first", body = Vec<ModelInfo>)))]
pub async fn models(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
) -> ApiResult<Json<Vec<ModelInfo>>> {
    caller.require(Role::Viewer)?;
    let service = &state.service;
    let registered = db::runs::list_models(service.db().pool()).await?;
    let operators: Vec<(String, String)> =
        sqlx::query_as("SELECT DISTINCT model_sha256, operator FROM results ORDER BY operator")
            .fetch_all(service.db().pool())
            .await
            .map_err(anyhow::Error::from)?;
    let mut out: Vec<ModelInfo> = registered
        .iter()
        .map(|m| {
            let served = service.served().iter().any(|s| s.sha256() == m.sha256);
            let summary = {
                let c = &m.card;
                let input = c.get("input");
                let w = input.and_then(|i| i.get("width")).and_then(|v| v.as_u64());
                let h = input.and_then(|i| i.get("height")).and_then(|v| v.as_u64());
                let t = c
                    .get("window")
                    .and_then(|w| w.get("frames"))
                    .and_then(|v| v.as_u64());
                let mut parts = Vec::new();
                if let (Some(w), Some(h)) = (w, h) {
                    parts.push(format!("{w}×{h} input"));
                }
                if let Some(t) = t {
                    parts.push(format!("{t}-frame windows"));
                }
                let training_data = c.get("training_data");
                if let Some(d) = training_data
                    .and_then(|t| t.get("name"))
                    .and_then(|d| d.as_str())
                {
                    // The simulator's two benchmarks of one seed are other clips: say which.
                    match training_data
                        .and_then(|t| t.get("generator"))
                        .and_then(|g| g.as_str())
                        .and_then(causeway_sim::dataset::benchmark_of_generator)
                    {
                        Some(benchmark) => {
                            parts.push(format!("trained on {d} (benchmark {benchmark})"))
                        }
                        None => parts.push(format!("trained on {d}")),
                    }
                }
                parts.join(", ")
            };
            ModelInfo {
                name: m.name.clone(),
                sha256: m.sha256.clone(),
                variant: m.variant.clone(),
                served,
                stale: !served
                    && service
                        .served()
                        .iter()
                        .any(|s| s.name == m.name && s.sha256() != m.sha256),
                attention: db::runs::is_attention_selector(&m.variant),
                operators: operators
                    .iter()
                    .filter(|(sha, _)| *sha == m.sha256)
                    .filter_map(|(_, op)| Operator::parse(op))
                    .collect(),
                summary,
                supervision: causeway_core::supervision::Supervision::from_card(&m.card),
            }
        })
        .collect();
    // Served models first, in the order the server was given them.
    out.sort_by_key(|m| {
        service
            .served()
            .iter()
            .position(|s| s.sha256() == m.sha256)
            .unwrap_or(usize::MAX)
    });
    Ok(Json(out))
}

#[utoipa::path(get, path = "/api/clips", tag = "clips", params(ClipQuery),
    responses((status = 200, description = "one page of the clips that match, with counts and facets", body = ClipList),
              (status = 400, description = "a filter or the query string is malformed", body = ErrorBody)))]
pub async fn list_clips(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiQuery(query): ApiQuery<ClipQuery>,
) -> ApiResult<Json<ClipList>> {
    caller.require(Role::Viewer)?;
    let view = label_view(&state, &caller).await?;
    Ok(Json(state.service.list_clips_as(&query, &view).await?))
}

/// The labels `caller` may see: a blind second reviewer's own label in place of the first
/// (issue 26; [`crate::service::label_view`]). Only reviewers label, so only they can be blind.
pub(crate) async fn label_view(
    state: &AppState,
    caller: &Caller,
) -> ApiResult<crate::service::label_view::LabelView> {
    Ok(state
        .service
        .label_view(caller.require(Role::Reviewer).ok())
        .await?)
}

#[utoipa::path(get, path = "/api/clips/{id}", tag = "clips", params(("id" = i64, Path), ModelQuery),
    responses((status = 200, description = "the clip with its tracks and scores", body = ClipDetail),
              (status = 400, description = "the path or query string is malformed", body = ErrorBody),
              (status = 404, description = "no such clip", body = ErrorBody),
              (status = 429, description = "a viewer's compute budget cannot pay for scoring this clip now; see Retry-After", body = ErrorBody)))]
pub async fn clip(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
    ApiQuery(q): ApiQuery<ModelQuery>,
) -> ApiResult<Json<ClipDetail>> {
    caller.require(Role::Viewer)?;
    let key = clip_key(&id)?;
    // Scoring a clip on a viewer's first look is paid from the viewer's compute budget.
    let detail = state
        .service
        .clip_detail(key, q.model.as_deref(), q.operator()?, caller.payer())
        .await?;
    // Issue 26: a blind second reviewer sees their own second label, never the first.
    if let Ok(name) = caller.require(Role::Reviewer)
        && let Some(blind) = state.service.blind_view(&detail, name).await?
    {
        return Ok(Json(blind));
    }
    Ok(Json((*detail).clone()))
}

// --- Clip names (issue 25) ------------------------------------------------------------------

#[utoipa::path(get, path = "/api/datasets/{dataset}/clips/{name}", tag = "clips",
    params(("dataset" = String, Path, description = "the data set's name (its manifest `name`)"),
           ("name" = String, Path, description = "the clip's id within the data set, e.g. `clip-00616`")),
    responses((status = 200, description = "the store key of the clip, for the `/api/clips/{id}` routes", body = ClipRef),
              (status = 400, description = "the path is malformed", body = ErrorBody),
              (status = 404, description = "no such data set, or no such clip in it", body = ErrorBody)))]
pub async fn clip_by_name(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath((dataset, name)): ApiPath<(String, String)>,
) -> ApiResult<Json<ClipRef>> {
    caller.require(Role::Viewer)?;
    Ok(Json(state.service.clip_by_name(&dataset, &name).await?))
}

#[utoipa::path(get, path = "/api/clips/{id}/frames/{n}", tag = "clips",
    params(("id" = i64, Path), ("n" = u32, Path)),
    responses((status = 200, description = "the frame's image (JPEG or PNG)", content_type = "image/jpeg"),
              (status = 304, description = "not modified since the ETag sent in If-None-Match"),
              (status = 400, description = "the path is malformed", body = ErrorBody),
              (status = 404, description = "no such clip or frame", body = ErrorBody)))]
pub async fn frame(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath((id, n)): ApiPath<(String, String)>,
    headers: HeaderMap,
) -> ApiResult<Response> {
    caller.require(Role::Viewer)?;
    let key = clip_key(&id)?;
    let index: u32 = n
        .parse()
        .map_err(|_| ApiError::NotFound(format!("no frame {n:?}")))?;
    let (dataset, at) = state.service.clip(key).await?;
    let loaded = &dataset.clips[at];
    let not_found = || ApiError::NotFound(format!("clip {id} has no frame {index}"));
    let frame = loaded
        .clip
        .frames
        .get(index as usize)
        .ok_or_else(not_found)?;
    let path = super::files::resolve_under(&loaded.root, &loaded.clip.id, &frame.image)
        .ok_or_else(not_found)?;
    let meta = tokio::fs::metadata(&path).await.map_err(|_| not_found())?;
    let modified = meta
        .modified()
        .ok()
        .and_then(|m| m.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    let etag = format!("\"{:x}-{:x}\"", meta.len(), modified);
    let cache = HeaderValue::from_static("private, max-age=86400");
    if headers
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.split(',').any(|t| t.trim() == etag))
    {
        let mut r = StatusCode::NOT_MODIFIED.into_response();
        r.headers_mut().insert(header::CACHE_CONTROL, cache);
        if let Ok(v) = HeaderValue::from_str(&etag) {
            r.headers_mut().insert(header::ETAG, v);
        }
        return Ok(r);
    }
    let bytes = tokio::fs::read(&path).await.map_err(|_| not_found())?;
    let content_type = match path.extension().and_then(|e| e.to_str()) {
        Some("png") => "image/png",
        _ => "image/jpeg",
    };
    let mut r = Response::new(Body::from(bytes));
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    h.insert(header::CACHE_CONTROL, cache);
    if let Ok(v) = HeaderValue::from_str(&etag) {
        h.insert(header::ETAG, v);
    }
    Ok(r)
}

#[utoipa::path(post, path = "/api/clips/{id}/interventions", tag = "what-if",
    params(("id" = i64, Path)), request_body = InterventionRequest,
    responses((status = 200, description = "the scores with the chosen objects removed", body = InterventionResponse),
              (status = 400, description = "a field of the request is wrong; the message names it", body = ErrorBody),
              (status = 503, body = ErrorBody, description = "the engine queue is full; see Retry-After")))]
pub async fn intervene(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
    ApiJson(body): ApiJson<InterventionRequest>,
) -> ApiResult<Json<InterventionResponse>> {
    caller.require(Role::Reviewer)?;
    let key = clip_key(&id)?;
    Ok(Json(state.service.intervene(key, &body).await?))
}

#[utoipa::path(get, path = "/api/clips/{id}/timeline", tag = "what-if",
    params(("id" = i64, Path), ModelQuery),
    responses((status = 200, description = "the per-frame scores of the clip", body = Timeline),
              (status = 429, description = "a viewer's compute budget cannot pay for this timeline now; see Retry-After", body = ErrorBody),
              (status = 503, description = "the engine queue is full; see Retry-After", body = ErrorBody)))]
pub async fn timeline(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
    ApiQuery(q): ApiQuery<ModelQuery>,
) -> ApiResult<Json<Timeline>> {
    caller.require(Role::Viewer)?;
    let key = clip_key(&id)?;
    Ok(Json(
        state
            .service
            .timeline(key, q.model.as_deref(), q.operator()?, caller.payer())
            .await?,
    ))
}

#[utoipa::path(put, path = "/api/clips/{id}/label", tag = "labels",
    params(("id" = i64, Path)), request_body = LabelUpdate,
    responses((status = 200, description = "the label as saved, with its new version", body = LabelSaved),
              (status = 400, description = "a field of the label is wrong; the message names it", body = ErrorBody),
              (status = 409, body = ErrorBody, description = "stale version; `current` holds the label as it is")))]
pub async fn put_label(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
    ApiJson(body): ApiJson<LabelUpdate>,
) -> ApiResult<Json<LabelSaved>> {
    let reviewer = caller.require(Role::Reviewer)?.to_owned();
    let key = clip_key(&id)?;
    Ok(Json(state.service.save_label(key, &body, &reviewer).await?))
}

#[utoipa::path(get, path = "/api/clips/{id}/label/history", tag = "labels",
    params(("id" = i64, Path)),
    responses((status = 200, description = "every change of the clip's label, oldest first", body = Vec<LabelChange>)))]
pub async fn label_history(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<Json<Vec<LabelChange>>> {
    caller.require(Role::Viewer)?;
    let key = clip_key(&id)?;
    // Issue 26: the first label's history is hidden from the clip's blind second reviewer.
    if let Ok(name) = caller.require(Role::Reviewer)
        && state.service.is_blind_second(key, name).await?
    {
        return Ok(Json(Vec::new()));
    }
    Ok(Json(state.service.label_history(key).await?))
}

#[utoipa::path(post, path = "/api/clips/{id}/label/undo", tag = "labels",
    params(("id" = i64, Path)), request_body = UndoRequest,
    responses((status = 200, description = "the label before the last change, saved as a new version", body = LabelSaved),
              (status = 400, description = "the version is the clip's first label: nothing before it to restore", body = ErrorBody),
              (status = 404, description = "no such clip, or the clip has no label to undo", body = ErrorBody),
              (status = 409, description = "stale version; `current` holds the label as it is", body = ErrorBody)))]
pub async fn undo_label(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
    ApiJson(body): ApiJson<UndoRequest>,
) -> ApiResult<Json<LabelSaved>> {
    let reviewer = caller.require(Role::Reviewer)?.to_owned();
    let key = clip_key(&id)?;
    Ok(Json(
        state
            .service
            .undo_label(key, body.version, &reviewer)
            .await?,
    ))
}

/// `?dataset=&split=`.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct MetricsQuery {
    pub dataset: Option<String>,
    /// train, val or test (default).
    pub split: Option<String>,
}

#[utoipa::path(get, path = "/api/metrics", tag = "metrics", params(MetricsQuery),
    responses((status = 200, description = "the metrics table of the split", body = MetricsResponse),
              (status = 400, description = "a query parameter is wrong; the message names it", body = ErrorBody)))]
pub async fn metrics(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiQuery(q): ApiQuery<MetricsQuery>,
) -> ApiResult<Json<MetricsResponse>> {
    caller.require(Role::Viewer)?;
    let split = match q.split.as_deref().filter(|s| !s.is_empty()) {
        None => Split::Test,
        Some(s) => serde_json::from_value(serde_json::Value::String(s.to_owned()))
            .map_err(|_| ApiError::bad("split", format!("{s:?} is not one of train, val, test")))?,
    };
    let view = label_view(&state, &caller).await?;
    let table = state
        .service
        .metrics_as(q.dataset.as_deref().filter(|d| !d.is_empty()), split, &view)
        .await?;
    Ok(Json((*table).clone()))
}

/// `?format=json|csv|riskbench&reviewed_only=true`.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ExportQuery {
    pub format: Option<String>,
    pub reviewed_only: Option<String>,
}

#[utoipa::path(get, path = "/api/export", tag = "labels", params(ExportQuery),
    responses((status = 200, description = "the labels in the chosen layout"), (status = 400, description = "an unknown format or reviewed_only value", body = ErrorBody)))]
pub async fn export(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiQuery(q): ApiQuery<ExportQuery>,
) -> ApiResult<Response> {
    caller.require(Role::Viewer)?;
    let format_text = q.format.as_deref().unwrap_or("json");
    let format = ExportFormat::parse(format_text).ok_or_else(|| {
        ApiError::bad(
            "format",
            format!("{format_text:?} is not one of json, csv, riskbench"),
        )
    })?;
    let reviewed_only = match q.reviewed_only.as_deref() {
        None | Some("false") => false,
        Some("true") => true,
        Some(other) => {
            return Err(ApiError::bad(
                "reviewed_only",
                format!("{other:?} is not true or false"),
            ));
        }
    };
    let view = label_view(&state, &caller).await?;
    let (content_type, body) = state.service.export(format, reviewed_only, &view).await?;
    let extension = match format {
        ExportFormat::Csv => "csv",
        _ => "json",
    };
    let mut r = Response::new(Body::from(body));
    r.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    if let Ok(v) = HeaderValue::from_str(&format!(
        "attachment; filename=\"causeway-labels-{format_text}.{extension}\""
    )) {
        r.headers_mut().insert(header::CONTENT_DISPOSITION, v);
    }
    Ok(r)
}

/// `POST /api/users` body.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
pub struct NewUser {
    pub name: String,
    pub role: Role,
    pub password: String,
}

#[utoipa::path(get, path = "/api/users", tag = "users", responses((status = 200, description = "the accounts", body = Vec<UserInfo>)))]
pub async fn list_users(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
) -> ApiResult<Json<Vec<UserInfo>>> {
    caller.require(Role::Admin)?;
    Ok(Json(
        db::users::list_users(state.service.db().pool()).await?,
    ))
}

#[utoipa::path(post, path = "/api/users", tag = "users", request_body = NewUser,
    responses((status = 201, description = "the account was created"),
              (status = 400, description = "the name is taken or a field is wrong", body = ErrorBody)))]
pub async fn add_user(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiJson(body): ApiJson<NewUser>,
) -> ApiResult<StatusCode> {
    caller.require(Role::Admin)?;
    db::users::add_user(
        state.service.db().pool(),
        &body.name,
        body.role,
        &body.password,
    )
    .await
    .map_err(|e| ApiError::bad("name", format!("{e:#}")))?;
    Ok(StatusCode::CREATED)
}

#[utoipa::path(delete, path = "/api/users/{name}", tag = "users", params(("name" = String, Path)),
    responses((status = 204, description = "the account was removed"),
              (status = 404, description = "no such account", body = ErrorBody)))]
pub async fn remove_user(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(name): ApiPath<String>,
) -> ApiResult<StatusCode> {
    let me = caller.require(Role::Admin)?;
    if me == name {
        return Err(ApiError::bad("name", "you cannot remove your own account"));
    }
    if db::users::remove_user(state.service.db().pool(), &name).await? {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(ApiError::NotFound(format!("no user called {name:?}")))
    }
}
