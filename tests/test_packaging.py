"""Requirements of the package layout: one top-level name, a light core, a self-contained tree."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: What a file citing material outside the repository would contain: the folder beside the
#: checkout and the section marks of the external specification (built from parts so that
#: this file does not match its own search).
OUTSIDE_REFERENCES = ("/".join(["..", "sh" + "ared"]), '"sh' + 'ared"', "SP" + "EC §")


def test_the_wheel_holds_only_the_hqp_top_level_name(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("hqp-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
    tops = {name.split("/")[0] for name in names}
    assert {t for t in tops if not t.startswith("hqp")} == set()
    for data in ("hqp/robots/urdf/robust.urdf", "hqp/scenarios/q6.yaml", "hqp/py.typed"):
        assert data in names
    assert "hqp/scenarios/replay_page.html" in names  # `hqp replay` from a wheel install


def test_the_folders_are_the_hqp_sub_packages():
    import hqp.bench
    import hqp.robots
    import hqp.scenarios

    assert Path(hqp.robots.__file__).parent == ROOT / "robots"
    assert Path(hqp.scenarios.__file__).parent == ROOT / "scenarios"
    assert Path(hqp.bench.__file__).parent == ROOT / "benchmarks"


def test_import_hqp_loads_no_robotics_plotting_or_yaml_package():
    code = (
        "import sys, hqp; heavy = [m for m in sys.modules if m.split('.')[0] in "
        "('pinocchio', 'matplotlib', 'yaml', 'hqp.robots', 'hqp.scenarios', 'hqp.bench')"
        " or m.startswith(('hqp.robots', 'hqp.scenarios', 'hqp.bench'))]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_cli_sub_commands_come_from_entry_points():
    names = {e.name for e in metadata.entry_points(group="hqp.commands")}
    assert {"scenarios", "bench"} <= names


def test_no_file_of_the_repository_refers_to_material_outside_it():
    offenders = []
    for path in ROOT.rglob("*"):
        if (
            ".git" in path.parts
            or not path.is_file()
            or path.suffix not in (".py", ".toml", ".yaml")
        ):
            continue
        text = path.read_text(errors="ignore")
        if any(pattern in text for pattern in OUTSIDE_REFERENCES):
            offenders.append(str(path.relative_to(ROOT)))
    assert offenders == []


def test_the_licence_file_matches_the_declared_licence():
    assert "BSD 3-Clause" in (ROOT / "LICENSE").read_text()
    assert (ROOT / "hqp" / "py.typed").is_file()


def test_the_metadata_declares_versions_classifiers_urls_and_extras():
    meta = metadata.metadata("hqp")
    classifiers = meta.get_all("Classifier")
    assert "Programming Language :: Python :: 3.11" in classifiers
    assert "Typing :: Typed" in classifiers
    assert meta["Requires-Python"] == ">=3.10"
    assert len(meta.get_all("Project-URL")) >= 2
    extras = set(meta.get_all("Provides-Extra"))
    assert {"test", "replay"} <= extras
    requires = meta.get_all("Requires-Dist")
    assert all(any(op in r for op in (">=", "==")) for r in requires)  # every dependency bounded
