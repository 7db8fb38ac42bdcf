//! `GET /api/clips/{id}/export.gif` and `.mp4` (issue 26, item 1): the clip narrated for the
//! selected model × operator, as a file to paste into slides.
//!
//! Thin doors, like every handler: parse the path and `?model=&operator=` exactly as
//! `GET /api/clips/{id}` does, check the role, call [`crate::service::Service::narrated_export`]
//! and send the bytes. `X-Causeway-Cache: hit|miss` says whether the file was rendered for this
//! request. A clip known by name is resolved first with `GET /api/datasets/{dataset}/clips/{name}`.

use std::sync::Arc;

use axum::Extension;
use axum::body::Body;
use axum::extract::State;
use axum::http::{HeaderValue, header};
use axum::response::Response;
use causeway_core::api::{ClipKey, Role};

use super::AppState;
use super::auth::Caller;
use super::error::{ApiError, ApiResult};
use super::extract::{ApiPath, ApiQuery};
use super::routes::ModelQuery;
use crate::narrate::Format;
use crate::service::clips::parse_operator;

/// The header that says whether an export came from the cache.
pub const CACHE_HEADER: &str = "x-causeway-cache";

async fn export(
    state: &AppState,
    caller: &Caller,
    id: &str,
    q: &ModelQuery,
    format: Format,
) -> ApiResult<Response> {
    caller.require(Role::Viewer)?;
    let key =
        ClipKey::parse(id).ok_or_else(|| ApiError::NotFound(format!("no clip with id {id:?}")))?;
    let operator = parse_operator("operator", q.operator.as_deref())?;
    let export = state
        .service
        .narrated_export(
            key,
            q.model.as_deref(),
            operator,
            format,
            caller.payer(),
            caller.require(Role::Reviewer).ok(),
        )
        .await?;
    let mut r = Response::new(Body::from(export.bytes.as_ref().clone()));
    let h = r.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(format.content_type()),
    );
    if let Ok(v) = HeaderValue::from_str(&format!("attachment; filename=\"{}\"", export.file_name))
    {
        h.insert(header::CONTENT_DISPOSITION, v);
    }
    h.insert(
        CACHE_HEADER,
        HeaderValue::from_static(if export.cached { "hit" } else { "miss" }),
    );
    Ok(r)
}

#[utoipa::path(get, path = "/api/clips/{id}/export.gif", tag = "clips", params(("id" = i64, Path), ModelQuery),
    responses((status = 200, description = "the clip narrated as an animated GIF: its frames with the ground-truth and predicted boxes, the risk bars and Go line of each frame's window and the presenter's caption, then the judged window's steps held 2 s each (docs/export.md)", content_type = "image/gif"),
              (status = 400, description = "the path or query string is malformed, or the model is unknown; the message names it", body = causeway_core::api::ErrorBody),
              (status = 404, description = "no such clip, or no results for it and the model", body = causeway_core::api::ErrorBody),
              (status = 429, description = "a viewer's compute budget cannot pay for scoring this clip now; see Retry-After", body = causeway_core::api::ErrorBody)))]
pub async fn export_gif(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
    ApiQuery(q): ApiQuery<ModelQuery>,
) -> ApiResult<Response> {
    export(&state, &caller, &id, &q, Format::Gif).await
}

#[utoipa::path(get, path = "/api/clips/{id}/export.mp4", tag = "clips", params(("id" = i64, Path), ModelQuery),
    responses((status = 200, description = "the same narration as an H.264 MP4 (yuv420p, +faststart) at the clip's frame rate, encoded by ffmpeg (docs/export.md)", content_type = "video/mp4"),
              (status = 400, description = "the path or query string is malformed, or the model is unknown; the message names it", body = causeway_core::api::ErrorBody),
              (status = 404, description = "no such clip, or no results for it and the model", body = causeway_core::api::ErrorBody),
              (status = 429, description = "a viewer's compute budget cannot pay for scoring this clip now; see Retry-After", body = causeway_core::api::ErrorBody),
              (status = 503, description = "ffmpeg is not installed on the server", body = causeway_core::api::ErrorBody)))]
pub async fn export_mp4(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
    ApiQuery(q): ApiQuery<ModelQuery>,
) -> ApiResult<Response> {
    export(&state, &caller, &id, &q, Format::Mp4).await
}
