//! The disagreement queue, adjudication, agreement and double-labelling routes (issue 26
//! item 3). Thin, as every handler: parse, check the role, call [`crate::service`].
//!
//! Roles: the queue, a clip's double-labelling status and its adjudications are for reviewers
//! (the queue shows reviewers' labels side by side, and blindness is decided per reviewer);
//! κ is for everyone who can read the overview; adjudicating and changing the share are for
//! admins only (403 with the JSON error body otherwise).

use std::sync::Arc;

use axum::extract::State;
use axum::{Extension, Json};
use causeway_core::agreement::{
    AdjudicateRequest, Adjudication, AgreementResponse, DisagreementQueue, DoubleLabelSettings,
    DoubleLabelStatus, DoubleLabelUpdate,
};
use causeway_core::api::{ClipKey, ErrorBody, Role};
use serde::Deserialize;

use super::AppState;
use super::auth::Caller;
use super::error::{ApiError, ApiResult};
use super::extract::{ApiJson, ApiPath, ApiQuery};

fn clip_key(id: &str) -> ApiResult<ClipKey> {
    ClipKey::parse(id).ok_or_else(|| ApiError::NotFound(format!("no clip with id {id:?}")))
}

/// `?dataset=&model=&operator=`.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct QueueQuery {
    /// A data set name; default: the default data set.
    pub dataset: Option<String>,
    /// The model whose answers the first list compares (name or sha256 prefix); default: the
    /// first served model.
    pub model: Option<String>,
    /// conv-mask (default), rgb-mask or feature.
    pub operator: Option<String>,
}

fn non_empty(s: &Option<String>) -> Option<&str> {
    s.as_deref().filter(|s| !s.is_empty())
}

#[utoipa::path(get, path = "/api/disagreements", tag = "review", params(QueueQuery),
    responses((status = 200, description = "clips where the model and a reviewer's label disagree (ranked by the model's margin), clips where two reviewers disagree, the caller's blind second labels to do, and the double-labelling share", body = DisagreementQueue),
              (status = 400, description = "an unknown data set, model or operator; the message names it", body = ErrorBody),
              (status = 403, description = "the caller is not a reviewer", body = ErrorBody)))]
pub async fn queue(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiQuery(q): ApiQuery<QueueQuery>,
) -> ApiResult<Json<DisagreementQueue>> {
    let name = caller.require(Role::Reviewer)?.to_owned();
    Ok(Json(
        state
            .service
            .disagreement_queue(
                non_empty(&q.dataset),
                non_empty(&q.model),
                non_empty(&q.operator),
                &name,
            )
            .await?,
    ))
}

/// `?dataset=`.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct AgreementQuery {
    pub dataset: Option<String>,
}

#[utoipa::path(get, path = "/api/agreement", tag = "review", params(AgreementQuery),
    responses((status = 200, description = "Cohen's kappa between the first and the blind second label, on the risk object and on go/stop, over the doubly-labelled clips (docs/metrics.md)", body = AgreementResponse),
              (status = 400, description = "an unknown data set", body = ErrorBody)))]
pub async fn agreement(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiQuery(q): ApiQuery<AgreementQuery>,
) -> ApiResult<Json<AgreementResponse>> {
    caller.require(Role::Viewer)?;
    Ok(Json(state.service.agreement(non_empty(&q.dataset)).await?))
}

#[utoipa::path(get, path = "/api/settings/double-labelling", tag = "review",
    responses((status = 200, description = "the share of clips labelled twice, blind to the first label", body = DoubleLabelSettings),
              (status = 403, description = "the caller is not a reviewer", body = ErrorBody)))]
pub async fn get_settings(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
) -> ApiResult<Json<DoubleLabelSettings>> {
    caller.require(Role::Reviewer)?;
    Ok(Json(state.service.double_label_settings().await?))
}

#[utoipa::path(put, path = "/api/settings/double-labelling", tag = "review", request_body = DoubleLabelUpdate,
    responses((status = 200, description = "the share as saved (audited)", body = DoubleLabelSettings),
              (status = 400, description = "the share is not a number from 0 to 1", body = ErrorBody),
              (status = 403, description = "only an admin may change it", body = ErrorBody)))]
pub async fn put_settings(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiJson(body): ApiJson<DoubleLabelUpdate>,
) -> ApiResult<Json<DoubleLabelSettings>> {
    let admin = caller.require(Role::Admin)?.to_owned();
    Ok(Json(
        state
            .service
            .set_double_label_share(body.share, &admin)
            .await?,
    ))
}

#[utoipa::path(get, path = "/api/clips/{id}/double-label", tag = "review", params(("id" = i64, Path)),
    responses((status = 200, description = "whether the clip is labelled twice and whether the caller is its blind second reviewer", body = DoubleLabelStatus),
              (status = 404, description = "no such clip", body = ErrorBody)))]
pub async fn status(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<Json<DoubleLabelStatus>> {
    caller.require(Role::Viewer)?;
    let key = clip_key(&id)?;
    // A viewer labels nothing, so is nobody's second reviewer: an empty name matches no one.
    let name = caller.require(Role::Reviewer).map(str::to_owned).ok();
    let mut status = state
        .service
        .double_label_status(key, name.as_deref().unwrap_or(""))
        .await?;
    if name.is_none() {
        status.blind_second_label = false;
        status.second_saved = false;
    }
    Ok(Json(status))
}

#[utoipa::path(get, path = "/api/clips/{id}/adjudications", tag = "review", params(("id" = i64, Path)),
    responses((status = 200, description = "every adjudication of the clip, oldest first (the audit)", body = Vec<Adjudication>),
              (status = 403, description = "the caller is not a reviewer", body = ErrorBody),
              (status = 404, description = "no such clip", body = ErrorBody)))]
pub async fn list_adjudications(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
) -> ApiResult<Json<Vec<Adjudication>>> {
    caller.require(Role::Reviewer)?;
    let key = clip_key(&id)?;
    Ok(Json(state.service.clip_adjudications(key).await?))
}

#[utoipa::path(post, path = "/api/clips/{id}/adjudication", tag = "review", params(("id" = i64, Path)),
    request_body = AdjudicateRequest,
    responses((status = 200, description = "the adjudication; the picked (or written) label is now the clip's ground truth, as a new label version", body = Adjudication),
              (status = 400, description = "the clip lacks two labels, or the pick or label is wrong; the message names it", body = ErrorBody),
              (status = 403, description = "only an admin may adjudicate", body = ErrorBody),
              (status = 404, description = "no such clip", body = ErrorBody),
              (status = 409, description = "the first label changed meanwhile; `current` holds it", body = ErrorBody)))]
pub async fn adjudicate(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiPath(id): ApiPath<String>,
    ApiJson(body): ApiJson<AdjudicateRequest>,
) -> ApiResult<Json<Adjudication>> {
    let admin = caller.require(Role::Admin)?.to_owned();
    let key = clip_key(&id)?;
    Ok(Json(state.service.adjudicate(key, &body, &admin).await?))
}
