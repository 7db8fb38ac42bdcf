//! `sqlx::migrate!` embeds `migrations/*.sql` at compile time; this makes cargo rebuild the
//! crate when a migration is added or edited.

fn main() {
    println!("cargo:rerun-if-changed=../migrations");
}
