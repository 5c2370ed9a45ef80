"""Save a run and write its 3-D replay page (docs/replay.md)."""

import sys
from pathlib import Path

from hqp.scenarios.replay import write_replay

from hqp import scenarios


def main(out: Path) -> Path:
    folder = scenarios.run("q6", solver="cascade", duration=1.0).save(out / "q6")
    page = write_replay([folder], folder / "replay.html")
    print(f"{folder / 'replay.html'}: {page.frames} frames at {page.fps:g} fps")
    return folder / "replay.html"


if __name__ == "__main__":
    import tempfile

    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()))
