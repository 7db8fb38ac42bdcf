//! The login page: a name and a password, then back to where you were going.

use causeway_core::api::LoginRequest;
use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;
use crate::route;
use crate::session::session;

#[component]
pub fn LoginPage() -> impl IntoView {
    let session = session();
    let username = RwSignal::new(String::new());
    let password = RwSignal::new(String::new());
    let error = RwSignal::new(None::<String>);
    let busy = RwSignal::new(false);
    let submit = move |ev: leptos::ev::SubmitEvent| {
        ev.prevent_default();
        busy.set(true);
        spawn_local(async move {
            let body = LoginRequest {
                username: username.get_untracked(),
                password: password.get_untracked(),
            };
            match api::send::<_, serde_json::Value>(api::Method::Post, "/api/login", &body).await {
                Ok(_) => {
                    error.set(None);
                    let next = route::get(&route::location().pairs(), "next")
                        .filter(|n| {
                            n.starts_with('/') && !n.starts_with("//") && !n.starts_with("/login")
                        })
                        .unwrap_or("/")
                        .to_owned();
                    session.refresh().await;
                    route::navigate(&next);
                }
                Err(e) => error.set(Some(e.message)),
            }
            busy.set(false);
        });
    };
    let local = move || {
        session
            .info
            .with(|i| i.as_ref().is_some_and(|i| i.local_mode))
    };
    view! {
        <section class="login">
            <h1>"Log in to Causeway"</h1>
            <Show when=local>
                <p class="hint">"This server runs in single-user local mode: you are already logged in. "<a href="/">"Go to the overview."</a></p>
            </Show>
            <form on:submit=submit>
                <label>"Name"<input name="username" autocomplete="username" prop:value=username on:input=move |ev| username.set(event_target_value(&ev)) /></label>
                <label>"Password"<input name="password" type="password" autocomplete="current-password" prop:value=password on:input=move |ev| password.set(event_target_value(&ev)) /></label>
                <button type="submit" class="primary" prop:disabled=busy>{move || if busy.get() { "Logging in…" } else { "Log in" }}</button>
            </form>
            {move || error.get().map(|e| view! { <p class="error" data-testid="login-error">{e}</p> })}
        </section>
    }
}
