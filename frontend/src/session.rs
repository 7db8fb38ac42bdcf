//! Who is logged in, and the little the pages share across page changes (the clip list's
//! filter, the `?` overlay, label mode).
//!
//! Why a module of its own: every page reads the session, and the shell (`app.rs`) shows the
//! pages. With the session in `app.rs` each page imported the shell that imported it (a
//! five-file circle); here each page depends on this module and the shell only on the pages.
//! It is loaded once and shared as a Leptos context; every page reads `can_review` from it, so
//! a viewer's screens simply do not render edit controls (the server refuses the requests
//! anyway).

use causeway_core::api::{Role, SessionInfo};
use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;
use crate::route;

/// The query key of a clip's URL that carries the clip list's filter (itself a query string,
/// encoded), so that a reload of a clip keeps "3 of 7 in the filter" and J / K.
pub const FILTER_KEY: &str = "filter";

/// The logged-in user, shared by every page.
#[derive(Debug, Clone, Copy)]
pub struct Session {
    pub info: RwSignal<Option<SessionInfo>>,
    pub error: RwSignal<Option<String>>,
    /// The clip list's last query, for J / K in the clip view.
    pub last_filter: RwSignal<String>,
    pub help_open: RwSignal<bool>,
    /// Clicks on boxes set the risk object only in label mode (the toggle in the label panel,
    /// key E); outside it a click inspects. Kept across clips: a labeller walking the queue
    /// with J stays in it.
    pub label_mode: RwSignal<bool>,
}

impl Session {
    /// A session not loaded yet; the filter comes from the URL's [`FILTER_KEY`] when a clip's
    /// URL carries one (a reload, a shared link).
    pub fn start() -> Self {
        let pairs = route::location().pairs_untracked();
        let filter = route::get(&pairs, FILTER_KEY)
            .map(str::to_owned)
            .unwrap_or_default();
        Session {
            info: RwSignal::new(None),
            error: RwSignal::new(None),
            last_filter: RwSignal::new(filter),
            help_open: RwSignal::new(false),
            label_mode: RwSignal::new(false),
        }
    }

    pub fn role(&self) -> Option<Role> {
        self.info.with(|i| i.as_ref().and_then(|i| i.role))
    }
    pub fn can_review(&self) -> bool {
        self.role().is_some_and(Role::can_review)
    }
    /// The logged-in user's name (none in local mode without accounts, or before login).
    pub fn user(&self) -> Option<String> {
        self.info
            .with_untracked(|i| i.as_ref().and_then(|i| i.user.clone()))
    }
    /// Reloads `GET /api/session` (after login or logout).
    pub fn reload(self) {
        spawn_local(self.refresh());
    }

    /// The same, to await before navigating (else the old, anonymous session would send the
    /// next page straight back to the login page).
    pub async fn refresh(self) {
        match api::get::<SessionInfo>("/api/session").await {
            Ok(info) => {
                api::set_csrf_token(&info.csrf_token);
                self.info.set(Some(info));
                self.error.set(None);
            }
            Err(e) => self.error.set(Some(e.message)),
        }
    }
}

pub fn session() -> Session {
    expect_context::<Session>()
}
