import sys
from pathlib import Path

# Shared test helpers (fits of free vibrations) live in this folder.
HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))
