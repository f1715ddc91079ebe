//! The live view against hostile clients: hundreds of connections, half-open ones, garbage
//! instead of a handshake, bad JSON, a 50 MB frame, and a subscriber that never reads. The
//! run must finish as it does without the live view, byte for byte, and the server must have
//! refused and closed the offenders. (A well-behaved client's view is tested from Python, in
//! python/tests/test_live.py.)

use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

use crate::common::temp_dir;

/// Starts `quadsim` with `args`; returns it, the live view's address and its stderr so far.
fn start(args: &[&str]) -> (Child, SocketAddr, Arc<Mutex<String>>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("quadsim starts");
    let stderr = child.stderr.take().unwrap();
    let text = Arc::new(Mutex::new(String::new()));
    let (tx, rx) = mpsc::channel();
    {
        let text = text.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(url) = line.strip_prefix("live: ws://") {
                    let addr = url.split_whitespace().next().unwrap_or("").to_string();
                    let _ = tx.send(addr);
                }
                let mut t = text.lock().unwrap();
                t.push_str(&line);
                t.push('\n');
            }
        });
    }
    let addr = rx
        .recv_timeout(Duration::from_secs(60))
        .unwrap_or_else(|_| panic!("no live address on stderr: {}", text.lock().unwrap()));
    (child, addr.parse().expect("an address"), text)
}

/// A Foxglove WebSocket client's handshake on `addr`.
fn connect(addr: SocketAddr) -> Option<WebSocket<TcpStream>> {
    let stream = TcpStream::connect(addr).ok()?;
    stream.set_read_timeout(Some(Duration::from_secs(10))).ok()?;
    let mut req = format!("ws://{addr}/").into_client_request().ok()?;
    req.headers_mut()
        .insert("sec-websocket-protocol", "foxglove.websocket.v1".parse().unwrap());
    tungstenite::client(req, stream).ok().map(|(ws, _)| ws)
}

/// Connects (retrying while the server's slots are taken by half-open connections), waits
/// for the vehicle's channels and subscribes to every channel; then never reads again.
fn subscribe_and_stall(addr: SocketAddr) -> WebSocket<TcpStream> {
    let until = Instant::now() + Duration::from_secs(60);
    loop {
        assert!(Instant::now() < until, "no connection accepted within 60 s");
        let Some(mut ws) = connect(addr) else {
            std::thread::sleep(Duration::from_millis(100));
            continue;
        };
        let mut ids = Vec::new();
        let mut ok = false;
        while let Ok(m) = ws.read() {
            let Message::Text(t) = m else { continue };
            let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
            if v["op"] == "advertise" {
                for c in v["channels"].as_array().unwrap() {
                    ids.push(c["id"].as_u64().unwrap());
                    ok |= c["topic"] == "/vehicle/state";
                }
            }
            if ok {
                break;
            }
        }
        if !ok {
            // Accepted, then closed (a slot freed too late): try again.
            continue;
        }
        let subs: Vec<_> = ids
            .iter()
            .enumerate()
            .map(|(i, c)| serde_json::json!({"id": i, "channelId": c}))
            .collect();
        let msg = serde_json::json!({"op": "subscribe", "subscriptions": subs});
        ws.send(Message::text(msg.to_string())).unwrap();
        return ws;
    }
}

/// Garbage of every kind, over and over until `stop`.
fn hammer(addr: SocketAddr, stop: &AtomicBool) {
    let mut round = 0u32;
    while !stop.load(Ordering::Relaxed) {
        round += 1;
        if let Ok(mut s) = TcpStream::connect(addr) {
            let _ = match round % 3 {
                0 => s.write_all(b"\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03 not http at all"),
                1 => s.write_all(b"GET / HTTP/1.1\r\nHost: x\r\n\r\n"),
                _ => s.write_all(&[0xffu8; 70_000]),
            };
        }
        if let Some(mut ws) = connect(addr) {
            let _ = ws.send(Message::text("{not json"));
            let _ = ws.send(Message::text(
                r#"{"op":"subscribe","subscriptions":[{"id":1,"channelId":99999}]}"#,
            ));
            let _ = ws.send(Message::text(r#"{"op":"setParameters","parameters":[]}"#));
            if round.is_multiple_of(4) {
                // 50 MB in one frame: the server closes after its header.
                let _ = ws.send(Message::binary(vec![0u8; 50 << 20]));
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn hostile_clients_neither_stall_nor_change_a_live_run() {
    let dir = temp_dir("live-hostile");
    let (live_dir, plain_dir) = (dir.join("live"), dir.join("plain"));
    let common = ["run", "hover", "--no-plots", "--set", "duration=60"];
    let live_out = live_dir.to_str().unwrap();
    let mut args: Vec<&str> = common.to_vec();
    args.extend([
        "--out",
        live_out,
        "--live",
        "--live-addr",
        "127.0.0.1:0",
        "--pace",
        "max",
        "--live-wait",
        "120",
        "--live-max-clients",
        "8",
    ]);
    let (mut child, addr, stderr) = start(&args);

    // 300 connections that never finish a handshake: 8 hold the slots for the handshake's
    // 5 s, the rest are closed at once.
    let half_open: Vec<TcpStream> = (0..300).filter_map(|_| TcpStream::connect(addr).ok()).collect();
    assert!(half_open.len() >= 100, "the server accepts connections");
    let stop = Arc::new(AtomicBool::new(false));
    let hammering = {
        let stop = stop.clone();
        std::thread::spawn(move || hammer(addr, &stop))
    };
    // The run waits for a first subscription (`--live-wait`), then flies at full speed to a
    // subscriber that reads nothing more.
    let stalled = subscribe_and_stall(addr);
    let status = child.wait().expect("quadsim ends");
    stop.store(true, Ordering::Relaxed);
    hammering.join().unwrap();
    drop((stalled, half_open));
    let log = stderr.lock().unwrap().clone();
    assert!(status.success(), "{log}");

    // The server's own account: offenders refused and closed.
    let line = log
        .lines()
        .find(|l| l.starts_with("live: ") && l.contains("connections"))
        .unwrap_or_else(|| panic!("no connection counts in: {log}"));
    let count = |what: &str| -> u64 {
        let before = line.split(what).next().unwrap();
        before.split_whitespace().last().unwrap().parse().unwrap()
    };
    println!("{line}");
    assert!(count(" refused") > 0, "{line}");
    assert!(count(" closed") > 0, "{line}");

    // The results are those of the same run without a live view.
    let plain = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(common)
        .args(["--out", plain_dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(plain.status.success());
    let a = std::fs::read(live_dir.join("log.csv")).unwrap();
    let b = std::fs::read(plain_dir.join("log.csv")).unwrap();
    assert!(a == b, "log.csv differs with hostile live clients");
}

#[test]
fn live_options_are_checked_before_anything_runs() {
    let dir = temp_dir("live-options");
    for (args, needle) in [
        (vec!["--pace", "0"], "--pace"),
        (vec!["--pace", "fast"], "--pace"),
        (vec!["--live-addr", "nowhere"], "--live-addr"),
        (vec!["--live-max-clients", "0"], "--live-max-clients"),
        (vec!["--live-wait=-1"], "--live-wait"),
    ] {
        let out = dir.join("run");
        let r = Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .args(["run", "hover", "--no-plots", "--live", "--out", out.to_str().unwrap()])
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}: a refused run touches no folder");
    }
}
