//! The shell: who is logged in, the header, the `?` overlay, and which page the URL shows.
//!
//! Why it is shaped so: the session lives in [`crate::session`] (loaded once, shared as
//! context), which every page imports; this shell depends only on the pages, never the other
//! way round. Pages switch on a memo of the path only, so changing the query (a filter, the
//! frame) never rebuilds a page.

use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;
use crate::route::{self, ClipRoute, Page};
use crate::session::{Session, session};

#[component]
pub fn App() -> impl IntoView {
    let loc = route::provide_location();
    let session = Session::start();
    provide_context(session);
    session.reload();
    // Issue 26: the user's key map, loaded per login.
    crate::settings::provide_keymap();

    // A named clip whose key is known is the keyed page (see `route`): renaming the URL of an
    // open clip never rebuilds it.
    let page = Memo::new(move |_| route::resolve_known(route::parse_page(&loc.path.get())));
    // Nobody logged in (and not local mode): every page but the login page sends you there.
    Effect::new(move |_| {
        let anonymous = session
            .info
            .with(|i| i.as_ref().is_some_and(|i| i.user.is_none()));
        if anonymous && page.get() != Page::Login {
            let back = format!("{}{}", loc.path.get_untracked(), {
                let q = loc.query.get_untracked();
                if q.is_empty() {
                    String::new()
                } else {
                    format!("?{q}")
                }
            });
            route::navigate(&format!("/login?next={}", api::q(&back)));
        }
    });
    let _ = window_event_listener(leptos::ev::keydown, move |ev| {
        if crate::clip::keys::typing_in_a_field(&ev) {
            return;
        }
        if ev.key() == "Escape" {
            session.help_open.set(false);
        } else if crate::settings::is_help_key(&ev) {
            session.help_open.update(|o| *o = !*o);
        }
    });

    view! {
        <Header page=page />
        <main class="page">
            {move || {
                let ready = session.info.with(|i| i.is_some());
                if let Some(e) = session.error.get() {
                    return view! { <p class="error">{e}</p> }.into_any();
                }
                if !ready {
                    return view! { <p class="loading">"Connecting to the server…"</p> }.into_any();
                }
                match page.get() {
                    Page::Overview => view! { <crate::overview::Overview /> }.into_any(),
                    Page::Clips => view! { <crate::clips::ClipsPage /> }.into_any(),
                    Page::Clip(ClipRoute::Key(id)) => view! { <crate::clip::ClipView id=id /> }.into_any(),
                    Page::Present(ClipRoute::Key(id)) => view! { <crate::present::Presenter id=id /> }.into_any(),
                    Page::Clip(ClipRoute::Named { dataset, clip })
                    | Page::Present(ClipRoute::Named { dataset, clip }) => {
                        view! { <ResolveClip dataset=dataset clip=clip /> }.into_any()
                    }
                    Page::Login => view! { <crate::login::LoginPage /> }.into_any(),
                    Page::Settings => view! { <crate::settings::SettingsPage /> }.into_any(),
                    Page::Queue => view! { <crate::queue::QueuePage /> }.into_any(),
                    Page::NotFound => view! {
                        <p class="error">"There is no such page. "<a href="/">"Go to the overview."</a></p>
                    }
                    .into_any(),
                }
            }}
        </main>
        <Show when=move || session.help_open.get()>
            <crate::settings::KeyboardHelp />
        </Show>
    }
}

/// A named clip URL whose key this session does not know yet: asks the server once, then
/// lets the page switch open the keyed page (issue 25).
#[component]
fn ResolveClip(dataset: String, clip: causeway_core::ClipId) -> impl IntoView {
    let failed = RwSignal::new(None::<String>);
    let url = route::clip_name_api(&dataset, &clip);
    spawn_local(async move {
        match api::get::<causeway_core::api::ClipRef>(&url).await {
            Ok(r) => {
                route::remember_clip(r.id, &r.dataset, &r.clip);
                route::reread_path();
            }
            Err(e) => failed.set(Some(e.message)),
        }
    });
    view! {
        {move || match failed.get() {
            None => view! { <p class="loading">"Finding the clip…"</p> }.into_any(),
            Some(message) => view! {
                <p class="error" data-testid="clip-not-found">{message}" "<a href="/clips">"Back to the clips."</a></p>
            }
            .into_any(),
        }}
    }
}

/// The top bar: where you are, who you are.
#[component]
fn Header(page: Memo<Page>) -> impl IntoView {
    let session = session();
    let logout = move |_| {
        spawn_local(async move {
            let _ = api::send::<_, serde_json::Value>(
                api::Method::Post,
                "/api/logout",
                &serde_json::json!({}),
            )
            .await;
            session.refresh().await;
            route::navigate("/login");
        });
    };
    let filter = session.last_filter;
    view! {
        <header class="top" class:hidden=move || matches!(page.get(), Page::Present(_))>
            <a class="brand" href="/">"Causeway"</a>
            <nav>
                <a href="/" class:active=move || page.get() == Page::Overview>"Overview"</a>
                <a
                    href=move || {
                        let f = filter.get();
                        if f.is_empty() { "/clips".to_owned() } else { format!("/clips?{f}") }
                    }
                    class:active=move || matches!(page.get(), Page::Clips | Page::Clip(_))
                >
                    "Clips"
                </a>
                <a href="/queue" data-testid="nav-queue" class:active=move || page.get() == Page::Queue>"Queue"</a>
            </nav>
            <span class="spacer"></span>
            <a href="/settings" data-testid="nav-settings" class:active=move || page.get() == Page::Settings title="your keys">"Settings"</a>
            <button class="link" title="Keyboard shortcuts (?)" on:click=move |_| session.help_open.update(|o| *o = !*o)>
                "Keys ?"
            </button>
            {move || {
                session
                    .info
                    .get()
                    .map(|info| match (info.user, info.role) {
                        (Some(user), Some(role)) => view! {
                            <span class="who" data-testid="who">
                                {user}
                                " · "
                                <span class=format!("role role-{role}")>{role.to_string()}</span>
                            </span>
                            {(!info.local_mode)
                                .then(|| view! { <button class="link" on:click=logout>"Log out"</button> })}
                        }
                        .into_any(),
                        _ => view! { <a href="/login">"Log in"</a> }.into_any(),
                    })
            }}
        </header>
    }
}
