"""The pilot, model headers and Table II from Python equal what the CLI prints for the same
model, observation and seeds; bad models are refused with the reason."""
import json
import subprocess

import numpy as np
import pytest

import artiqn
from conftest import BINARY, model


def _cli(*args):
    return json.loads(subprocess.run([BINARY, *args], check=True, capture_output=True,
                                     text=True).stdout)


@pytest.mark.parametrize("name", ["iqn-s1.model", "lab-iqn-s1.model", "dqn-s1.model"])
def test_decide_equals_the_cli(name):
    obs = [0.4, -2.1, 5.3, 1.7, 3.9, 2.2, 0.8]
    for alpha in (1.0, 0.3):
        cli = _cli("decide", "--model", model(name), "--obs", ",".join(map(str, obs)), "--alpha",
                   str(alpha), "--seed", "5", "--json")
        # float32(0.4) is what the CLI parses too; the dicts agree number for number.
        mine = artiqn.Pilot(model(name), seed=5).decide(np.asarray(obs, np.float32), alpha=alpha)
        assert mine == cli


def test_art_adapts_alpha_and_reset_starts_over():
    pilot = artiqn.Pilot(model("iqn-s1.model"))
    env = artiqn.NavEnv(preset=pilot.preset, scenario="eval", n_obs=12)
    ep = pilot.rollout(env, seed=11)
    n = ep["steps"]
    assert ep["outcome"] in ("goal", "collision", "timeout")
    assert ep["obs"].shape == (n + 1, 7) and ep["positions"].shape == (n + 1, 2)
    assert ep["actions"].shape == ep["rtv"].shape == ep["alpha"].shape == (n,)
    assert ep["return"] == pytest.approx(float(ep["rewards"].astype(np.float64).sum()))
    assert np.all((ep["alpha"] > 0) & (ep["alpha"] <= 1)) and np.all(ep["rtv"] >= 0)
    # Flown again from the same seeds: the same episode, decision for decision.
    again = artiqn.Pilot(model("iqn-s1.model")).rollout(env, seed=11)
    assert np.array_equal(ep["actions"], again["actions"]) and np.array_equal(ep["alpha"], again["alpha"])
    # A fixed alpha holds.
    fixed = pilot.rollout(env, seed=11, alpha=0.25)
    assert np.all(fixed["alpha"] == np.float32(0.25))


def test_table2_returns_the_rows_of_artiqn_eval():
    cli = _cli("eval", "--iqn", model("iqn-s1.model"), "--dqn", model("dqn-s1.model"), "--n-obs",
               "2,6", "--episodes", "4", "--seed", "31", "--json", "--quiet")
    rows = artiqn.table2(iqn=model("iqn-s1.model"), dqn=model("dqn-s1.model"), n_obs=[2, 6],
                         episodes=4, seed=31)
    assert rows == cli["rows"]
    assert [r["agent"] for r in rows[::2]][:2] == ["DQN", "IQN(0.1)"]


def test_model_info_equals_the_cli():
    assert artiqn.model_info(model("lab-iqn-s1.model")) == _cli("model-info", model("lab-iqn-s1.model"))


def test_bad_models_and_arguments_are_refused_with_the_reason(tmp_path):
    corrupt = tmp_path / "corrupt.model"
    data = bytearray(open(model("iqn-s1.model"), "rb").read())
    data[len(data) // 2] ^= 0xFF
    corrupt.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="model_path: .*corrupt.model: .*(CRC|crc|checksum)"):
        artiqn.Pilot(corrupt)
    with pytest.raises(ValueError, match="model_path: .*missing.model"):
        artiqn.Pilot(tmp_path / "missing.model")
    with pytest.raises(TypeError, match="model_path"):
        artiqn.Pilot(3)
    pilot = artiqn.Pilot(model("iqn-s1.model"))
    with pytest.raises(ValueError, match="obs"):
        pilot.decide([1, 2, 3])
    with pytest.raises(ValueError, match="obs"):
        pilot.decide([0, 0, np.nan, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="alpha"):
        pilot.decide(np.zeros(7), alpha=1.5)
    with pytest.raises(ValueError, match="iqn"):
        artiqn.table2()
    with pytest.raises(ValueError, match="iqn: .* is a dqn model"):
        artiqn.table2(iqn=model("dqn-s1.model"), episodes=1)
    with pytest.raises(ValueError, match="preset"):
        artiqn.table2(iqn=model("iqn-s1.model"), episodes=1, preset="moon")
    with pytest.raises(ValueError, match="n_obs"):
        artiqn.table2(iqn=model("iqn-s1.model"), episodes=1, n_obs=[100])
    with pytest.raises(TypeError, match="env"):
        pilot.rollout("not an env")
