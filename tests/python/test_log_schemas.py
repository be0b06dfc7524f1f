"""Every message of every topic of a forcectl log validates against its
channel's JSON schema, checked with an independent validator (jsonschema,
draft 2020-12), on runs that between them write every topic: each
controller kind, a planar arm and a 6-joint chain, a run the supervisor
stops on non-finite samples, and a replay of a log (no ground truth)."""

import json
import pathlib

import pytest

import forcectl

jsonschema = pytest.importorskip("jsonschema")
mcap_reader = pytest.importorskip("mcap.reader")

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXP = ROOT / "experiments"
FOXGLOVE = ROOT / "crates" / "log" / "foxglove"


def published_schema(name):
    """Foxglove's JSON schema of `foxglove.X`, as npm @foxglove/schemas 2.1.0 ships it."""
    return json.loads((FOXGLOVE / (name.removeprefix("foxglove.") + ".json")).read_text())

RUNS = {
    "icft": (EXP / "baptista-predictive" / "icft.toml", {"run.duration": 0.5}),
    "mpa": (EXP / "baptista-predictive" / "mpa.toml", {"run.duration": 0.5}),
    "force_p": (EXP / "robust-adaptive-impedance" / "force_p_wall.toml", {"run.duration": 1.0}),
    "pa10": (EXP / "llama-pa10" / "pa10_polish.toml", {"run.duration": 0.7}),
    # NaN force samples: the supervisor stops the run, /safety and /task get
    # their messages, and measured values are non-finite (logged as null)
    "nan_fault": (
        EXP / "baptista-predictive" / "icft.toml",
        {"run.duration": 1.0, "faults": [{"kind": "nan", "start": 0.3, "duration": 0.01}]},
    ),
}


def validate_log(path):
    """Validates every message; returns {topic: message count}."""
    counts = {}
    validators = {}
    with open(path, "rb") as f:
        for schema, channel, message in mcap_reader.make_reader(f).iter_messages():
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            if channel.topic not in validators:
                s = json.loads(schema.data)
                jsonschema.Draft202012Validator.check_schema(s)
                if schema.name.startswith("foxglove."):
                    # the 3D topics carry Foxglove's published schemas (test_foxglove.py)
                    assert s == published_schema(schema.name)
                else:
                    assert s["$schema"] == "https://json-schema.org/draft/2020-12/schema"
                validators[channel.topic] = jsonschema.Draft202012Validator(s)
            msg = json.loads(message.data)
            errors = list(validators[channel.topic].iter_errors(msg))
            assert not errors, f"{channel.topic}: {errors[0].message} in {msg}"
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


def with_faults(text, faults):
    """The experiment text with `[[faults]]` tables appended."""
    tables = [
        "[[faults]]\n" + "\n".join(f"{k} = {json.dumps(v)}" for k, v in f.items()) for f in faults
    ]
    return text.rstrip() + "\n\n" + "\n\n".join(tables) + "\n"


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("schemas")
    out = {}
    for name, (path, ov) in RUNS.items():
        log = d / f"{name}.mcap"
        scalars = {k: v for k, v in ov.items() if k != "faults"}
        if "faults" in ov:
            text = with_faults(path.read_text(), ov["faults"])
            r = forcectl.run_toml(text, overrides=scalars, output=str(log))
        else:
            r = forcectl.run(str(path), overrides=scalars, output=str(log))
        out[name] = (log, r)
    # a replay of the ICFT log through the same controller: no ground truth
    replay = d / "replay.mcap"
    r = forcectl.run(
        str(RUNS["icft"][0]),
        overrides={"run.duration": 0.5, "replay.log": str(out["icft"][0])},
        output=str(replay),
    )
    out["replay"] = (replay, r)
    return out


@pytest.mark.parametrize("name", list(RUNS) + ["replay"])
def test_every_message_validates(logs, name):
    path, r = logs[name]
    counts = validate_log(path)
    steps = r.metrics["steps"]
    for topic in ("/robot/joint_state", "/robot/ee_pose", "/sensor/wrench", "/reference"):
        assert counts[topic] == steps, topic
    assert counts["/metrics"] == 1
    assert counts["/task"] >= 1
    if name == "replay":
        assert "/sim/contact" not in counts
        assert r.metrics["force_source"] == "measured"
    else:
        assert counts["/sim/contact"] == steps
        assert r.metrics["force_source"] == "true"


def test_the_stopped_run_logs_its_fault_and_nulls(logs):
    path, r = logs["nan_fault"]
    assert r.metrics["stopped"].startswith("non-finite measurement at t = 0.300 s")
    with open(path, "rb") as f:
        msgs = {}
        for _, channel, message in mcap_reader.make_reader(f).iter_messages():
            msgs.setdefault(channel.topic, []).append(json.loads(message.data))
    (safety,) = msgs["/safety"]
    assert safety["reaction"] == "retract" and safety["fault"] == "non-finite measurement"
    assert any(m["phase"] == "reaction" for m in msgs["/task"])
    # the NaN samples are in the log as null, which the schema allows
    assert any(m["normal"] is None for m in msgs["/sensor/wrench"])


def test_schemas_describe_the_controllers_internals(logs):
    seen = {}
    for name in ("icft", "mpa", "force_p"):
        with open(logs[name][0], "rb") as f:
            for schema, channel, _ in mcap_reader.make_reader(f).iter_messages(topics=["/controller/state"]):
                seen[name] = json.loads(schema.data)
                break
    assert "x_v" in seen["icft"]["properties"]
    assert {"gamma", "e_m", "nodes", "status"} <= set(seen["mpa"]["properties"])
    assert seen["mpa"]["properties"]["status"]["enum"] == [
        "optimal",
        "budget_exhausted",
        "infeasible",
        "invalid_input",
    ]
    assert {"force_error", "xd_c", "q_c"} <= set(seen["force_p"]["properties"])
    for s in seen.values():
        assert all("description" in p for p in s["properties"].values())
