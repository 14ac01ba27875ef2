"""The algorithm commands' options are generated from their config dataclasses: parsing no
arguments gives exactly the dataclass defaults, and every config field has an option."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import pytest

from tsc_algos.cli import ALGORITHM_COMMANDS, build_parser
from tsc_algos.config_cli import config_from_args, field_docs
from tsc_algos.maddpg.trainer import OfflineConfig
from tsc_algos.nes.trainer import NESConfig
from tsc_algos.pipeline import PipelineConfig
from tsc_env.seeds import HELDOUT_SEEDS

REQUIRED = {"train-offline": ["--dataset", "D", "--base-plan", "B"]}
CONFIGS = {"nes": NESConfig, "train-offline": OfflineConfig, "pipeline": PipelineConfig}
# tsc search is tsc nes with another default method (tests/test_cmaes.py)
RENAMED = {("train-offline", "delta_s"): "--delta"}


def _sub(command: str):
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return action.choices[command]


@pytest.mark.parametrize("command", sorted(CONFIGS))
def test_no_arguments_give_the_dataclass_defaults(command):
    cls = CONFIGS[command]
    args = build_parser().parse_args([command, *REQUIRED.get(command, [])])
    assert config_from_args(cls, args) == cls()


@pytest.mark.parametrize("command", sorted(CONFIGS))
def test_every_field_has_an_option_with_its_docstring(command):
    cls = CONFIGS[command]
    by_dest = {a.dest: a for a in _sub(command)._actions}
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        assert f.name in by_dest, f"{command}: no option for {cls.__name__}.{f.name}"
        action = by_dest[f.name]
        expected = RENAMED.get((command, f.name), "--" + f.name.replace("_", "-"))
        assert expected in action.option_strings
        assert f.name in docs, f"{cls.__name__}.{f.name} has no docstring"
        assert action.help == docs[f.name].replace("%", "%%") + " (default: %(default)s)"


def test_per_command_defaults_that_differ_on_purpose():
    """tsc pipeline trains with three components, gamma 0.8 and TD3's smoothing and delay (the
    best measured on arterial5's validation seeds); train-offline keeps the paper's four,
    gamma 0.9 and MADDPG's plain target."""
    assert PipelineConfig().iterations == OfflineConfig().iterations == 5000
    assert PipelineConfig().gamma == 0.8 and OfflineConfig().gamma == 0.9
    stage2 = PipelineConfig().offline_config()
    assert (stage2.target_noise_s, stage2.policy_delay) == (3.0, 2)
    assert (OfflineConfig().target_noise_s, OfflineConfig().policy_delay) == (0.0, 1)
    assert PipelineConfig().components == ("bounded", "ba", "src")
    assert OfflineConfig().components == ("bounded", "ba", "src", "tv")
    assert PipelineConfig().budget == NESConfig().budget == 600
    assert NESConfig().eval_seeds == OfflineConfig().eval_seeds == HELDOUT_SEEDS
    assert PipelineConfig().eval_seeds == HELDOUT_SEEDS


def test_option_types_and_names():
    p = build_parser()
    args = p.parse_args(["train-offline", *REQUIRED["train-offline"], "--components", "",
                         "--delta", "3", "--eval-seeds", "1", "2", "--no-mask-last-greens"])
    cfg = config_from_args(OfflineConfig, args)
    assert cfg.components == () and cfg.delta_s == 3.0 and cfg.eval_seeds == (1, 2)
    assert cfg.mask_last_greens is False
    args = p.parse_args(["nes", "--eval-seeds", "7", "--optimizer", "adam", "--budget", "40"])
    cfg = config_from_args(NESConfig, args)
    assert (cfg.eval_seeds, cfg.optimizer, cfg.budget) == ((7,), "adam", 40)
    with pytest.raises(SystemExit):
        p.parse_args(["nes", "--sampler", "nope"])
    args = p.parse_args(["pipeline", "--components", "bounded,tv", "--baselines", "webster"])
    cfg = config_from_args(PipelineConfig, args)
    assert cfg.components == ("bounded", "tv") and cfg.baselines == ("webster",)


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
