//! What the live view costs an unpaced run: the whole process `quadsim run SCENARIO
//! --no-plots` without it, with `--live --pace max` and nobody connected, and with one client
//! subscribed to every channel that reads everything (a Foxglove WebSocket client written
//! here with tungstenite; the run waits for its subscription with `--live-wait`, and that wait
//! is left out of the wall time: from the URL on stderr to
//! [`quadsim::live::hub::SUBSCRIPTIONS_SETTLE`] after the last subscription). Run with `cargo bench --bench live` (both cores, as a user
//! runs it; say the load with the figure). Each variant runs `QUADSIM_BENCH_RUNS` times
//! (default 7), interleaved; medians of wall and CPU time (user + system of the child) are
//! printed as a Markdown table with the ratio to the run without the live view.

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use tungstenite::Message;
use tungstenite::client::IntoClientRequest;

#[path = "support/mod.rs"]
mod support;
use support::{children_cpu_s, median};

/// Subscribes to every channel advertised at `addr` and reads until the server closes;
/// returns the messages of the subscriptions received and when the last subscription went.
fn read_everything(addr: &str) -> (u64, Instant) {
    let stream = TcpStream::connect(addr).expect("connects");
    let mut req = format!("ws://{addr}/").into_client_request().unwrap();
    req.headers_mut()
        .insert("sec-websocket-protocol", "foxglove.websocket.v1".parse().unwrap());
    let (mut ws, _) = tungstenite::client(req, stream).expect("handshake");
    let mut next_id = 0u32;
    let mut received = 0;
    let mut subscribed = Instant::now();
    while let Ok(m) = ws.read() {
        match m {
            Message::Text(t) => {
                let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
                if v["op"] == "advertise" {
                    let subs: Vec<_> = v["channels"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|c| {
                            next_id += 1;
                            serde_json::json!({"id": next_id, "channelId": c["id"]})
                        })
                        .collect();
                    let msg = serde_json::json!({"op": "subscribe", "subscriptions": subs});
                    ws.send(Message::text(msg.to_string())).unwrap();
                    subscribed = Instant::now();
                }
            }
            Message::Binary(b) if b.first() == Some(&1) => received += 1,
            _ => {}
        }
    }
    (received, subscribed)
}

fn main() {
    let bin = env!("CARGO_BIN_EXE_quadsim");
    let runs = support::runs();
    let out = support::scratch("live");
    let live = ["--live", "--pace", "max", "--live-addr", "127.0.0.1:0"];
    let variants: [(&str, &[&str], bool); 3] = [
        ("no live view", &[], false),
        ("--live --pace max, no client", &live, false),
        ("--live --pace max, one client reading every channel", &live, true),
    ];
    println!("load average at start: {}", support::load_average());
    println!("| scenario | variant | wall (median of {runs}) | CPU | wall / without | messages received |");
    println!("|---|---|---|---|---|---|");
    for scenario in ["paper_actuator_sensor_fault", "obstacle_gusts"] {
        let mut wall = vec![Vec::new(); variants.len()];
        let mut cpu = vec![Vec::new(); variants.len()];
        let mut received = vec![0; variants.len()];
        for _ in 0..runs {
            for (k, (_, args, client)) in variants.iter().enumerate() {
                let _ = std::fs::remove_dir_all(&out);
                let mut cmd = Command::new(bin);
                cmd.args(["run", scenario, "--no-plots", "--quiet", "--out"])
                    .arg(&out)
                    .args(*args);
                if *client {
                    cmd.args(["--live-wait", "60"]);
                }
                let c0 = children_cpu_s();
                let t0 = Instant::now();
                let mut child = cmd.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().expect("runs");
                let mut err = BufReader::new(child.stderr.take().unwrap());
                let mut line = String::new();
                let mut addr = None;
                while err.read_line(&mut line).unwrap_or(0) > 0 {
                    if let Some(u) = line.strip_prefix("live: ws://") {
                        addr = u.split_whitespace().next().map(str::to_owned);
                        break;
                    }
                    line.clear();
                }
                let t_url = Instant::now();
                let reader = std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));
                // The run starts when the wait for a viewer ends: the settling time after the
                // last subscription.
                let mut start = t0;
                if *client {
                    let (n, subscribed) = read_everything(addr.as_deref().expect("a live address"));
                    received[k] = n;
                    start = subscribed + quadsim::live::hub::SUBSCRIPTIONS_SETTLE;
                }
                let status = child.wait().expect("quadsim ends");
                let t_end = Instant::now();
                // Without a client: the whole process. With one, the wait for the viewer is left
                // out: from the URL on stderr to 0.3 s after its last subscription (the run's
                // preparation in that span, a few ms, goes with it).
                wall[k].push(if *client {
                    (t_url - t0 + (t_end - start)).as_secs_f64()
                } else {
                    (t_end - t0).as_secs_f64()
                });
                cpu[k].push(children_cpu_s() - c0);
                let _ = reader.join();
                assert!(status.success(), "{scenario} {args:?}: {status}");
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        let base = median(&mut wall[0].clone());
        for (k, (name, _, client)) in variants.iter().enumerate() {
            let w = median(&mut wall[k]);
            let c = median(&mut cpu[k]);
            let got = if *client { received[k].to_string() } else { "-".into() };
            println!(
                "| {scenario} | {name} | {w:.3} s | {c:.3} s | {:.3} | {got} |",
                w / base
            );
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}
