"""forcectl.run / run_toml / check from Python, and the MCAP log read back
with the official `mcap` Python reader."""

import json
import pathlib

import numpy as np
import pytest

import forcectl

ROOT = pathlib.Path(__file__).resolve().parents[3]
ICFT = ROOT / "experiments" / "baptista-predictive" / "icft.toml"
METRIC_KEYS = {
    "force_error_norm",
    "force_error_max",
    "force_sse",
    "position_error_norm",
    "position_error_max",
    "contact_lost_s",
    "steps",
    "stopped",
}


def test_run_returns_metrics_and_series(tmp_path):
    r = forcectl.run(str(ICFT), output=str(tmp_path / "run.mcap"))
    assert METRIC_KEYS <= set(r.metrics)
    assert r.metrics["steps"] == 3000
    assert r.metrics["stopped"] is None
    for key in ("t", "force", "force_ref", "position", "position_ref"):
        a = r.series[key]
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == (3000,)
    assert np.all(r.series["force"] >= 0.0)
    # the metrics are those of the series
    e = r.series["force_ref"] - r.series["force"]
    assert np.isclose(np.linalg.norm(e), r.metrics["force_error_norm"], rtol=1e-12)
    assert np.isclose(np.abs(e).max(), r.metrics["force_error_max"], rtol=1e-12)
    ep = r.series["position_ref"] - r.series["position"]
    assert np.isclose(np.linalg.norm(ep), r.metrics["position_error_norm"], rtol=1e-12)
    assert r.log == tmp_path / "run.mcap" or str(r.log) == str(tmp_path / "run.mcap")


def test_overrides_accept_python_values():
    base = forcectl.run(str(ICFT))
    r = forcectl.run(
        str(ICFT),
        overrides={"controller.pd.kd": 300, "run.duration": 1.0, "sensor.noise_std": [0.1, 0.0]},
    )
    assert r.metrics["steps"] == 1000
    assert r.metrics["force_error_norm"] != base.metrics["force_error_norm"]


def test_invalid_input_raises_value_error_with_cli_message():
    with pytest.raises(ValueError, match=r"^--set run.duration=-1: `run.duration`: must be greater than zero"):
        forcectl.run(str(ICFT), overrides={"run.duration": -1})
    with pytest.raises(ValueError, match="cannot read experiment"):
        forcectl.run("no/such.toml")
    text = ICFT.read_text().replace("control_period", "control_perod")
    with pytest.raises(ValueError, match=r"^<experiment>:\d+:1: unknown field `control_perod`"):
        forcectl.run_toml(text)
    with pytest.raises(ValueError):
        forcectl.check(str(ICFT), overrides={"controller.kind": "pid"})
    forcectl.check(str(ICFT))


def test_run_toml_matches_run():
    a = forcectl.run(str(ICFT))
    b = forcectl.run_toml(ICFT.read_text())
    assert a.metrics == b.metrics
    assert b.log is None


def test_log_reads_with_official_mcap_reader(tmp_path):
    mcap_reader = pytest.importorskip("mcap.reader")
    path = tmp_path / "icft.mcap"
    r = forcectl.run(str(ICFT), output=str(path))
    counts = {}
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count > 0
        for schema, channel, message in reader.iter_messages():
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            json.loads(message.data)
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    for topic in ("/robot/joint_state", "/robot/ee_pose", "/sensor/wrench", "/reference", "/controller/state"):
        assert counts[topic] == 3000, topic
    assert counts["/metrics"] == 1
    assert "baptista-predictive/icft" in meta["experiment"]["toml"]
    # the last message of /metrics is the metrics object
    with open(path, "rb") as f:
        last = [json.loads(m.data) for _, _, m in mcap_reader.make_reader(f).iter_messages(topics=["/metrics"])]
    assert last[0]["force_error_norm"] == r.metrics["force_error_norm"]


def test_chain_experiment_from_python():
    # the PA10 (6 joints) for 0.3 s: one torque column per joint, the
    # position error the metrics count, and the same numbers as the CLI's
    r = forcectl.run(str(ROOT / "experiments" / "llama-pa10" / "pa10_polish.toml"), overrides={"run.duration": 0.3})
    assert r.metrics["steps"] == 300
    assert {f"tau{i}" for i in range(1, 7)} <= set(r.series)
    assert "tau7" not in r.series
    assert np.isclose(
        np.linalg.norm(r.series["position_error"]), r.metrics["position_error_norm"], rtol=1e-12
    )
    assert np.all(np.isfinite(r.series["x"]))


def test_overrides_take_a_list_of_tables_like_the_cli():
    # issue 16: the CLI's --set faults=[...] worked, the Python dict did not
    r = forcectl.run(
        str(ICFT),
        overrides={
            "run.duration": 1.2,
            "faults": [{"kind": "spike", "start": 1.0, "duration": 0.001, "value": [150, 0]}],
        },
    )
    assert r.metrics["stopped"] is not None and "contact force limit" in r.metrics["stopped"]


def test_chain_series_give_every_axis_and_the_orientation_error():
    r = forcectl.run(str(ROOT / "experiments" / "llama-pa10" / "pa10_polish.toml"), overrides={"run.duration": 0.2})
    for k in ("position_x", "position_y", "position_z", "orientation_error"):
        assert k in r.series and np.all(np.isfinite(r.series[k])), k
    assert np.isclose(r.series["position_z"][0], -0.25, atol=1e-3)  # task z points down
    p = forcectl.run(str(ICFT), overrides={"run.duration": 0.1})
    assert np.all(np.isnan(p.series["orientation_error"]))
    assert np.all(p.series["position_z"] == 0.0)
