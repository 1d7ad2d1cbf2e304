"""The command line builds only the command it runs (`minimill.cli.app_for`, issue 13): what
each command prints — its help, its errors, a run — is what the whole app prints for the
same arguments, the reference being typer's own app of every command."""

from __future__ import annotations

import gc
from pathlib import Path

import pytest
from minimill import cli
from typer.testing import CliRunner

ROOT = Path(__file__).resolve().parent.parent
NAMES = [c.name for c in cli.app.registered_commands]


def _both(args: list[str]) -> tuple[tuple[int, str], tuple[int, str]]:
    runner = CliRunner()
    whole = runner.invoke(cli.app, args, prog_name="minimill")
    one = runner.invoke(cli.app_for(args), args, prog_name="minimill")
    return (whole.exit_code, whole.output), (one.exit_code, one.output)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("extra", [["--help"], ["--no-such-option"]])
def test_a_commands_help_and_errors_are_the_whole_apps(name: str, extra: list[str]) -> None:
    whole, one = _both([name, *extra])
    assert one == whole
    assert cli.app_for([name, *extra]).registered_commands != cli.app.registered_commands


@pytest.mark.parametrize("args", [[], ["--help"], ["--version"], ["simulat"], ["--help", "simulate"]])
def test_anything_but_a_command_first_gets_the_whole_app(args: list[str]) -> None:
    assert cli.app_for(args) is cli.app


def test_a_run_prints_what_the_whole_app_prints() -> None:
    whole, one = _both(["gcode", str(ROOT / "gcode_samples" / "slot.nc")])
    assert one == whole and whole[0] == 0 and whole[1]


def test_the_app_run_in_another_process_leaves_its_collector_alone() -> None:
    """Only the console script (`cli.main`) freezes the collector's objects: a process that
    runs the app itself (here pytest's, through CliRunner) keeps its own."""
    frozen = gc.get_freeze_count()
    result = CliRunner().invoke(cli.app, ["simulate", str(ROOT / "gcode_samples" / "slot.nc")])
    assert result.exit_code == 0, result.output
    assert gc.get_freeze_count() == frozen
