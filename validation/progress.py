"""Progress bars over simulated time (shown on a terminal only)."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from tqdm import tqdm


@contextlib.contextmanager
def time_progress(total_s: float, label: str) -> Iterator[Callable[[float], None]]:
    """A progress bar over simulated time; yields ``update(t_now)``.

    Shown on a terminal only (tqdm's ``disable=None``), so logs and CI stay clean.
    """
    with tqdm(
        total=round(total_s, 6),
        desc=label,
        unit="s sim",
        disable=None,
        leave=False,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:.2f} s [{elapsed}<{remaining}]",
    ) as bar:

        def update(t_now: float) -> None:
            bar.update(max(0.0, min(t_now, total_s) - bar.n))

        yield update
