"""`log.mcap` read by independent readers: the `mcap` package from PyPI and its protobuf
decoder (`mcap-protobuf-support`, which builds the message classes from the file's own
descriptors with Google's protobuf). Every channel's count and sampled values are checked
against the CSV of the same run, the units against `log.columns.json`."""

import csv
import json
import subprocess

import numpy as np
import pytest

# From the `test` extra (python/pyproject.toml): a missing reader fails the suite, not skips.
import mcap.reader as mcap_reader
import mcap_protobuf.decoder as mcap_protobuf


def _fly(quadsim_bin, out, scenario, *sets):
    args = [str(quadsim_bin), "run", scenario, "--no-plots", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=True, capture_output=True)


def _csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    # Shortest round-trip decimals: float() gives back the exact doubles.
    return header, np.array([[float(v) for v in r] for r in body])


def _decoded(path, topics=None):
    """(channel topic, metadata, schema name, log time ns, decoded message) in file order."""
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f, decoder_factories=[mcap_protobuf.DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(topics=topics, log_time_order=False):
            yield channel.topic, channel.metadata, schema.name, message.log_time, decoded


@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_every_channel_has_a_message_per_csv_row_with_the_csvs_values(quadsim_bin, tmp_path, precision):
    out = tmp_path / "run"
    _fly(quadsim_bin, out, "obstacle_gusts", "duration=4", 'log.format=["csv","mcap"]',
         f'log.mcap.precision="{precision}"')
    header, rows = _csv(out / "log.csv")
    units = {c["name"]: c["unit"] for c in json.loads((out / "log.columns.json").read_text())["columns"]}
    col = {name: i for i, name in enumerate(header)}
    seen = {}
    for topic, meta, schema, log_time, msg in _decoded(out / "log.mcap"):
        if not schema.startswith("quadsim."):
            continue
        fields = [c["name"] for c in json.loads(meta["columns"])]
        k = seen.setdefault(topic, 0)
        seen[topic] = k + 1
        assert fields[0] == "t"
        assert log_time == round(rows[k, col["t"]] * 1e9)
        for name in fields:
            assert meta[f"unit.{name}"] == units[name], (topic, name)
            want = rows[k, col[name]]
            if precision == "f32" and name != "t":
                want = float(np.float32(want))
            got = getattr(msg, name)
            assert got == want or (np.isnan(got) and np.isnan(want)), (topic, k, name, got, want)
    assert set(seen) == {f"/vehicle/{k}" for k in ("state", "sensors", "control", "faults", "obstacles")}
    assert all(n == len(rows) for n in seen.values()), seen
    # Every CSV column is a field of exactly one topic.
    fields_all = []
    for topic, meta, schema, _, _ in _decoded(out / "log.mcap"):
        if schema.startswith("quadsim.") and topic not in [t for t, _ in fields_all]:
            fields_all.append((topic, [c["name"] for c in json.loads(meta["columns"])][1:]))
    flat = [f for _, fs in fields_all for f in fs]
    assert sorted(flat) == sorted(h for h in header if h != "t")


def test_the_pose_transforms_and_the_scene_are_foxglove_messages_matching_the_log(quadsim_bin, tmp_path):
    out = tmp_path / "run"
    _fly(quadsim_bin, out, "obstacle_gusts", "duration=3", 'log.format="mcap"', 'log.mcap.precision="f64"')
    assert not (out / "log.csv").exists()
    scene = json.loads((out / "scene.json").read_text())
    states, transforms, entities = {}, [], []
    for topic, _, schema, log_time, msg in _decoded(out / "log.mcap"):
        if topic == "/vehicle/state":
            states[log_time] = msg
        elif topic == "/vehicle/tf":
            assert schema == "foxglove.FrameTransforms"
            transforms.append((log_time, msg))
        elif topic == "/scene":
            assert schema == "foxglove.SceneUpdate"
            entities += [e.id for e in msg.entities]
    # 100 Hz over 3 s of a 400 Hz log: one every 4th row from t = 0.
    assert len(transforms) == 300
    for log_time, msg in transforms[::37]:
        s = states[log_time]
        vehicle = [t for t in msg.transforms if t.child_frame_id == "vehicle"][0]
        assert vehicle.parent_frame_id == "world"
        assert (vehicle.translation.x, vehicle.translation.y, vehicle.translation.z) == (s.x, s.y, s.z)
        assert (vehicle.rotation.w, vehicle.rotation.x) == (s.qw, s.qx)
        assert vehicle.timestamp.seconds * 10**9 + vehicle.timestamp.nanos == log_time
    dynamic = [o for o in scene["obstacles"] if o.get("dynamic")]
    assert dynamic, "obstacle_gusts has dynamic obstacles"
    assert len(transforms[0][1].transforms) == 1 + len(dynamic)
    assert entities[0] == "ground"
    assert len([e for e in entities if e.startswith("obstacle/")]) == len(scene["obstacles"])
    assert "vehicle/vehicle" in entities and "reference/vehicle" in entities
