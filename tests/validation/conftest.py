import sys
from pathlib import Path

# Test helpers (synthetic results, the quasi-static stand-in models) live beside the tests.
HERE = Path(__file__).resolve().parent
for folder in (HERE, HERE / "fake_models"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
