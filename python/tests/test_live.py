"""The live view (`quadsim run --live`, `quadsim watch`) seen by a real WebSocket client, the
`websockets` package from PyPI, speaking the Foxglove WebSocket protocol: the state arrives at
the log's rate, paced to the wall clock, with the values of the run's CSV, and the run's
results are those of a run without the live view. Messages are decoded from the schemas the
server advertises, with `mcap-protobuf-support`'s decoder (Google's protobuf)."""

import base64
import csv
import json
import struct
import subprocess
import threading
import time

import numpy as np
import pytest

# From the `test` extra (python/pyproject.toml): a missing client fails the suite, not skips.
from websockets.sync.client import connect
import mcap.reader as mcap_reader
import mcap.records as mcap_records
import mcap_protobuf.decoder as mcap_protobuf

SUBPROTOCOL = "foxglove.websocket.v1"


def _csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def _start(args):
    """Starts `quadsim …` and returns (process, ws URL, stderr lines so far)."""
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = []
    deadline = time.monotonic() + 60
    url = None
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if line.startswith("live: ws://"):
            url = line.split()[1]
            break
    if url is None:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail("no live URL on stderr: " + "".join(lines) + err)
    # Keep reading stderr so the process never blocks on a full pipe.
    threading.Thread(target=lambda: lines.extend(proc.stderr), daemon=True).start()
    return proc, url, lines


def _decoder(channel):
    schema = mcap_records.Schema(
        id=1,
        name=channel["schemaName"],
        encoding=channel["schemaEncoding"],
        data=base64.b64decode(channel["schema"]),
    )
    return mcap_protobuf.DecoderFactory().decoder_for("protobuf", schema)


def _session(url, wanted):
    """Connects, subscribes to the channels whose topic is in `wanted` once advertised, and
    collects every message until the server closes: ({topic: [(wall s, t ns, payload)]},
    {topic: channel}, serverInfo)."""
    got, channels, info = {}, {}, None
    subscribed = {}
    with connect(url, subprotocols=[SUBPROTOCOL], max_size=None, open_timeout=30) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        try:
            for frame in ws:
                now = time.monotonic()
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg["op"] == "serverInfo":
                        info = msg
                    elif msg["op"] == "advertise":
                        subs = []
                        for ch in msg["channels"]:
                            channels[ch["topic"]] = ch
                            if ch["topic"] in wanted and ch["topic"] not in subscribed:
                                sid = len(subscribed)
                                subscribed[ch["topic"]] = sid
                                subs.append({"id": sid, "channelId": ch["id"]})
                        if subs:
                            ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    continue
                if frame[0] == 1:
                    sid, t_ns = struct.unpack_from("<IQ", frame, 1)
                    topic = next(t for t, s in subscribed.items() if s == sid)
                    got.setdefault(topic, []).append((now, t_ns, bytes(frame[13:])))
        except Exception as e:  # the server closing is the end of the run
            if "ConnectionClosed" not in type(e).__name__:
                raise
    return got, channels, info


def test_a_live_run_serves_the_state_at_the_log_rate_in_real_time(quadsim_bin, tmp_path):
    duration = 4.0
    live_dir, plain_dir = tmp_path / "live", tmp_path / "plain"
    common = ["run", "hover", "--no-plots", "--set", f"duration={duration}"]
    proc, url, lines = _start(
        [str(quadsim_bin), *common, "--out", str(live_dir), "--live", "--live-addr", "127.0.0.1:0",
         "--pace", "1", "--live-wait", "60"]
    )
    assert url.startswith("ws://127.0.0.1:"), "the default is loopback only"
    got, channels, info = _session(url, {"/vehicle/state", "/vehicle/tf", "/scene"})
    assert proc.wait(timeout=120) == 0, "".join(lines)
    assert "time" in info["capabilities"]
    assert {"/vehicle/state", "/vehicle/sensors", "/vehicle/control", "/vehicle/faults", "/vehicle/tf",
            "/scene"} <= set(channels)

    header, rows = _csv(live_dir / "log.csv")
    state = got["/vehicle/state"]
    # Every row of the log, once, in order: the client read everything in time.
    t_ns = np.array([m[1] for m in state])
    np.testing.assert_array_equal(t_ns, np.round(rows[:, header.index("t")] * 1e9).astype(np.int64))

    # Paced at real time: simulated time against the wall clock has slope 1 (5 %) over the
    # run after its first half second, and the rate is the log's (400 Hz) over the last 2 s.
    wall = np.array([m[0] for m in state])
    sim = t_ns * 1e-9
    late = sim > 0.5
    slope = np.polyfit(wall[late], sim[late], 1)[0]
    assert slope == pytest.approx(1.0, abs=0.05)
    last = wall > wall[-1] - 2.0
    rate = (late & last).sum() / (wall[late & last][-1] - wall[late & last][0])
    assert rate == pytest.approx(400.0, rel=0.05)

    # The values are the CSV's (f32 by default).
    decode = _decoder(channels["/vehicle/state"])
    for k in range(0, len(state), 97):
        m = decode(state[k][2])
        for field, _ in m.ListFields():
            col = header.index(field.name)
            assert getattr(m, field.name) == pytest.approx(rows[k, col], rel=2e-7, abs=1e-30), field.name
    assert got["/scene"], "the scene reaches a subscriber"
    assert got["/vehicle/tf"], "transforms reach a subscriber"

    # The results are those of the same run without the live view.
    subprocess.run([str(quadsim_bin), *common, "--out", str(plain_dir)], check=True, capture_output=True)
    assert (live_dir / "log.csv").read_bytes() == (plain_dir / "log.csv").read_bytes()


def test_watch_serves_every_message_of_a_finished_run(quadsim_bin, tmp_path):
    run = tmp_path / "run"
    subprocess.run(
        [str(quadsim_bin), "run", "hover", "--no-plots", "--out", str(run), "--set", "duration=2",
         "--set", 'log.format=["csv", "mcap"]'],
        check=True,
        capture_output=True,
    )
    counts = {}
    with open(run / "log.mcap", "rb") as f:
        for _, channel, _ in mcap_reader.make_reader(f).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    proc, url, lines = _start(
        [str(quadsim_bin), "watch", str(run), "--live-addr", "127.0.0.1:0", "--pace", "max", "--live-wait", "60"]
    )
    got, channels, _ = _session(url, set(counts))
    assert proc.wait(timeout=120) == 0, "".join(lines)
    assert set(channels) == set(counts)
    assert {t: len(m) for t, m in got.items()} == counts


def test_watch_names_a_folder_without_an_mcap_log(quadsim_bin, tmp_path):
    run = tmp_path / "run"
    subprocess.run([str(quadsim_bin), "run", "hover", "--no-plots", "--out", str(run), "--set", "duration=1"],
                   check=True, capture_output=True)
    r = subprocess.run([str(quadsim_bin), "watch", str(run), "--live-addr", "127.0.0.1:0"],
                       capture_output=True, text=True)
    assert r.returncode != 0
    assert "log.mcap" in r.stderr and "mcap" in r.stderr
