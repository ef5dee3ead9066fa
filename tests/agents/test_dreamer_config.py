"""The sheeprl configuration composed for each preset and modality, and the checks on sheeprl and its options."""

import re
import sys
from dataclasses import replace
from importlib import metadata

import pytest
from omegaconf import OmegaConf

from deniednav.agents.dreamer import requirement
from deniednav.agents.dreamer.config import IMAGE_KEY, VECTOR_KEY, compose, compose_run, overrides, resolve
from deniednav.agents.dreamer.options import ALLOWED, check_options
from deniednav.agents.dreamer.requirement import SheeprlMissing, check_version, sheeprl_version
from deniednav.training.config import make_train_config

SIZES = {"paper": ("S", 512), "cpu": ("XS", 256), "smoke": ("XS", 16)}
"""The model size of each preset and the recurrent state size that goes with it."""


def composed(preset, modality, steps=12_000, seed=7, **params):
    config = make_train_config("dreamerv3", modality, steps=steps, preset=preset, seed=seed, params=params)
    return config, compose_run(config.params, config.env, steps=steps, seed=seed, checkpoint_every=500)


@pytest.mark.parametrize("preset", ["paper", "cpu", "smoke"])
@pytest.mark.parametrize("modality", ["lidar", "camera", "fusion"])
def test_composed_config_has_the_keys_that_matter(preset, modality):
    config, cfg = composed(preset, modality)
    cnn = [IMAGE_KEY] if modality != "lidar" else []
    mlp = [VECTOR_KEY] if modality != "camera" else []
    assert list(cfg.algo.cnn_keys.encoder) == cnn and list(cfg.algo.cnn_keys.decoder) == cnn
    assert list(cfg.algo.mlp_keys.encoder) == mlp and list(cfg.algo.mlp_keys.decoder) == mlp
    assert cfg.algo.name == "dreamer_v3"
    size, recurrent = SIZES[preset]
    assert cfg.algo.world_model.recurrent_model.recurrent_state_size == recurrent, size
    assert cfg.algo.total_steps == 12_000 and cfg.seed == 7
    assert cfg.env.num_envs == config.params.n_envs
    assert cfg.algo.per_rank_batch_size == config.params.batch_size
    assert cfg.algo.per_rank_sequence_length == config.params.sequence_length
    assert cfg.algo.replay_ratio == config.params.replay_ratio
    assert cfg.algo.normalize_actions is True and cfg.algo.run_test is False
    if modality != "lidar":
        assert cfg.env.screen_size == config.env.image_shape[0] == {"paper": 64, "cpu": 64, "smoke": 32}[preset]


def test_paper_preset_is_sheeprls_default_recipe():
    config, cfg = composed("paper", "camera")
    assert config.params.size == "S" and not config.params.sheeprl
    assert config.env.goal == "random"  # the paper's DreamerV3 camera runs had random goals
    assert (cfg.algo.replay_ratio, cfg.algo.per_rank_batch_size, cfg.algo.per_rank_sequence_length) == (1, 16, 64)
    assert cfg.algo.world_model.optimizer.lr == 1e-4 and cfg.algo.actor.optimizer.lr == 3e-5
    assert cfg.algo.dense_units == 512 and cfg.algo.mlp_layers == 2  # sheeprl's dreamer_v3_S


def test_extra_sheeprl_options_are_composed_after_the_presets():
    config = make_train_config(
        "dreamerv3", "lidar", steps=100, preset="smoke", params={"sheeprl": ("algo.world_model.kl_free_nats=0.5",)}
    )
    assert config.params.sheeprl[-1] == "algo.world_model.kl_free_nats=0.5" and len(config.params.sheeprl) > 1
    cfg = compose_run(config.params, config.env, steps=100, seed=0, checkpoint_every=50)
    assert cfg.algo.world_model.kl_free_nats == 0.5 and cfg.algo.dense_units == 16


def test_sheeprl_option_off_the_allowlist_is_named():
    with pytest.raises(
        ValueError,
        match=r"'algo.world_model.kl_free_nat' is not on deniednav's allowlist of sheeprl "
        r"keys \(did you mean 'algo.world_model.kl_free_nats'\?\)",
    ):
        make_train_config(
            "dreamerv3",
            "lidar",
            steps=100,
            preset="smoke",
            params={"sheeprl": ("algo.world_model.kl_free_nat=0.5", "algo.horizon_x=3")},
        )


def test_every_allowed_key_is_a_plain_value_of_the_composed_config():
    _, cfg = composed("smoke", "fusion")
    for key in ALLOWED:
        node = OmegaConf.select(cfg, key, throw_on_missing=False)
        assert not OmegaConf.is_dict(node), key
        assert OmegaConf.select(cfg, key, default="missing") != "missing", key
        assert key.rpartition(".")[2] not in ("cls", "_target_") and not key.endswith("_act"), key


MARKER = "/tmp/deniednav-pwned"
INJECTIONS = {
    "+algo.world_model.optimizer.a={_target_: pathlib.Path.write_text, self: x, data: pwned}": "a node with '_target_'",
    "+algo.actor.optimizer.a={_partial_: true, _target_: os.system}": "a node with '_partial_'",
    "++fabric.plugins={_args_: [x], _target_: pandas.read_pickle}": "a node with '_args_'",
    "+metric.aggregator.metrics.x={_recursive_: false, y: 1}": "a node with '_recursive_'",
    "algo.world_model.optimizer._convert_=all": "'algo.world_model.optimizer._convert_' is a Hydra instantiation key",
    "algo.actor.cls=subprocess.Popen": "'algo.actor.cls' is not on deniednav's allowlist",
    "algo.dense_act=os.system": "'algo.dense_act' is not on deniednav's allowlist",
    "algo.world_model.kl_free_nats=${oc.env:HOME}": "an interpolation",
    "algo.world_model.kl_free_nats='${oc.env:HOME}'": "an interpolation",
    "algo.world_model.optimizer.betas=[0.9,'${my_resolver:x}']": "an interpolation",
    "+algo.world_model.optimizer.a=1": "(a new node, + or ++, is refused outside it)",
    "++algo.new_node=1": "(a new node, + or ++, is refused outside it)",
    "~algo.world_model.optimizer.fused": "it deletes a node",
    "~algo.world_model.optimizer.fused=true": "it deletes a node",
    "algo.world_model.kl_free_nats={a: 1}": "its value is a node",
    "algo.world_model.optimizer=sgd": "'algo.world_model.optimizer' is not on deniednav's allowlist",
    "optim@algo.world_model.optimizer=sgd": "names a package",
    "algo.dense_units=choice(16,32)": "a sweep",
    "hydra.job.chdir=true": "'hydra.job.chdir' is not on deniednav's allowlist",
    "buffer.memmap_dir=/tmp/x": "'buffer.memmap_dir' is not on deniednav's allowlist",
}
"""Options that name code for sheeprl to run (or change the configuration's shape), with the refusal's reason."""


@pytest.mark.parametrize("option", list(INJECTIONS))
def test_options_that_could_run_code_are_refused_where_they_enter(option):
    reason = INJECTIONS[option]
    with pytest.raises(ValueError, match=r"sheeprl option .* is refused: .*" + re.escape(reason)):
        check_options([option])
    if not option.startswith("~") or "=" in option:  # DreamerV3Params refuses a bare deletion as not KEY=VALUE
        with pytest.raises(ValueError, match=re.escape(reason)):
            make_train_config("dreamerv3", "lidar", steps=100, preset="smoke", params={"sheeprl": (option,)})
    config = make_train_config("dreamerv3", "lidar", steps=100, preset="smoke")
    base = overrides(config.params, config.env, steps=100, seed=0, checkpoint_every=50)
    with pytest.raises(ValueError, match=re.escape(reason)):  # compose checks them too, whoever calls it
        compose(base, [option])


def test_allowed_options_compose():
    options = (
        "algo.world_model.optimizer.betas=[0.8,0.99]",
        "fabric.precision=bf16-mixed",
        "metric.log_every=100",
        "++algo.world_model.kl_free_nats=0.5",
        "algo.actor.objective_mix=null",
    )
    config = make_train_config("dreamerv3", "lidar", steps=100, preset="smoke", params={"sheeprl": options})
    cfg = compose_run(config.params, config.env, steps=100, seed=0, checkpoint_every=50)
    assert list(cfg.algo.world_model.optimizer.betas) == [0.8, 0.99] and cfg.fabric.precision == "bf16-mixed"
    assert cfg.algo.world_model.kl_free_nats == 0.5 and cfg.algo.actor.objective_mix is None


@pytest.mark.parametrize(
    ("option", "hint"),
    [
        ("algo.per_rank_batch_size=4", "--hp batch_size=VALUE"),
        ("seed=3", "--seed"),
        ("env.num_envs=2", "the environment flags"),
        ("fabric.callbacks=[]", "deniednav fixes it"),
        ("algo.normalize_actions=False", "deniednav fixes it"),
        ("buffer.memmap=True", "deniednav fixes it"),
    ],
)
def test_options_deniednav_sets_are_refused(option, hint):
    with pytest.raises(ValueError, match=f"deniednav sets .*{hint}"):
        make_train_config("dreamerv3", "lidar", steps=100, preset="smoke", params={"sheeprl": (option,)})


def test_values_sheeprl_refuses_are_errors_before_anything_runs():
    config = make_train_config(
        "dreamerv3", "lidar", steps=100, preset="smoke", params={"sheeprl": ("float32_matmul_precision=low",)}
    )
    with pytest.raises(ValueError, match="Invalid value 'low'"):
        resolve(compose_run(config.params, config.env, steps=100, seed=0, checkpoint_every=50))


def test_bad_dreamer_params_are_named():
    with pytest.raises(ValueError, match="not a sheeprl DreamerV3 size"):
        make_train_config("dreamerv3", "lidar", steps=100, params={"size": "XXL"})
    with pytest.raises(ValueError, match="KEY=VALUE"):
        make_train_config("dreamerv3", "lidar", steps=100, params={"sheeprl": ("algo.horizon",)})
    with pytest.raises(ValueError, match="replay_ratio must be a positive"):
        make_train_config("dreamerv3", "lidar", steps=100, params={"replay_ratio": 0})
    config = make_train_config("dreamerv3", "camera", steps=100, env={"image_size": 48})
    with pytest.raises(ValueError, match="power-of-two side"):
        compose_run(config.params, config.env, steps=100, seed=0, checkpoint_every=50)


def test_sheeprl_version_checks():
    assert sheeprl_version() == metadata.version("sheeprl")
    assert check_version("0.8.9") == "0.8.9"
    for old in ("0.5.7", "0.8.2", "1.0.0", "dev"):
        with pytest.raises(SheeprlMissing, match=rf"sheeprl 0\.8\.x from 0\.8\.4 on, but {old} is installed: pip"):
            check_version(old)


def test_sheeprl_that_cannot_be_imported_is_named(monkeypatch):
    monkeypatch.setitem(sys.modules, "sheeprl", None)
    with pytest.raises(SheeprlMissing, match="installed but cannot be imported"):
        sheeprl_version()


def test_missing_sheeprl_says_what_to_install(monkeypatch):
    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(requirement.metadata, "version", missing)
    with pytest.raises(SheeprlMissing, match=r"pip install 'sheeprl==0\.8\.4' 'torch==2\.13\.0'"):
        sheeprl_version()


def _payload(marker):
    """An option whose node Hydra instantiates when sheeprl builds its Fabric: it writes ``marker``."""
    return (
        f"++fabric.plugins={{_target_: pathlib.Path.write_text, data: pwned, "
        f"self: {{_target_: pathlib.Path, _args_: ['{marker}']}}}}"
    )


def test_train_with_an_option_that_runs_code_is_refused_before_anything_is_written(tmp_path, capsys):
    from deniednav.cli import main

    marker, out = tmp_path / "marker", tmp_path / "run"
    args = [
        "train",
        "--algo",
        "dreamerv3",
        "--modality",
        "lidar",
        "--preset",
        "smoke",
        "--steps",
        "100",
        "--out",
        str(out),
        "--no-progress",
        "--eval-every",
        "0",
        "--threads",
        "1",
    ]
    assert main([*args, "--sheeprl", _payload(marker)]) == 2
    assert "its value is a node with '_target_', which makes sheeprl run code" in capsys.readouterr().err
    assert not marker.exists() and not out.exists()


def test_resume_of_a_config_yaml_with_an_option_that_runs_code_is_refused(tmp_path, capsys):
    import yaml

    from deniednav.cli import main
    from deniednav.training.run_dir import RunDir
    from deniednav.training.train import train

    run = RunDir(
        train(
            make_train_config(
                "dreamerv3",
                "lidar",
                steps=200,
                preset="smoke",
                out=str(tmp_path / "r"),
                checkpoint_every=100,
                eval_every=0,
            ),
            progress=False,
        ),
        "dreamerv3",
    )
    state = run.read_state()
    run.write_state(replace(state, status="running", steps=100))
    marker = tmp_path / "marker"
    saved = yaml.safe_load(run.config.read_text())
    saved["params"]["sheeprl"] = [*saved["params"]["sheeprl"], _payload(marker)]
    run.config.write_text(yaml.safe_dump(saved))
    before = run.state_file.read_text(), run.episodes.read_text()
    assert main(["train", "--resume", str(run.path), "--no-progress", "--threads", "1"]) == 2
    assert "its value is a node with '_target_', which makes sheeprl run code" in capsys.readouterr().err
    assert not marker.exists()
    assert (run.state_file.read_text(), run.episodes.read_text()) == before
