"""The 3D topics of a log (`/tf`: foxglove.FrameTransforms, `/scene`:
foxglove.SceneUpdate) validate against Foxglove's published JSON schemas
(crates/log/foxglove/, from npm @foxglove/schemas 2.1.0), for a planar arm
and a 6-joint chain, at the documented rate, and show what they say."""

import json
import math

import pytest

import forcectl

from test_log_schemas import EXP, published_schema

jsonschema = pytest.importorskip("jsonschema")
mcap_reader = pytest.importorskip("mcap.reader")


def read(path):
    """{topic: [(log time ns, message)]}, and {topic: schema name}."""
    msgs, names = {}, {}
    with open(path, "rb") as f:
        for schema, channel, message in mcap_reader.make_reader(f).iter_messages():
            msgs.setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))
            names[channel.topic] = schema.name
            if channel.topic in ("/tf", "/scene"):
                assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
                assert json.loads(schema.data) == published_schema(schema.name)
    return msgs, names


@pytest.mark.parametrize(
    "name, path, overrides, joints",
    [
        ("icft", EXP / "baptista-predictive" / "icft.toml", {"run.duration": 0.5}, ["joint1", "joint2"]),
        ("pa10", EXP / "llama-pa10" / "pa10_polish.toml", {"run.duration": 1.0, "run.scene_rate": 10}, None),
    ],
)
def test_3d_topics_validate_against_foxglove_schemas(tmp_path, name, path, overrides, joints):
    log = tmp_path / f"{name}.mcap"
    r = forcectl.run(str(path), overrides=overrides, output=str(log))
    msgs, names = read(log)
    assert names["/tf"] == "foxglove.FrameTransforms"
    assert names["/scene"] == "foxglove.SceneUpdate"
    for topic in ("/tf", "/scene"):
        v = jsonschema.Draft202012Validator(published_schema(names[topic]))
        for _, m in msgs[topic]:
            errors = list(v.iter_errors(m))
            assert not errors, f"{topic}: {errors[0].message}"
    # the rate: every round(1 / (rate · period)) control periods, from the first
    steps = r.metrics["steps"]
    period = overrides["run.duration"] / steps
    rate = overrides.get("run.scene_rate", 50)
    every = round(1 / (rate * period))
    assert len(msgs["/tf"]) == len(msgs["/scene"]) == math.ceil(steps / every)
    # a frame per joint (named after it) and the tool's, children of base
    joint_names = msgs["/robot/joint_state"][0][1]["name"]
    if joints:
        assert joint_names == joints
    _, tf = msgs["/tf"][-1]
    assert [t["child_frame_id"] for t in tf["transforms"]] == joint_names + ["tool"]
    assert {t["parent_frame_id"] for t in tf["transforms"]} == {"base"}
    # the tool frame is the logged tool point; the arm ends there
    t_ns, scene = msgs["/scene"][-1]
    pose = dict(msgs["/robot/ee_pose"])[t_ns]["position"]
    tool = tf["transforms"][-1]["translation"]
    assert [tool["x"], tool["y"], tool["z"]][: len(pose)] == pytest.approx(pose, abs=1e-12)
    entities = {e["id"]: e for e in scene["entities"]}
    assert set(entities) == {"arm", "surface", "contact_force"}
    arm = entities["arm"]["lines"][0]["points"]
    assert len(arm) == len(joint_names) + 2 and arm[-1] == tool
    assert len(entities["surface"]["cubes"]) == 1
    # the arrow: 1 cm per newton of the true normal force, from the tool point
    f_n = dict(msgs["/sim/contact"])[t_ns]["normal_force"]
    (arrow,) = entities["contact_force"]["arrows"]
    assert f_n > 1.0
    assert arrow["shaft_length"] + arrow["head_length"] == pytest.approx(0.01 * f_n)
    assert arrow["pose"]["position"] == tool


def test_scene_rate_0_writes_no_3d_topics(tmp_path):
    log = tmp_path / "off.mcap"
    forcectl.run(
        str(EXP / "baptista-predictive" / "icft.toml"),
        overrides={"run.duration": 0.05, "run.scene_rate": 0},
        output=str(log),
    )
    msgs, _ = read(log)
    assert "/tf" not in msgs and "/scene" not in msgs


def test_the_shipped_layout_plots_fields_the_log_has(tmp_path):
    """docs/foxglove/forcectl.json: a 3D panel following `base` and shown
    `/scene`, and plots whose every path is a field of an ICFT log."""
    layout = json.loads((EXP.parent / "docs" / "foxglove" / "forcectl.json").read_text())
    panels = layout["configById"]
    (three_d,) = [v for k, v in panels.items() if k.startswith("3D!")]
    assert three_d["followTf"] == "base" and three_d["topics"]["/scene"]["visible"]
    log = tmp_path / "icft.mcap"
    forcectl.run(str(EXP / "baptista-predictive" / "icft.toml"), overrides={"run.duration": 0.05}, output=str(log))
    msgs, _ = read(log)
    paths = [p["value"] for k, v in panels.items() if k.startswith("Plot!") for p in v["paths"]]
    assert len(paths) == 8
    for p in paths:
        topic, field = p.split(".", 1)
        name, _, index = field.partition("[")
        value = msgs[topic][-1][1][name]
        if index:
            value = value[int(index.rstrip("]"))]
        assert isinstance(value, float), p
