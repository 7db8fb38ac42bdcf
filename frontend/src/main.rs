//! # causeway-frontend
//!
//! The browser explorer: a Leptos client-side app compiled to wasm32 and served as static files
//! by `causeway serve`. It answers "who made the driver stop?" for one clip at a time (player,
//! boxes, the paper's Fig. 5 risk chart, live what-if removals, the timeline, labelling) and
//! for the whole data set (the evaluation table, the filtered clip list).
//!
//! Why it is shaped so: every JSON body is a type of `causeway_core::api` (never a copy), and
//! every verdict is drawn with `causeway_core::decision`, so the browser cannot disagree with
//! the server or the command line. Routing is a small hand-written router over the History
//! API ([`route`]) because every view is a bookmarkable URL and the app has five pages. The
//! pure parts (URL parsing, captions, formatting) are plain functions tested natively.

mod agreement; // issue 26 item 3: inter-reviewer κ in the overview
mod api;
mod app;
mod caption;
mod clip;
mod clips;
mod format;
mod login;
mod overview;
mod overview_compare;
mod perception;
mod present;
mod queue; // issue 26 item 3: the disagreement queue and adjudication
mod route;
mod session;
mod settings; // issue 26 item 5: the key map, its overlay and settings page
mod supervision; // issue 28 item 1: what each model was trained with
mod upload;

fn main() {
    leptos::mount::mount_to_body(app::App);
}
