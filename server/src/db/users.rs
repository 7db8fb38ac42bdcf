//! Reviewer accounts, their server-side sessions and the login attempts that rate-limit
//! guessing. Passwords are hashed with argon2id (the `argon2` crate's defaults, a random salt
//! per hash); sessions are random 256-bit tokens of which only the sha256 is stored, so the
//! database alone does not grant a session; logout deletes the row.
//!
//! Why the password work is shaped so: one argon2id computation takes tens of milliseconds of
//! a core and 19 MiB of memory, on purpose. Run on the async workers, a burst of logins
//! stalls every other route; run unbounded, it multiplies the memory. So every hash and
//! verification goes through [`PasswordWork`]: tokio's blocking pool behind one process-wide
//! semaphore (`--password-workers`, at most the number of cores), with a bounded queue in
//! front (16 per permit), so a flood is answered "busy" instead of piling up. The permit
//! travels into the blocking closure, so a client that disconnects cannot free a slot its
//! computation holds. Each computation also runs in one of the pool's own argon2 memory
//! buffers (at most one per permit, kept for the process's life) instead of the crate's
//! allocation of 19 MiB per call: freed on whichever blocking thread ran the check, those
//! blocks stayed in the allocator's per-thread arenas, and in the benchmark 23 checks grew the
//! process by 230 MB; reused, the first check adds one buffer and later bursts add nothing.
//! The glue that does so ([`verify_in`], [`hash_in`]) is hand-written around the crate's
//! `hash_password_into_with_memory` because the crate offers no verifier that takes memory.
//!
//! `login_attempts` holds one row per password actually checked (an attempt refused before
//! the check, by the back-off of `api::auth`, writes nothing): [`pair_failures`] reads a
//! (user name, address) pair's failures since its last success from it.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use anyhow::Context as _;
use argon2::password_hash::rand_core::{OsRng, RngCore as _};
use argon2::password_hash::{Output, PasswordHash, SaltString};
use argon2::{Algorithm, Argon2, Block, Params, Version};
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

/// Password work refused because the queue in front of the workers is full.
#[derive(Debug, thiserror::Error)]
pub enum PasswordError {
    #[error(
        "{waiting} password checks are already waiting for the {workers} password worker(s); try again in a moment"
    )]
    Busy { waiting: usize, workers: usize },
    #[error(transparent)]
    Internal(#[from] anyhow::Error),
}

/// How many password computations may wait per worker before new ones are refused (at tens
/// of milliseconds each, a full queue drains in about a second per worker).
pub const PASSWORD_QUEUE_PER_WORKER: usize = 16;

/// The bounded pool every argon2 computation of this process runs on (see the module doc).
#[derive(Debug)]
pub struct PasswordWork {
    permits: Arc<tokio::sync::Semaphore>,
    workers: usize,
    waiting: AtomicUsize,
    /// Verifications run so far (hashes of new passwords not counted).
    checks: AtomicU64,
    /// argon2 working memory, reused: at most one buffer per permit is ever made.
    memory: Mutex<Vec<Vec<Block>>>,
}

impl PasswordWork {
    fn new(workers: usize) -> Self {
        Self {
            permits: Arc::new(tokio::sync::Semaphore::new(workers)),
            workers,
            waiting: AtomicUsize::new(0),
            checks: AtomicU64::new(0),
            memory: Mutex::new(Vec::new()),
        }
    }

    /// How many computations may run at once.
    pub fn workers(&self) -> usize {
        self.workers
    }

    /// How many passwords this process has verified.
    pub fn checks(&self) -> u64 {
        self.checks.load(Ordering::Relaxed)
    }

    /// Runs `job` on the blocking pool once a permit is free, lending it an argon2 memory
    /// buffer; refuses at once when the queue is full. A caller that stops waiting does not
    /// stop a job that started, nor free its permit early.
    async fn run<T: Send + 'static>(
        &'static self,
        job: impl FnOnce(&mut Vec<Block>) -> T + Send + 'static,
    ) -> Result<T, PasswordError> {
        let permit = match self.permits.clone().try_acquire_owned() {
            Ok(permit) => permit,
            Err(_) => {
                let queued = self.waiting.fetch_add(1, Ordering::AcqRel);
                // Leaves the queue on every path out, a dropped (cancelled) wait included.
                let _leave = LeaveQueue(&self.waiting);
                if queued >= self.workers * PASSWORD_QUEUE_PER_WORKER {
                    return Err(PasswordError::Busy {
                        waiting: queued,
                        workers: self.workers,
                    });
                }
                self.permits
                    .clone()
                    .acquire_owned()
                    .await
                    .map_err(|e| anyhow::anyhow!("the password workers stopped: {e}"))?
            }
        };
        tokio::task::spawn_blocking(move || {
            let _permit = permit;
            let buffers = || self.memory.lock().unwrap_or_else(|p| p.into_inner());
            let mut memory = buffers().pop().unwrap_or_default();
            let out = job(&mut memory);
            buffers().push(memory);
            out
        })
        .await
        .map_err(|e| anyhow::anyhow!("a password computation failed: {e}").into())
    }
}

struct LeaveQueue<'a>(&'a AtomicUsize);

impl Drop for LeaveQueue<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::AcqRel);
    }
}

static PASSWORD_WORK: OnceLock<PasswordWork> = OnceLock::new();

/// The cores this process may use.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The default pool size: half the cores, at least one, so a flood of logins leaves the other
/// half to everything else.
pub fn default_password_workers() -> usize {
    (cores() / 2).max(1)
}

/// Sizes the process's password pool (`causeway serve --password-workers`): 1 to the number
/// of cores, before any password work ran.
pub fn configure_password_workers(workers: usize) -> anyhow::Result<()> {
    let cores = cores();
    anyhow::ensure!(
        (1..=cores).contains(&workers),
        "--password-workers {workers}: give 1 to {cores} (the cores of this machine)"
    );
    let pool = PASSWORD_WORK.get_or_init(|| PasswordWork::new(workers));
    anyhow::ensure!(
        pool.workers == workers,
        "the password pool already runs with {} worker(s)",
        pool.workers
    );
    Ok(())
}

/// The process's password pool ([`default_password_workers`] unless configured).
pub fn password_work() -> &'static PasswordWork {
    PASSWORD_WORK.get_or_init(|| PasswordWork::new(default_password_workers()))
}

/// Hashes a password (argon2id, random salt), on the calling thread: the async callers go
/// through [`PasswordWork`].
pub fn hash_password(password: &str) -> anyhow::Result<String> {
    hash_password_in(&mut Vec::new(), password)
}

/// [`hash_password`] in the given argon2 memory.
fn hash_password_in(memory: &mut Vec<Block>, password: &str) -> anyhow::Result<String> {
    anyhow::ensure!(
        password.chars().count() >= 8,
        "a password needs at least 8 characters"
    );
    hash_in(memory, password.as_bytes())
        .map_err(|e| anyhow::anyhow!("cannot hash the password: {e}"))
}

/// What `PasswordHasher::hash_password` of `Argon2::default()` makes (argon2id, version 0x13,
/// the default parameters, a random salt), computed in `memory` like [`verify_in`].
fn hash_in(memory: &mut Vec<Block>, password: &[u8]) -> argon2::password_hash::Result<String> {
    let argon2 = Argon2::default();
    let params = argon2.params().clone();
    let salt = SaltString::generate(&mut OsRng);
    let mut salt_bytes = [0u8; 64];
    let raw_salt = salt.as_salt().decode_b64(&mut salt_bytes)?;
    if memory.len() < params.block_count() {
        memory.resize(params.block_count(), Block::default());
    }
    let output_len = params.output_len().unwrap_or(Params::DEFAULT_OUTPUT_LEN);
    let output = Output::init_with(output_len, |out| {
        Ok(argon2.hash_password_into_with_memory(password, raw_salt, out, &mut memory[..])?)
    })?;
    let hash = PasswordHash {
        algorithm: Algorithm::default().ident(),
        version: Some(Version::default().into()),
        params: argon2::password_hash::ParamsString::try_from(&params)?,
        salt: Some(salt.as_salt()),
        hash: Some(output),
    };
    Ok(hash.to_string())
}

/// Checks `password` against a PHC string as `PasswordVerifier::verify_password` does (same
/// algorithm, version, parameters and salt; a constant-time comparison of the outputs), but in
/// `memory`, grown to the parameters' size once and then reused: the crate's own verifier
/// allocates 19 MiB per call (see the module doc for why that matters).
fn verify_in(memory: &mut Vec<Block>, password: &[u8], phc: &str) -> bool {
    let Ok(hash) = PasswordHash::new(phc) else {
        return false;
    };
    let (Some(salt), Some(expected)) = (hash.salt, hash.hash) else {
        return false;
    };
    let parts = (
        Algorithm::try_from(hash.algorithm),
        hash.version
            .map_or(Ok(Version::default()), Version::try_from),
        Params::try_from(&hash),
    );
    let (Ok(algorithm), Ok(version), Ok(params)) = parts else {
        return false;
    };
    let mut salt_bytes = [0u8; 64];
    let Ok(salt) = salt.decode_b64(&mut salt_bytes) else {
        return false;
    };
    if memory.len() < params.block_count() {
        memory.resize(params.block_count(), Block::default());
    }
    let argon2 = Argon2::new(algorithm, version, params);
    Output::init_with(expected.len(), |out| {
        Ok(argon2.hash_password_into_with_memory(password, salt, out, &mut memory[..])?)
    })
    .is_ok_and(|computed| computed == expected)
}

/// Adds a user; a taken name is an error that says so.
pub async fn add_user(
    exec: impl Executor<'_, Database = Sqlite>,
    name: &str,
    role: Role,
    password: &str,
) -> anyhow::Result<()> {
    check_name(name)?;
    let password = password.to_owned();
    let hash = password_work()
        .run(move |memory| hash_password_in(memory, &password))
        .await
        .map_err(anyhow::Error::from)??;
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
/// hash for an unknown name), so the answer's timing does not reveal which names exist; it
/// runs on [`PasswordWork`], which may refuse it as busy.
pub async fn verify(
    exec: impl Executor<'_, Database = Sqlite>,
    name: &str,
    password: &str,
) -> Result<Option<(i64, Role)>, PasswordError> {
    let row: Option<(i64, String, String)> =
        sqlx::query_as("SELECT id, role, password_hash FROM users WHERE name = ?")
            .bind(name)
            .fetch_optional(exec)
            .await
            .context("cannot read the user")?;
    // A hash of a random password nobody knows, made once per process (on a password worker,
    // by the first check that needs it). It is checked only for a name with no account, so
    // its password never lets anyone in; it exists to make that check cost the same.
    static DUMMY: OnceLock<String> = OnceLock::new();
    let stored = row.as_ref().map(|(_, _, h)| h.clone());
    let password = password.to_owned();
    let work = password_work();
    let ok = work
        .run(move |memory| {
            let hash_text = match &stored {
                Some(h) => h.as_str(),
                None => DUMMY
                    .get_or_init(|| hash_in(memory, random_token().as_bytes()).unwrap_or_default()),
            };
            verify_in(memory, password.as_bytes(), hash_text)
        })
        .await?;
    work.checks.fetch_add(1, Ordering::Relaxed);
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

/// Deletes the login attempts older than `hours` (the back-off's window); the rows deleted.
/// The back-off reads the same afterwards: [`pair_failures`] never counts a failure that old,
/// and a success that old only resets failures older still. Without this the table grows by
/// one row per password ever checked (the server runs it hourly).
pub async fn prune_login_attempts(
    exec: impl Executor<'_, Database = Sqlite>,
    hours: u32,
) -> anyhow::Result<u64> {
    let done = sqlx::query(
        "DELETE FROM login_attempts WHERE at <= strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?)",
    )
    .bind(format!("-{hours} hours"))
    .execute(exec)
    .await
    .context("cannot prune old login attempts")?;
    Ok(done.rows_affected())
}

/// A (user name, address) pair's failed logins since its last success, within a window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairFailures {
    pub failures: u32,
    /// Seconds since the newest of them (`None` without failures).
    pub since_last_s: Option<f64>,
}

/// The failures of one (user name, address) pair since its last success (a success resets the
/// pair), counting only those in the last `hours` (old mistakes are forgiven).
pub async fn pair_failures(
    exec: impl Executor<'_, Database = Sqlite>,
    username: &str,
    address: &str,
    hours: u32,
) -> anyhow::Result<PairFailures> {
    let (failures, since_last_s): (i64, Option<f64>) = sqlx::query_as(
        "SELECT COUNT(*), (julianday('now') - julianday(MAX(at))) * 86400.0 FROM login_attempts
         WHERE username = ?1 AND address = ?2 AND succeeded = 0
           AND at > strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?3)
           AND id > COALESCE((SELECT MAX(id) FROM login_attempts
                              WHERE username = ?1 AND address = ?2 AND succeeded = 1), 0)",
    )
    .bind(username)
    .bind(address)
    .bind(format!("-{hours} hours"))
    .fetch_one(exec)
    .await
    .context("cannot count login attempts")?;
    Ok(PairFailures {
        failures: u32::try_from(failures).unwrap_or(u32::MAX),
        since_last_s,
    })
}

/// The store's clock `seconds` from now, as `2026-12-21T10:15:03Z` (the clock the attempts'
/// times are written with).
pub async fn time_after(
    exec: impl Executor<'_, Database = Sqlite>,
    seconds: u64,
) -> anyhow::Result<String> {
    sqlx::query_scalar("SELECT strftime('%Y-%m-%dT%H:%M:%SZ', 'now', ?)")
        .bind(format!("+{seconds} seconds"))
        .fetch_one(exec)
        .await
        .context("cannot read the store's clock")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn pruning_keeps_what_the_back_off_counts_and_deletes_the_rest() {
        let dir = tempfile::tempdir().expect("tempdir");
        let db = crate::db::Db::open(&dir.path().join("c.db"))
            .await
            .expect("open");
        let pool = db.pool();
        // Old: a failure and a success 30 h ago; recent: two failures of the same pair.
        for (succeeded, age) in [
            (0, "-30 hours"),
            (1, "-29 hours"),
            (0, "-2 hours"),
            (0, "-1 hours"),
        ] {
            sqlx::query(
                "INSERT INTO login_attempts (username, address, succeeded, at)
                 VALUES ('ana', '10.0.0.1', ?, strftime('%Y-%m-%dT%H:%M:%fZ', 'now', ?))",
            )
            .bind(succeeded)
            .bind(age)
            .execute(pool)
            .await
            .expect("insert");
        }
        let before = pair_failures(pool, "ana", "10.0.0.1", 24)
            .await
            .expect("count");
        assert_eq!(before.failures, 2);
        assert_eq!(prune_login_attempts(pool, 24).await.expect("prune"), 2);
        let after = pair_failures(pool, "ana", "10.0.0.1", 24)
            .await
            .expect("count");
        assert_eq!(after.failures, before.failures);
        let left: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM login_attempts")
            .fetch_one(pool)
            .await
            .expect("count rows");
        assert_eq!(left, 2);
        assert_eq!(prune_login_attempts(pool, 24).await.expect("prune"), 0);
    }

    #[test]
    fn the_pooled_verification_agrees_with_the_crates_own() {
        use argon2::password_hash::{PasswordHasher as _, PasswordVerifier as _};
        let phc = hash_password("correct horse battery").expect("hash");
        let parsed = PasswordHash::new(&phc).expect("phc");
        let mut memory = Vec::new();
        for (password, right) in [
            ("correct horse battery", true),
            ("correct horse batterY", false),
        ] {
            assert_eq!(verify_in(&mut memory, password.as_bytes(), &phc), right);
            assert_eq!(
                Argon2::default()
                    .verify_password(password.as_bytes(), &parsed)
                    .is_ok(),
                right
            );
        }
        let blocks = memory.len();
        assert!(verify_in(&mut memory, b"correct horse battery", &phc));
        assert_eq!(memory.len(), blocks, "the memory is reused, not grown");
        assert!(!verify_in(&mut memory, b"anything", "not a PHC string"));
        // What the pooled hash makes is what the crate's own hasher makes, but for the salt.
        let ours = PasswordHash::new(&phc).expect("phc");
        let salt = SaltString::generate(&mut OsRng);
        let theirs = Argon2::default()
            .hash_password(b"x", &salt)
            .expect("the crate's hash");
        assert_eq!(
            (ours.algorithm, ours.version, ours.params.to_string()),
            (theirs.algorithm, theirs.version, theirs.params.to_string())
        );
        assert_eq!(ours.hash.map(|h| h.len()), theirs.hash.map(|h| h.len()));
    }
}
