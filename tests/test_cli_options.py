"""The algorithm commands' options are generated from their config dataclasses: parsing no
arguments gives exactly the dataclass defaults, and every config field has an option."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import pytest

from tsc_algos.cli import ALGORITHM_COMMANDS, build_parser, parse_args, pipeline_config_from_args
from tsc_algos.config_cli import config_from_args, field_docs
from tsc_algos.maddpg.trainer import OFFLINE_PRESETS, OfflineConfig
from tsc_algos.nes.trainer import NESConfig
from tsc_algos.pipeline import PRESETS, PipelineConfig
from tsc_env.seeds import HELDOUT_SEEDS

REQUIRED = {"train-offline": ["--dataset", "D", "--base-plan", "B"]}
CONFIGS = {"nes": NESConfig, "train-offline": OfflineConfig, "pipeline": PipelineConfig}
# tsc search is tsc nes with another default method (tests/test_cmaes.py)


def _sub(command: str, preset: str = "default"):
    parser = build_parser(preset=preset)
    action = next(a for a in parser._actions if a.dest == "command")
    return action.choices[command]


def _config(command: str, argv: list[str]):
    args = parse_args([command, *REQUIRED.get(command, []), *argv])
    if command == "pipeline":
        return pipeline_config_from_args(args)
    return config_from_args(CONFIGS[command], args)


@pytest.mark.parametrize("command", sorted(CONFIGS))
def test_no_arguments_give_the_dataclass_defaults(command):
    assert _config(command, []) == CONFIGS[command]()


def _fields(command: str):
    """(config class, field) of every option the command generates."""
    if command == "pipeline":
        return ([(PipelineConfig, f) for f in dataclasses.fields(PipelineConfig)
                 if f.name != "offline"]
                + [(OfflineConfig, f) for f in dataclasses.fields(OfflineConfig)
                   if f.name != "seed"])
    return [(CONFIGS[command], f) for f in dataclasses.fields(CONFIGS[command])]


@pytest.mark.parametrize("command", sorted(CONFIGS))
def test_every_field_has_an_option_with_its_docstring(command):
    by_dest = {a.dest: a for a in _sub(command)._actions}
    for cls, f in _fields(command):
        docs = field_docs(cls)
        assert f.name in by_dest, f"{command}: no option for {cls.__name__}.{f.name}"
        action = by_dest[f.name]
        assert "--" + f.name.replace("_", "-") in action.option_strings
        assert f.name in docs, f"{cls.__name__}.{f.name} has no docstring"
        assert action.help == docs[f.name].replace("%", "%%") + " (default: %(default)s)"


@pytest.mark.parametrize("preset", ["default", "paper"])
def test_one_set_of_defaults_per_preset_in_both_commands_and_the_api(preset):
    """tsc train-offline and tsc pipeline's stage 2 take their defaults from the same preset
    (one instance each, written once), and the API's OfflineConfig() is the default one."""
    assert OfflineConfig() == OFFLINE_PRESETS["default"] == PipelineConfig().offline
    assert PRESETS[preset].offline == OFFLINE_PRESETS[preset]
    train = _config("train-offline", ["--preset", preset])
    pipe = _config("pipeline", ["--preset", preset])
    assert train == OFFLINE_PRESETS[preset] and pipe == PRESETS[preset]
    assert pipe.offline_config() == dataclasses.replace(train, seed=pipe.seed)
    paper = OFFLINE_PRESETS["paper"]
    assert (paper.components, paper.delta_s, paper.critic_ensemble, paper.gamma) == (
        ("bounded", "ba", "src", "tv"), 5.0, 1, 0.9)
    assert PRESETS["paper"].method == "nes" and not PRESETS["paper"].offsets
    assert PipelineConfig().budget == NESConfig().budget == 600
    assert NESConfig().eval_seeds == PipelineConfig().eval_seeds == HELDOUT_SEEDS


def test_option_types_and_names():
    cfg = _config("train-offline", ["--components", "", "--delta-s", "3", "--cycle-step-s", "0"])
    assert cfg.components == () and cfg.delta_s == 3.0
    args = parse_args(["train-offline", *REQUIRED["train-offline"], "--validation-seeds", "1",
                       "2", "--torch-threads", "2"])
    assert (args.validation_seeds, args.torch_threads) == ([1, 2], 2)
    cfg = _config("nes", ["--eval-seeds", "7", "--budget", "40"])
    assert (cfg.eval_seeds, cfg.budget) == ((7,), 40)
    with pytest.raises(SystemExit):
        parse_args(["nes", "--sampler", "nope"])
    cfg = _config("pipeline", ["--components", "bounded,tv", "--baselines", "webster",
                               "--delta-s", "7"])
    assert cfg.offline.components == ("bounded", "tv") and cfg.baselines == ("webster",)
    assert cfg.offline.delta_s == 7.0
    for gone in (["--members", "2"], ["--mean-deviation-weight", "1"]):
        with pytest.raises(SystemExit):
            parse_args(["pipeline", *gone])


def test_base_commands_import_no_torch():
    code = ("import sys; from tsc_algos.cli import build_parser; "
            "build_parser(['scenarios']).parse_args(['scenarios']); "
            "print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"
    assert set(ALGORITHM_COMMANDS) == set(CONFIGS) | {"search"}


def test_pipeline_searches_the_fitness_it_is_given(monkeypatch, tmp_path):
    """``tsc pipeline --fitness delay_s`` (the RESCO maps' metric) reaches stage 1's search."""
    import tsc_algos.pipeline as pipeline

    args = build_parser().parse_args(["pipeline", "--method", "cmaes", "--fitness", "delay_s"])
    cfg = config_from_args(PipelineConfig, args)
    assert cfg.fitness == "delay_s" and PipelineConfig().fitness == NESConfig().fitness
    seen = {}

    class Stop(Exception):
        pass

    def run_nes(scenario, out, config, **kwargs):
        seen["config"] = config
        raise Stop

    monkeypatch.setattr(pipeline, "run_nes", run_nes)
    with pytest.raises(Stop):
        pipeline.run_pipeline("cologne8", tmp_path, cfg)
    assert seen["config"].fitness == "delay_s" and seen["config"].method == "cmaes"
    with pytest.raises(SystemExit):
        build_parser().parse_args(["pipeline", "--fitness", "speed"])
