//! The overview's "agreement between reviewers" (issue 26 item 3): Cohen's κ on the risk
//! object and on go/stop over the doubly-labelled clips, each with n and the two shares it is
//! made of, so a κ is never read without its basis.
//!
//! Why it is shaped so: the numbers are the server's (`GET /api/agreement`, computed by
//! `causeway_core::agreement`); this only words them. An undefined κ (both reviewers used a
//! single category throughout) says so instead of printing a number, and no doubly-labelled
//! clip says how to get some.

use causeway_core::agreement::{AgreementResponse, Kappa};
use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;

fn kappa_text(k: &Kappa) -> String {
    match (k.n, k.kappa) {
        (0, _) => "not measured".to_owned(),
        (_, None) => "undefined".to_owned(),
        (_, Some(v)) => format!("{v:.2}"),
    }
}

fn kappa_note(k: &Kappa) -> &'static str {
    match (k.n, k.kappa) {
        (0, _) => "no clip has two labels yet",
        (_, None) => {
            "both reviewers used one and the same category on every clip: chance agreement is 1"
        }
        (_, Some(v)) if v >= 0.8 => "strong agreement",
        (_, Some(v)) if v >= 0.6 => "substantial agreement",
        (_, Some(v)) if v >= 0.4 => "moderate agreement",
        (_, Some(v)) if v > 0.0 => "weak agreement",
        _ => "no better than chance",
    }
}

#[component]
pub fn Agreement(dataset: String) -> impl IntoView {
    let answer = RwSignal::new(None::<Result<AgreementResponse, api::ApiError>>);
    spawn_local(async move {
        let url = format!("/api/agreement?dataset={}", api::q(&dataset));
        answer.set(Some(api::get(&url).await));
    });
    let row = |what: &'static str, testid: &'static str, k: Kappa| {
        view! {
            <tr>
                <td>{what}</td>
                <td class="num" data-testid=testid data-kappa=k.kappa.map(|v| format!("{v:.6}")).unwrap_or_default()>{kappa_text(&k)}</td>
                <td class="num">{k.n}</td>
                <td class="num">{format!("{:.2}", k.observed)}</td>
                <td class="num">{format!("{:.2}", k.expected)}</td>
                <td class="meta">{kappa_note(&k)}</td>
            </tr>
        }
    };
    view! {
        <div class="agreement" data-testid="agreement">
            <h2>"Agreement between reviewers"</h2>
            {move || match answer.get() {
                None => view! { <p class="loading">"Loading reviewers' agreement…"</p> }.into_any(),
                Some(Err(e)) => view! { <p class="error">{e.message}</p> }.into_any(),
                Some(Ok(a)) if a.doubly_labelled == 0 => view! {
                    <p class="empty" data-testid="agreement-n" data-n="0">"No clip of this data set has two reviewers' labels yet. An admin sets the share of clips to label twice (blind) on the "<a href="/queue">"Queue"</a>" page."</p>
                }.into_any(),
                Some(Ok(a)) => view! {
                    <p class="meta" data-testid="agreement-n" data-n=a.doubly_labelled>{format!("Cohen's κ between the first and the blind second label, over {} doubly-labelled clips. Risk object: each label's object numbers (or none) are one category; go/stop: a label of cause none is go. p_o is how often the two agree, p_e how often they would by chance.", a.doubly_labelled)}</p>
                    <table class="metrics agreement-table">
                        <thead><tr><th>"on"</th><th>"κ"</th><th>"n"</th><th>"p_o"</th><th>"p_e"</th><th></th></tr></thead>
                        <tbody>
                            {row("risk object", "kappa-risk", a.risk_object.clone())}
                            {row("go / stop", "kappa-go-stop", a.go_stop.clone())}
                        </tbody>
                    </table>
                }.into_any(),
            }}
        </div>
    }
}
