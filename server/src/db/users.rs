//! Reviewer accounts, their server-side sessions and the login attempts that rate-limit
//! guessing. Passwords are hashed with argon2id (the `argon2` crate's defaults, a random salt
//! per hash); sessions are random 256-bit tokens of which only the sha256 is stored, so the
//! database alone does not grant a session; logout deletes the row.

use anyhow::Context as _;
use argon2::Argon2;
use argon2::password_hash::rand_core::{OsRng, RngCore as _};
use argon2::password_hash::{PasswordHash, PasswordHasher, PasswordVerifier, SaltString};
use causeway_core::api::{Role, UserInfo};
use sha2::{Digest, Sha256};
use sqlx::{Executor, Sqlite};

/// A logged-in user, as a session resolves to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionUser {
    pub user_id: i64,
    pub name: String,
    pub role: Role,
    pub csrf_token: String,
}

/// How long a session lives.
pub const SESSION_HOURS: i64 = 12;

/// A random token, hex encoded (64 characters).
pub fn random_token() -> String {
    let mut bytes = [0u8; 32];
    OsRng.fill_bytes(&mut bytes);
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn token_hash(token: &str) -> String {
    format!("{:x}", Sha256::digest(token.as_bytes()))
}

/// Checks a user name: 1–64 characters of letters, digits, `.`, `_`, `-`.
pub fn check_name(name: &str) -> anyhow::Result<()> {
    anyhow::ensure!(
        !name.is_empty()
            && name.len() <= 64
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-')),
        "user name {name:?} must be 1–64 characters of letters, digits, '.', '_' and '-'"
    );
    anyhow::ensure!(
        name != "local",
        "\"local\" is the single-user local mode's name"
    );
    Ok(())
}

/// Hashes a password (argon2id, random salt).
pub fn hash_password(password: &str) -> anyhow::Result<String> {
    anyhow::ensure!(
        password.chars().count() >= 8,
        "a password needs at least 8 characters"
    );
    let salt = SaltString::generate(&mut OsRng);
    Argon2::default()
        .hash_password(password.as_bytes(), &salt)
        .map(|h| h.to_string())
        .map_err(|e| anyhow::anyhow!("cannot hash the password: {e}"))
}

/// Adds a user; a taken name is an error that says so.
pub async fn add_user(
    exec: impl Executor<'_, Database = Sqlite>,
    name: &str,
    role: Role,
    password: &str,
) -> anyhow::Result<()> {
    check_name(name)?;
    let hash = hash_password(password)?;
    let done = sqlx::query(
        "INSERT INTO users (name, role, password_hash) VALUES (?, ?, ?) ON CONFLICT (name) DO NOTHING",
    )
    .bind(name)
    .bind(role.as_str())
    .bind(hash)
    .execute(exec)
    .await
    .context("cannot add the user")?;
    anyhow::ensure!(
        done.rows_affected() == 1,
        "a user called {name:?} already exists"
    );
    Ok(())
}

/// Removes a user (and, by cascade, their sessions). Returns whether one was removed.
pub async fn remove_user(
    exec: impl Executor<'_, Database = Sqlite>,
    name: &str,
) -> anyhow::Result<bool> {
    let done = sqlx::query("DELETE FROM users WHERE name = ?")
        .bind(name)
        .execute(exec)
        .await
        .context("cannot remove the user")?;
    Ok(done.rows_affected() == 1)
}

pub async fn list_users(
    exec: impl Executor<'_, Database = Sqlite>,
) -> anyhow::Result<Vec<UserInfo>> {
    let rows: Vec<(String, String, String)> =
        sqlx::query_as("SELECT name, role, created_at FROM users ORDER BY name")
            .fetch_all(exec)
            .await
            .context("cannot list users")?;
    rows.into_iter()
        .map(|(name, role, created_at)| {
            Ok(UserInfo {
                role: Role::parse(&role)
                    .with_context(|| format!("database column users.role holds {role:?}"))?,
                name,
                created_at,
            })
        })
        .collect()
}

/// How many accounts have each role: the server refuses a non-loopback bind without an admin.
pub async fn count_admins(exec: impl Executor<'_, Database = Sqlite>) -> anyhow::Result<i64> {
    sqlx::query_scalar("SELECT COUNT(*) FROM users WHERE role = 'admin'")
        .fetch_one(exec)
        .await
        .context("cannot count admins")
}

pub async fn count_users(exec: impl Executor<'_, Database = Sqlite>) -> anyhow::Result<i64> {
    sqlx::query_scalar("SELECT COUNT(*) FROM users")
        .fetch_one(exec)
        .await
        .context("cannot count users")
}

/// The user if the password is right. Always runs one argon2 verification (against a dummy
/// hash for an unknown name), so the answer's timing does not reveal which names exist.
pub async fn verify(
    exec: impl Executor<'_, Database = Sqlite>,
    name: &str,
    password: &str,
) -> anyhow::Result<Option<(i64, Role)>> {
    let row: Option<(i64, String, String)> =
        sqlx::query_as("SELECT id, role, password_hash FROM users WHERE name = ?")
            .bind(name)
            .fetch_optional(exec)
            .await
            .context("cannot read the user")?;
    // A hash of a random password nobody knows, made once per process.
    static DUMMY: std::sync::LazyLock<String> =
        std::sync::LazyLock::new(|| hash_password(&random_token()).unwrap_or_default());
    let hash_text = row.as_ref().map_or(DUMMY.as_str(), |(_, _, h)| h.as_str());
    let ok = PasswordHash::new(hash_text)
        .map(|hash| {
            Argon2::default()
                .verify_password(password.as_bytes(), &hash)
                .is_ok()
        })
        .unwrap_or(false);
    match row {
        Some((id, role, _)) if ok => Ok(Some((
            id,
            Role::parse(&role)
                .with_context(|| format!("database column users.role holds {role:?}"))?,
        ))),
        _ => Ok(None),
    }
}

/// Starts a session; returns (cookie token, CSRF token).
pub async fn create_session(
    exec: impl Executor<'_, Database = Sqlite>,
    user_id: i64,
) -> anyhow::Result<(String, String)> {
    let token = random_token();
    let csrf = random_token();
    sqlx::query(
        "INSERT INTO sessions (token_sha256, user_id, csrf_token, expires_at)
         VALUES (?, ?, ?, strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?))",
    )
    .bind(token_hash(&token))
    .bind(user_id)
    .bind(&csrf)
    .bind(format!("+{SESSION_HOURS} hours"))
    .execute(exec)
    .await
    .context("cannot start a session")?;
    Ok((token, csrf))
}

/// The user behind a live session token.
pub async fn session_user(
    exec: impl Executor<'_, Database = Sqlite>,
    token: &str,
) -> anyhow::Result<Option<SessionUser>> {
    let row: Option<(i64, String, String, String)> = sqlx::query_as(
        "SELECT u.id, u.name, u.role, s.csrf_token FROM sessions s JOIN users u ON u.id = s.user_id
         WHERE s.token_sha256 = ? AND s.expires_at > strftime('%Y-%m-%dT%H:%M:%fZ', 'now')",
    )
    .bind(token_hash(token))
    .fetch_optional(exec)
    .await
    .context("cannot read the session")?;
    row.map(|(user_id, name, role, csrf_token)| {
        Ok(SessionUser {
            user_id,
            role: Role::parse(&role)
                .with_context(|| format!("database column users.role holds {role:?}"))?,
            name,
            csrf_token,
        })
    })
    .transpose()
}

/// Ends a session (logout).
pub async fn delete_session(
    exec: impl Executor<'_, Database = Sqlite>,
    token: &str,
) -> anyhow::Result<()> {
    sqlx::query("DELETE FROM sessions WHERE token_sha256 = ?")
        .bind(token_hash(token))
        .execute(exec)
        .await
        .context("cannot end the session")?;
    Ok(())
}

/// Records one login attempt.
pub async fn record_attempt(
    exec: impl Executor<'_, Database = Sqlite>,
    username: &str,
    address: &str,
    succeeded: bool,
) -> anyhow::Result<()> {
    sqlx::query("INSERT INTO login_attempts (username, address, succeeded) VALUES (?, ?, ?)")
        .bind(username)
        .bind(address)
        .bind(succeeded)
        .execute(exec)
        .await
        .context("cannot record a login attempt")?;
    Ok(())
}

/// Failed attempts in the last `minutes` for this account and for this address.
pub async fn recent_failures(
    exec: impl Executor<'_, Database = Sqlite>,
    username: &str,
    address: &str,
    minutes: u32,
) -> anyhow::Result<(i64, i64)> {
    sqlx::query_as(
        "SELECT COALESCE(SUM(username = ?1), 0), COALESCE(SUM(address = ?2), 0) FROM login_attempts
         WHERE succeeded = 0 AND at > strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?3)
               AND (username = ?1 OR address = ?2)",
    )
    .bind(username)
    .bind(address)
    .bind(format!("-{minutes} minutes"))
    .fetch_one(exec)
    .await
    .context("cannot count login attempts")
}
