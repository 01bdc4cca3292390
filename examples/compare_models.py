"""Load a scenario, run both formulations, plot one signal.

    python examples/compare_models.py [SCENARIO] [--out FILE.png]

The rope deflection under the cabin from the Galerkin and the multibody
model on one axis (the reference scenario by default, shortened to 2 s).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from matplotlib.figure import Figure

from ropeway_spec.family import families
from ropeway_spec.scenario import load_scenario
from validation.api import run


def main(argv: list[str] | None = None) -> Path:
    """Run both models and write the figure; returns its path."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="reference")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time, s")
    parser.add_argument("--out", type=Path, default=Path("compare_models.png"))
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario, [f"simulation.duration={args.duration}"])
    fig = Figure(figsize=(7, 3.5))
    ax = fig.add_subplot()
    for model in families("ropeway"):
        result = run(model, scenario)
        ax.plot(result.t, 1e3 * result.rope_w_at_cabin, label=model)
    ax.set(xlabel="t [s]", ylabel="w under the cabin [mm]", title=f"{scenario.name}: both formulations")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")
    return args.out


if __name__ == "__main__":
    main()
