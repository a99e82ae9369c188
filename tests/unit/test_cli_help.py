"""Every option of every subcommand says what it does and its default; `--out` means the same
everywhere; every error line starts the same way.

The story: options such as `compare --seed`, `mc --params` and `train --seed` had no help at
all, others wrote a bare "(70)"; `--out` was a directory for run, a weights file for train and
required or not by command; usage errors began "coordland run: error:" and bad input
"coordland: error:".
"""

from __future__ import annotations

import argparse

import pytest

from coordland.cli import ERROR_PREFIX, build_parser, main

pytestmark = pytest.mark.unit


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


SUBCOMMANDS = sorted(_subcommands())


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_every_option_has_help_with_its_default(command: str) -> None:
    sub = _subcommands()[command]
    for action in sub._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        name = "/".join(action.option_strings) or action.dest
        assert action.help, f"{command} {name}: no help text"
        assert "default" in action.help or "required" in action.help, (
            f"{command} {name}: help does not say its default: {action.help!r}"
        )


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_a_help_that_names_a_value_names_the_real_default(command: str) -> None:
    """Where an option has a value by default (not None, off or empty), its help says that very
    value ("default: 8765"), so the help cannot drift from the code."""
    for action in _subcommands()[command]._actions:
        default = action.default
        if isinstance(action, argparse._HelpAction) or default in (None, False, ()):
            continue
        shown = {str(default)}
        if isinstance(default, float):
            shown.add(f"{default:g}")
        if isinstance(default, list | tuple):
            shown |= {",".join(map(str, default)), " ".join(map(str, default))}
        text = action.help or ""
        name = "/".join(action.option_strings) or action.dest
        assert any(f"default: {v}" in text or f"default {v}" in text for v in shown), (
            f"{command} {name}: default {default!r} not in its help {text!r}"
        )


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_out_is_a_directory_with_a_default_rule(command: str) -> None:
    sub = _subcommands()[command]
    (out,) = [a for a in sub._actions if "--out" in a.option_strings]
    assert out.metavar == "DIR"
    assert not out.required
    assert "directory the command writes into" in (out.help or "")
    if command != "metrics":  # metrics only reads unless told where to write
        assert str(out.default).startswith("runs")


def test_usage_errors_and_input_errors_share_the_prefix(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["run", "--seed", "abc"]) == 2
    usage = capsys.readouterr().err
    assert main(["metrics", "/nonexistent/x.mcap"]) == 2
    bad_input = capsys.readouterr().err
    assert usage.startswith(ERROR_PREFIX) and bad_input.startswith(ERROR_PREFIX)
    assert "(see coordland run --help)" in usage


def test_plot_title_names_the_parameter_file() -> None:
    """The figure of `run --params X.json --plot` did not say which parameters it shows."""
    from coordland.cli import parameters_record
    from coordland.paths import REPO_ROOT
    from coordland.plots import plot_title

    thin = REPO_ROOT / "controllers" / "data" / "smc_thin_layer.json"
    meta = {"scenario": "three_ship", "controller": "smc", "seed": "2"}
    title = plot_title({**meta, "parameters": parameters_record(thin, None)})
    assert title.startswith("three_ship: smc, seed 2, params smc_thin_layer.json")
    assert "shipped parameters" in plot_title({**meta, "parameters": parameters_record(None, None)})
