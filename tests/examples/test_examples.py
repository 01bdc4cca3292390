"""The examples run as written (a notebook user's first steps)."""

import runpy
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_compare_models_writes_its_figure(tmp_path, monkeypatch):
    out = tmp_path / "w.png"
    monkeypatch.setattr(sys, "argv", ["compare_models.py", "level1", "--duration", "0.2", "--out", str(out)])
    runpy.run_path(str(ROOT / "examples" / "compare_models.py"), run_name="__main__")
    assert out.exists() and out.stat().st_size > 5000  # a real figure with two lines, not an empty canvas
