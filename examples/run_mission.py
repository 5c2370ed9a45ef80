"""Run exercise Q3 (landing) with iCAT and the cascaded QP and compare (docs/running.md)."""

import sys
from pathlib import Path

from hqp import scenarios


def main(out: Path) -> None:
    for solver in ("icat", "cascade"):
        result = scenarios.run("q3", solver=solver)  # the full horizon (stops once landed)
        z = result.column("z")
        print(f"{solver:8s} passed={result.passed}  z: {z[0]:.2f} -> {z[-1]:.2f} m")
        for c in result.criteria:
            print(f"    {c['name']}: {c['value']:.3g} ({c['op']} {c['threshold']:g})")
        result.save(out / f"q3-{solver}")


if __name__ == "__main__":
    import tempfile

    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()))
