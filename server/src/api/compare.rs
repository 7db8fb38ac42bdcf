//! The two-model diff's routes (issue 26 item 2): thin doors onto [`crate::service::compare`],
//! like every handler ([`super::routes`]): parse, check the role, call, encode.
//!
//! Why two routes: `/api/compare` is the overview's per-scenario paired table (with every
//! clip's diff, so a reader can recompute it), `/api/compare/clips` is the clips grid's page
//! of model A's list with each clip's diff against B, filtered and sorted by it.

use std::sync::Arc;

use axum::extract::State;
use axum::{Extension, Json};
use causeway_core::api::{ComparedClips, ErrorBody, ModelComparison, Role};
use serde::Deserialize;

use super::AppState;
use super::auth::Caller;
use super::error::ApiResult;
use super::extract::ApiQuery;
use crate::service::clips::ClipQuery;
use crate::service::compare::CompareQuery;

/// `?model=&model_b=&operator=&dataset=&split=`.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ComparisonQuery {
    /// Model A: a name or sha256 prefix (≥ 6); default: the first served model.
    pub model: Option<String>,
    /// Model B, required: another model's name or sha256 prefix.
    pub model_b: Option<String>,
    /// conv-mask (default), rgb-mask or feature; an attention model reads conv-mask.
    pub operator: Option<String>,
    /// One data set's clips; default: every imported data set.
    pub dataset: Option<String>,
    /// train, val or test (default).
    pub split: Option<String>,
}

#[utoipa::path(get, path = "/api/compare", tag = "metrics", params(ComparisonQuery),
    responses((status = 200, description = "model A against model B on one split: each clip's paired verdicts, and per scenario the paired counts with McNemar's test (exact binomial p below 25 discordant clips, else continuity-corrected chi-square)", body = ModelComparison),
              (status = 400, description = "a parameter is wrong (model_b missing, unknown or model A itself; an unknown split or data set); the message names it", body = ErrorBody)))]
pub async fn compare(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiQuery(q): ApiQuery<ComparisonQuery>,
) -> ApiResult<Json<ModelComparison>> {
    caller.require(Role::Viewer)?;
    // Issue 26: a blind second reviewer's verdicts are judged against their own labels.
    let view = super::routes::label_view(&state, &caller).await?;
    Ok(Json(
        state
            .service
            .compare(
                q.model.as_deref(),
                q.model_b.as_deref(),
                q.operator.as_deref(),
                q.dataset.as_deref(),
                q.split.as_deref(),
                &view,
            )
            .await?,
    ))
}

/// The list's filters (`/api/clips`'s, applied to model A) and the diff's own.
/// (The OpenAPI document lists both structs' parameters.)
#[derive(Debug, Default, Deserialize)]
pub struct CompareClipsQuery {
    #[serde(flatten)]
    pub list: ClipQuery,
    #[serde(flatten)]
    pub compare: CompareQuery,
}

#[utoipa::path(get, path = "/api/compare/clips", tag = "clips", params(ClipQuery, CompareQuery),
    responses((status = 200, description = "one page of model A's clip list with each clip's diff against model B and the `changed` facet; `sort=delta_p_go` / `-delta_p_go` orders by |ΔP(go)| between them", body = ComparedClips),
              (status = 400, description = "a filter is wrong (model_b missing, unknown or model A itself; an unknown `changed` value); the message names it", body = ErrorBody)))]
pub async fn compare_clips(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiQuery(q): ApiQuery<CompareClipsQuery>,
) -> ApiResult<Json<ComparedClips>> {
    caller.require(Role::Viewer)?;
    let view = super::routes::label_view(&state, &caller).await?;
    Ok(Json(
        state
            .service
            .compare_clips(&q.list, &q.compare, &view)
            .await?,
    ))
}
