//! `GET/PUT/DELETE /api/preferences/keys`: the caller's own key map (issue 26 item 5).
//!
//! Why it is shaped so: a preference belongs to the logged-in user, so the routes take no user
//! name — there is no way to read or change someone else's map. Every role may keep one (a
//! viewer presents and steps through clips too); only a session is needed (401 without).

use std::sync::Arc;

use axum::extract::State;
use axum::{Extension, Json};
use causeway_core::api::{ErrorBody, Role};
use causeway_core::keymap::{KeyBindings, KeyBindingsUpdate};

use super::AppState;
use super::auth::Caller;
use super::error::ApiResult;
use super::extract::ApiJson;

#[utoipa::path(get, path = "/api/preferences/keys", tag = "preferences",
    responses((status = 200, description = "the caller's key map in effect: every action with its keys, and which the caller changed", body = KeyBindings),
              (status = 401, description = "not logged in", body = ErrorBody)))]
pub async fn get_keys(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
) -> ApiResult<Json<KeyBindings>> {
    let user = caller.require(Role::Viewer)?;
    Ok(Json(state.service.key_bindings(user).await?))
}

#[utoipa::path(put, path = "/api/preferences/keys", tag = "preferences", request_body = KeyBindingsUpdate,
    responses((status = 200, description = "the map as saved: the defaults with the request's actions replaced", body = KeyBindings),
              (status = 400, description = "an unknown action, a bad or reserved key, or one key on two actions; the message names them, and nothing is saved", body = ErrorBody),
              (status = 401, description = "not logged in", body = ErrorBody)))]
pub async fn put_keys(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
    ApiJson(body): ApiJson<KeyBindingsUpdate>,
) -> ApiResult<Json<KeyBindings>> {
    let user = caller.require(Role::Viewer)?;
    Ok(Json(state.service.set_key_bindings(user, &body).await?))
}

#[utoipa::path(delete, path = "/api/preferences/keys", tag = "preferences",
    responses((status = 200, description = "the defaults, now in effect for the caller", body = KeyBindings),
              (status = 401, description = "not logged in", body = ErrorBody)))]
pub async fn reset_keys(
    State(state): State<Arc<AppState>>,
    Extension(caller): Extension<Caller>,
) -> ApiResult<Json<KeyBindings>> {
    let user = caller.require(Role::Viewer)?;
    Ok(Json(state.service.reset_key_bindings(user).await?))
}
