"""SB3 model files are data: nothing is unpickled, the model behaves as SB3's own load, broken files are clear."""

import base64
import json
import pickle
import shutil
import zipfile

import numpy as np
import pytest

from deniednav.agents.builders import algorithm_class
from deniednav.agents.vec_env import DeniedNavSB3VecEnv
from deniednav.cli import main
from deniednav.training.backends.sb3_models import load_model
from deniednav.training.config import TrainConfig
from deniednav.training.evaluate import load_run_policy
from deniednav.training.run_dir import RunDir
from deniednav.training.train import train
from deniednav.trust import TRUST_FLAG, UntrustedFileError

from ..support.tiny import tiny_config

EVALUATE = ["--zones", "0", "--episodes", "2", "--repeats", "1", "--num-envs", "2", "--no-progress", "--force"]


class Payload:
    """Unpickling this writes ``marker``: what a crafted model file could do instead."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return exec, (f"open({self.marker!r}, 'w').write('code ran')",)


def serialized(obj):
    return {":type:": "<class 'object'>", ":serialized:": base64.b64encode(pickle.dumps(obj)).decode()}


def rewrite_data(path, change):
    """Rewrite the ``data`` JSON of a model zip with ``change(data)``, keeping every other entry."""
    with zipfile.ZipFile(path) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(entries["data"])
    change(data)
    entries["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    return {
        algo: RunDir(train(tiny_config(algo, steps=256, out=root / algo), progress=False)) for algo in ("ppo", "td3")
    }


def copy_run(run, tmp_path):
    return RunDir(shutil.copytree(run.path, tmp_path / run.path.name))


@pytest.mark.parametrize(
    ("algo", "modality"), [("td3", "lidar"), ("ppo", "lidar"), ("recurrent_ppo", "lidar"), ("ppo", "camera")]
)
def test_safe_load_acts_as_sb3_load(tmp_path, algo, modality):
    config = tiny_config(algo, modality, steps=256, out=tmp_path / "run")
    run = RunDir(train(config, progress=False))
    plain = algorithm_class(algo).load(run.final_model, device="cpu")
    safe = load_model(config, run.final_model, device="cpu")
    for key, value in plain.policy.state_dict().items():
        assert (safe.policy.state_dict()[key] == value).all(), key
    assert (safe.num_timesteps, safe.learning_rate, safe.gamma) == (
        plain.num_timesteps,
        plain.learning_rate,
        plain.gamma,
    )
    env = DeniedNavSB3VecEnv(config.env, num_envs=3)
    obs = env.reset()
    states = {"plain": None, "safe": None}
    starts = np.ones(3, bool)
    for _ in range(5):
        a_plain, states["plain"] = plain.predict(obs, states["plain"], starts, deterministic=True)
        a_safe, states["safe"] = safe.predict(obs, states["safe"], starts, deterministic=True)
        np.testing.assert_array_equal(a_plain, a_safe)
        obs, _, done, _ = env.step(a_safe)
        starts = done
    env.close()


def test_a_rebuildable_pickle_is_replaced_not_run(runs, tmp_path):
    run = copy_run(runs["ppo"], tmp_path)
    marker = tmp_path / "marker"
    rewrite_data(
        run.final_model,
        lambda data: data.update(lr_schedule=serialized(Payload(marker)), policy_class=serialized(Payload(marker))),
    )
    assert main(["evaluate", str(run.path), "--out", str(tmp_path / "results"), *EVALUATE]) == 0
    assert not marker.exists()
    assert (tmp_path / "results" / "summary.csv").is_file()
    policy, _, _ = load_run_policy(run.path, device="cpu")
    assert not marker.exists()
    assert policy.lr_schedule(1.0) == pytest.approx(TrainConfig.load(run.config).params.learning_rate)


def test_a_pickle_that_cannot_be_rebuilt_is_refused(runs, tmp_path, capsys):
    run = copy_run(runs["td3"], tmp_path)
    marker = tmp_path / "marker"
    rewrite_data(run.final_model, lambda data: data.update(evil=serialized(Payload(marker))))
    with pytest.raises(UntrustedFileError, match=r"\['evil'\].*--trust-model"):
        load_run_policy(run.path, device="cpu")
    assert main(["evaluate", str(run.path), "--out", str(tmp_path / "results"), *EVALUATE]) == 2
    assert TRUST_FLAG in capsys.readouterr().err
    assert main(["record", str(run.path), "--episodes", "1", "--out", str(tmp_path / "a.gif"), "--no-progress"]) == 2
    assert TRUST_FLAG in capsys.readouterr().err
    assert not marker.exists() and not (tmp_path / "results").exists() and not (tmp_path / "a.gif").exists()
    load_run_policy(run.path, device="cpu", trusted=True)  # the user's call: SB3 unpickles
    assert marker.read_text() == "code ran"
    marker.unlink()
    assert main(["evaluate", str(run.path), "--out", str(tmp_path / "results"), *EVALUATE, TRUST_FLAG]) == 0
    assert marker.is_file()  # the flag reaches the loader


@pytest.mark.parametrize("damage", ["empty zip", "no data", "truncated", "zero bytes", "not json"])
def test_a_broken_model_file_is_a_clear_error(runs, tmp_path, damage):
    run = copy_run(runs["ppo"], tmp_path)
    model = run.final_model
    if damage == "empty zip":
        zipfile.ZipFile(model, "w").close()
    elif damage == "no data":
        with zipfile.ZipFile(runs["ppo"].final_model) as old, zipfile.ZipFile(model, "w") as new:
            for name in old.namelist():
                if name != "data":
                    new.writestr(name, old.read(name))
    elif damage == "truncated":
        model.write_bytes(model.read_bytes()[: model.stat().st_size // 2])
    elif damage == "zero bytes":
        model.write_bytes(b"")
    else:
        rewrite_data(model, lambda data: None)
        with zipfile.ZipFile(runs["ppo"].final_model) as old, zipfile.ZipFile(model, "w") as new:
            for name in old.namelist():
                new.writestr(name, b"{not json" if name == "data" else old.read(name))
    with pytest.raises(ValueError, match=str(model)):
        load_run_policy(run.path, device="cpu")


def test_a_model_of_another_algorithm_names_both(runs, tmp_path, capsys):
    ppo_model = runs["ppo"].final_model
    with pytest.raises(ValueError, match=r"holds a ppo model, but the run is td3"):
        load_run_policy(runs["td3"].path, model=str(ppo_model), device="cpu")
    assert (
        main(["evaluate", str(runs["td3"].path), "--model", str(ppo_model), "--out", str(tmp_path / "r"), *EVALUATE])
        == 2
    )
    err = capsys.readouterr().err
    assert "holds a ppo model, but the run is td3" in err and str(ppo_model) in err
    with pytest.raises(ValueError, match=r"holds a td3 model, but the run is ppo"):
        load_run_policy(runs["ppo"].path, model=str(runs["td3"].final_model), device="cpu", trusted=True)
