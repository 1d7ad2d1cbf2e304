"""`minimill simulate`'s progress bar (issue 13: the CLI's own time).

On a stderr that is not a terminal (a pipe, a file) the CLI does not run rich's bar, whose
live display draws nothing there; what it writes must stay what rich's bar writes, byte
for byte: the reference here is rich's Progress itself, run as the CLI ran it (started at
the first tick after 1 s, transient, stopped at the end of the job). On a terminal the
CLI still draws rich's bar.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import pytest
from minimill import cli
from rich.console import Console
from rich.progress import BarColumn, Progress, TaskProgressColumn, TimeRemainingColumn

TICKS = [i / 20 for i in range(21)]


def _clock(monkeypatch: pytest.MonkeyPatch, job_s: float) -> None:
    """time.monotonic as a job of ``job_s`` seconds sees it: 0 at the start, then each
    tick a further ``job_s / len(TICKS)``."""
    now = iter([0.0] + [job_s * (i + 1) / len(TICKS) for i in range(10 * len(TICKS))])
    monkeypatch.setattr(time, "monotonic", lambda: next(now))


def _rich_bar(ticks: list[float]) -> None:
    """rich's own bar, as `simulate` ran it for every stderr before issue 13."""
    started = time.monotonic()
    bar = Progress("simulating", BarColumn(), TaskProgressColumn(), TimeRemainingColumn(),
                   console=Console(stderr=True), transient=True)
    task = None
    for fraction in ticks:
        if task is None:
            if time.monotonic() - started < 1.0:
                continue
            bar.start()
            task = bar.add_task("job", total=1.0)
        bar.update(task, completed=fraction)
    if task is not None:
        bar.stop()


def _cli_bar(ticks: list[float]) -> None:
    with cli._progress_bar(enabled=True) as progress:
        assert progress is not None
        for fraction in ticks:
            progress(fraction)


def _stderr_of(run: Callable[[list[float]], None], capsys: pytest.CaptureFixture[str],
               monkeypatch: pytest.MonkeyPatch, job_s: float) -> str:
    with monkeypatch.context() as m:
        _clock(m, job_s)
        run(TICKS)
    return capsys.readouterr().err


@pytest.mark.parametrize("job_s", [0.5, 3.0])
@pytest.mark.parametrize("interactive", [None, "1"])
def test_on_a_pipe_the_cli_writes_what_richs_bar_writes(
        job_s: float, interactive: str | None, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("TTY_COMPATIBLE", "FORCE_COLOR", "TTY_INTERACTIVE"):
        monkeypatch.delenv(name, raising=False)
    if interactive is not None:
        monkeypatch.setenv("TTY_INTERACTIVE", interactive)
    expected = _stderr_of(_rich_bar, capsys, monkeypatch, job_s)
    assert _stderr_of(_cli_bar, capsys, monkeypatch, job_s) == expected
    # The cases differ: a job shorter than 1 s leaves nothing, a longer one an empty line
    # unless the console says it is interactive.
    assert expected == ("\n" if job_s > 1.0 and interactive is None else "")


def test_on_a_terminal_the_cli_draws_richs_bar(capsys: pytest.CaptureFixture[str],
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TTY_COMPATIBLE", "1")  # rich's switch: stderr is a terminal
    err = _stderr_of(_cli_bar, capsys, monkeypatch, 3.0)
    assert "simulating" in err and "\x1b[" in err
