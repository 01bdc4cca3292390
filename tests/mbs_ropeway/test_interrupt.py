"""A signal during the multibody time loop ends the run as an interrupt
(exit 130 for SIGINT, 143 for SIGTERM), never as a solver failure."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from mbs_ropeway.model import simulate
from ropeway_spec.scenario import load_scenario

SHORT = ["simulation.duration=0.2", "mbs.elements=50"]


def _signal_at(number: int, when: float):
    """A progress function that sends ``number`` to this process at t >= when, s."""
    sent = []

    def progress(t: float) -> None:
        if t >= when and not sent:
            sent.append(t)
            os.kill(os.getpid(), number)

    return progress, sent


def test_sigint_in_the_time_loop_raises_keyboard_interrupt():
    # Python's own handler, as in a terminal: pytest started in the background by a
    # non-interactive shell inherits SIGINT ignored, and an ignored signal stays ignored
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        progress, sent = _signal_at(signal.SIGINT, 0.05)
        with pytest.raises(KeyboardInterrupt):
            simulate(load_scenario("reference", SHORT), progress=progress)
        assert sent  # the signal came during the time loop
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored
    finally:
        signal.signal(signal.SIGINT, inherited)


def test_sigterm_in_the_time_loop_exits_with_143():
    progress, sent = _signal_at(signal.SIGTERM, 0.05)
    with pytest.raises(SystemExit) as info:
        simulate(load_scenario("reference", SHORT), progress=progress)
    assert sent and info.value.code == 143
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


@pytest.mark.parametrize("number, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_ropeway_mbs_exit_status_on_a_signal(tmp_path, number, code):
    # the whole command: the signal arrives while Exudyn integrates (a long
    # run; the child signals itself once the time loop has started)
    script = (
        "import os, signal, sys\n"
        "import mbs_ropeway.integrators as it\n"
        "original = it.solve_dynamic\n"
        "def solve(mbs, ss, integrator, progress=None):\n"
        "    def p(t):\n"
        "        if progress: progress(t)\n"
        f"        if t >= 0.05: os.kill(os.getpid(), {int(number)})\n"
        "    return original(mbs, ss, integrator, p)\n"
        "it.solve_dynamic = solve\n"
        "from ropeway_xcheck.cli import main\n"
        f"sys.exit(main(['mbs', '--no-figures', '--set', 'mbs.elements=50', '--out', {str(tmp_path / 'out')!r}]))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    assert done.returncode in (code, -number), done.stderr[-2000:]
    assert "solver failed" not in done.stderr.lower() + done.stdout.lower()
