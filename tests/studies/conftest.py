"""Fixtures of the study tests; helpers live in studyhelp.py beside them."""

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

from studyhelp import Cluster  # noqa: E402


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A running scheduler + worker for a test module; stopped at its end."""
    c = Cluster(tmp_path_factory.mktemp("cluster"))
    yield c
    c.stop()
