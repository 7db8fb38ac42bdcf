//! Slowloris and friends against the real `causeway serve` on loopback: a half-sent request
//! head is closed after the header-read timeout (even when it keeps dripping bytes), an idle
//! kept-alive connection is closed after the same time, the connection cap holds (the next
//! connection waits until one closes), a kept-alive connection closes at its keep-alive age,
//! `--keep-alive-secs 0` answers one request per connection, and SIGTERM still stops the
//! server promptly with idle connections open (the graceful shutdown of the own accept loop).
//! Raw TCP, so nothing in a client library hides what the server does.

mod api_support;

use std::io::{ErrorKind, Read as _, Write as _};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use api_support::*;

/// `host:port` of a started server.
fn authority(server: &Server) -> String {
    server
        .base
        .strip_prefix("http://")
        .expect("an http:// base")
        .to_owned()
}

fn connect(server: &Server) -> TcpStream {
    let stream = TcpStream::connect(authority(server)).expect("connect to the server");
    stream.set_nodelay(true).expect("nodelay");
    stream
}

/// The first half of a request head: no blank line ends it.
fn half_head(server: &Server) -> String {
    format!(
        "GET /api/session HTTP/1.1\r\nHost: {}\r\nUser-Agent: slow",
        authority(server)
    )
}

fn full_request(server: &Server) -> String {
    format!(
        "GET /api/session HTTP/1.1\r\nHost: {}\r\n\r\n",
        authority(server)
    )
}

/// Reads until the server closes the connection (EOF or reset) and returns when it did, or
/// `None` if it is still open after `limit`.
fn wait_for_close(stream: &mut TcpStream, limit: Duration) -> Option<Instant> {
    let deadline = Instant::now() + limit;
    let mut buf = [0u8; 4096];
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return None;
        }
        stream.set_read_timeout(Some(left)).expect("read timeout");
        match stream.read(&mut buf) {
            Ok(0) => return Some(Instant::now()),
            Ok(_) => continue,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                return None;
            }
            Err(_) => return Some(Instant::now()), // reset: closed too
        }
    }
}

/// Reads one whole response (head and a `Content-Length` body); `None` if none came within
/// `limit`.
fn read_response(stream: &mut TcpStream, limit: Duration) -> Option<String> {
    let deadline = Instant::now() + limit;
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    loop {
        let text = String::from_utf8_lossy(&got).into_owned();
        if let Some(end) = text.find("\r\n\r\n") {
            let length = text[..end]
                .lines()
                .find_map(|l| {
                    let (name, value) = l.split_once(':')?;
                    name.eq_ignore_ascii_case("content-length")
                        .then(|| value.trim().parse::<usize>().ok())
                        .flatten()
                })
                .unwrap_or(0);
            if got.len() >= end + 4 + length {
                return Some(text);
            }
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return None;
        }
        stream.set_read_timeout(Some(left)).expect("read timeout");
        match stream.read(&mut buf) {
            Ok(0) => return (!got.is_empty()).then_some(text),
            Ok(n) => got.extend_from_slice(&buf[..n]),
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                return None;
            }
            Err(e) => panic!("reading the response: {e}"),
        }
    }
}

#[test]
fn a_half_sent_request_head_is_closed_after_the_header_read_timeout() {
    let store = Store::new();
    let server = Server::start(&store, &["--header-read-timeout-secs", "1"]);

    // A complete request is answered as usual.
    let mut ok = connect(&server);
    ok.write_all(full_request(&server).as_bytes())
        .expect("send");
    let answer = read_response(&mut ok, Duration::from_secs(10)).expect("an answer");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");

    // Half a head, then silence: closed after about a second, not before.
    let mut slow = connect(&server);
    let sent = Instant::now();
    slow.write_all(half_head(&server).as_bytes()).expect("send");
    let closed = wait_for_close(&mut slow, Duration::from_secs(8))
        .expect("a half-sent head must be closed within 8 s with a 1 s header-read timeout");
    let after = closed - sent;
    assert!(
        after >= Duration::from_millis(900) && after < Duration::from_secs(5),
        "closed after {after:?}, expected about 1 s"
    );

    // Dripping one byte of the head every 200 ms does not keep it open.
    let mut drip = connect(&server);
    let started = Instant::now();
    let mut closed_at = None;
    for byte in half_head(&server).bytes().chain(std::iter::repeat(b'x')) {
        if drip.write_all(&[byte]).is_err() {
            closed_at = Some(Instant::now());
            break;
        }
        if let Some(at) = wait_for_close(&mut drip, Duration::from_millis(200)) {
            closed_at = Some(at);
            break;
        }
        if started.elapsed() > Duration::from_secs(8) {
            break;
        }
    }
    let closed_at = closed_at.expect("a dripping head must be closed within 8 s");
    assert!(
        closed_at - started < Duration::from_secs(5),
        "the dripping head was closed only after {:?}",
        closed_at - started
    );
}

#[test]
fn an_idle_kept_alive_connection_closes_after_the_header_read_timeout() {
    let store = Store::new();
    let server = Server::start(&store, &["--header-read-timeout-secs", "1"]);
    let mut stream = connect(&server);
    stream
        .write_all(full_request(&server).as_bytes())
        .expect("send");
    let answer = read_response(&mut stream, Duration::from_secs(10)).expect("an answer");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    assert!(
        !answer.to_ascii_lowercase().contains("connection: close"),
        "kept alive by default: {answer}"
    );
    let answered = Instant::now();
    let closed = wait_for_close(&mut stream, Duration::from_secs(8))
        .expect("an idle kept-alive connection must close within 8 s");
    let idle = closed - answered;
    assert!(
        idle >= Duration::from_millis(800) && idle < Duration::from_secs(5),
        "closed after {idle:?} idle, expected about 1 s"
    );
}

#[test]
fn the_connection_cap_holds_and_the_next_connection_waits_its_turn() {
    let store = Store::new();
    let server = Server::start(
        &store,
        &["--max-connections", "2", "--header-read-timeout-secs", "30"],
    );
    // Two connections hold both slots with half a head each.
    let mut holders: Vec<TcpStream> = (0..2)
        .map(|_| {
            let mut s = connect(&server);
            s.write_all(half_head(&server).as_bytes()).expect("send");
            s
        })
        .collect();
    std::thread::sleep(Duration::from_millis(300));

    // The third connects (the kernel's backlog takes it) but is not served.
    let mut third = connect(&server);
    third
        .write_all(full_request(&server).as_bytes())
        .expect("send");
    assert!(
        read_response(&mut third, Duration::from_millis(1500)).is_none(),
        "a third connection was served while two held the cap of 2"
    );

    // One holder leaves: the third is answered.
    let leaving = holders.pop().expect("a holder");
    drop(leaving);
    let answer = read_response(&mut third, Duration::from_secs(10))
        .expect("the waiting connection is served once a slot is free");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");

    // The remaining holder is still open: the cap closed nobody to make room.
    let remaining = &mut holders[0];
    assert!(
        wait_for_close(remaining, Duration::from_millis(300)).is_none(),
        "the other holder was closed"
    );
}

#[test]
fn keep_alive_zero_answers_one_request_per_connection() {
    let store = Store::new();
    let server = Server::start(&store, &["--keep-alive-secs", "0"]);
    let mut stream = connect(&server);
    stream
        .write_all(full_request(&server).as_bytes())
        .expect("send");
    let answer = read_response(&mut stream, Duration::from_secs(10)).expect("an answer");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    assert!(
        answer.to_ascii_lowercase().contains("connection: close"),
        "{answer}"
    );
    assert!(
        wait_for_close(&mut stream, Duration::from_secs(3)).is_some(),
        "the connection stays open after its one answer"
    );
}

#[test]
fn limits_that_would_make_the_server_unusable_are_refused_before_it_starts() {
    let store = Store::new();
    for (flag, value, says) in [
        (
            "--header-read-timeout-secs",
            "0",
            "--header-read-timeout-secs",
        ),
        ("--max-connections", "0", "--max-connections"),
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_causeway"))
            .args(["serve", "--bind", "127.0.0.1:0", "--db"])
            .arg(store.db())
            .args([flag, value])
            .env("RUST_LOG", "warn")
            .output()
            .expect("run causeway serve");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{flag} {value} was accepted");
        assert!(stderr.contains(says), "{flag} {value}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn a_kept_alive_connection_closes_once_it_is_older_than_the_keep_alive_age() {
    let store = Store::new();
    let server = Server::start(
        &store,
        &["--keep-alive-secs", "1", "--header-read-timeout-secs", "30"],
    );
    let mut stream = connect(&server);
    let opened = Instant::now();
    for _ in 0..2 {
        stream
            .write_all(full_request(&server).as_bytes())
            .expect("send");
        let answer = read_response(&mut stream, Duration::from_secs(10)).expect("an answer");
        assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
        std::thread::sleep(Duration::from_millis(200));
    }
    // Reused while young; closed at its age although the idle limit is 30 s.
    let closed = wait_for_close(&mut stream, Duration::from_secs(10))
        .expect("a connection past its keep-alive age must close");
    let age = closed - opened;
    assert!(
        age >= Duration::from_millis(900) && age < Duration::from_secs(5),
        "closed at age {age:?}, expected about 1 s"
    );
}

#[test]
fn sigterm_stops_the_server_promptly_with_idle_connections_open() {
    let store = Store::new();
    let mut server = Server::start(&store, &[]);
    // An idle kept-alive connection and one that has sent nothing yet.
    let mut idle = connect(&server);
    idle.write_all(full_request(&server).as_bytes())
        .expect("send");
    let answer = read_response(&mut idle, Duration::from_secs(10)).expect("an answer");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    let _silent = connect(&server);
    std::thread::sleep(Duration::from_millis(200));

    let asked = Instant::now();
    let term = std::process::Command::new("kill")
        .args(["-TERM", &server.child.id().to_string()])
        .status()
        .expect("kill -TERM");
    assert!(term.success());
    let status = loop {
        if let Some(status) = server.child.try_wait().expect("wait") {
            break status;
        }
        assert!(
            asked.elapsed() < Duration::from_secs(15),
            "the server did not stop within 15 s of SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status:?}");
    assert!(
        wait_for_close(&mut idle, Duration::from_secs(1)).is_some(),
        "the idle connection was left open"
    );
}
