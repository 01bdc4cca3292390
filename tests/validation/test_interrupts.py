"""The CLI's signal handling: a signal that lands inside a finaliser still stops the command."""

from __future__ import annotations

import signal
import time

import pytest

from ropeway_xcheck.cli import interrupts


class _SignalsWhenDropped:
    def __del__(self) -> None:
        signal.raise_signal(signal.SIGINT)  # the handler runs here, inside __del__
        sum(range(1000))  # bytecode for the pending handler to run on


def test_a_signal_inside_a_finaliser_is_delivered_again_after_it():
    # Python prints and ignores an exception raised in __del__; the command must still stop
    # (seen in a study: Ctrl-C landed while a Dask future was garbage collected, and it ran on).
    started = time.perf_counter()
    with pytest.raises(KeyboardInterrupt), interrupts() as received:
        _SignalsWhenDropped()  # dropped at once
        time.sleep(5.0)
    assert time.perf_counter() - started < 2.0
    assert received == [signal.SIGINT]


def test_a_second_signal_during_the_clean_up_is_recorded_not_raised():
    with pytest.raises(KeyboardInterrupt), interrupts() as received:
        try:
            signal.raise_signal(signal.SIGTERM)
            time.sleep(1.0)
        finally:
            signal.raise_signal(signal.SIGINT)  # must not break the clean-up
            time.sleep(0.01)
    assert received == [signal.SIGTERM, signal.SIGINT]
