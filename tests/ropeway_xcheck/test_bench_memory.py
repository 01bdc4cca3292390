"""The bench's peak memory (issue 9, target 5) is the measured run's own, not its parent's.

Linux carries ru_maxrss over fork and execve: a run spawned by the bench after its
timed rows reported the bench's own 495 MB for both models. The measurement reads
the child's high-water mark instead (ropeway_xcheck.bench.own_peak_rss_mb).
"""

import math
import resource

import numpy as np

from ropeway_xcheck.bench import peak_rss_in_fresh_process

#: A block held by this process while it starts the child, MB.
PARENT_BLOCK_MB = 300
#: A block the child allocates (np.ones touches every page), MB.
CHILD_BLOCK_MB = 200
#: A fresh interpreter with numpy imported stays far below this, MB (measured 28-60 MB).
SMALL_CHILD_MB = 150


def test_a_child_of_a_large_process_reports_its_own_peak_not_the_parents():
    block = np.ones(PARENT_BLOCK_MB * 2**20 // 8)  # resident in this process while the child starts
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    assert own > PARENT_BLOCK_MB  # the parent is large: ru_maxrss in the child would say so
    child = peak_rss_in_fresh_process(math.sqrt, 2.0)
    assert child < SMALL_CHILD_MB, f"the child reported {child:.0f} MB: the parent's {own:.0f} MB carried over"
    assert block[-1] == 1.0


def test_the_child_s_own_allocation_is_seen():
    child = peak_rss_in_fresh_process(np.ones, CHILD_BLOCK_MB * 2**20 // 8)
    assert CHILD_BLOCK_MB < child < CHILD_BLOCK_MB + SMALL_CHILD_MB
