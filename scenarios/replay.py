"""``hqp replay``: a run (or two side by side) as one self-contained HTML page (docs/replay.md).

The page is a meshcat viewer (three.js) with the scene drawn once — seafloor height field,
rock or pipe, goal frames, the tool path — and the robot animated from the run's trajectory:
one animation frame per control step (or every ``stride``-th), played at real time
(``fps = 1/(stride·dt)``) under a play button and a time slider.

How: the robot's URDF visuals go through Pinocchio's ``MeshcatVisualizer`` into a meshcat
``Visualizer`` whose *window* is a :class:`_Recorder` (it keeps the commands instead of
sending them to a server); each frame, ``MeshcatVisualizer.display(q)`` writes the geometry
placements into a ``meshcat.animation.Animation`` frame. The recorded commands are embedded in
the page as base64 msgpack, beside meshcat's own viewer script: no server, no network.
"""

from __future__ import annotations

import base64
import json
import warnings
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

import hqp

from . import schema, spec
from .spec import Scenario

#: Colours (0xRRGGBB) of the static scene.
FLOOR_COLOR, ROCK_COLOR, PIPE_COLOR, PATH_COLOR = 0xC2B280, 0x6B5B4B, 0x8A8A8A, 0xE0307A
#: Seafloor mesh: margin around the mission's footprint (m) and grid points per side.
FLOOR_MARGIN_M, FLOOR_GRID = 6.0, 61
#: Camera distance scale: ``max(min, factor · extent of the vehicle's path)`` (m); the robot
#: fills about a third of the view at the start.
CAMERA_MIN_DISTANCE_M, CAMERA_EXTENT_FACTOR = 2.5, 0.8
#: Camera direction from the scene centre (world frame): from the side (−y), a little above.
CAMERA_DIRECTION = (0.35, -1.1, 0.45)
#: The pipe's axis is not part of the scene model (centre and radius only): drawn along x_w.
PIPE_LENGTH_M = 4.0


class ReplayError(hqp.HqpError, ValueError):
    """A run folder cannot be replayed (message names the folder and what is missing)."""


@dataclass
class Run:
    """What a replay needs from one ``hqp run`` folder."""

    folder: Path
    scenario: Scenario
    solver: str
    columns: dict[str, np.ndarray]
    actions: list[str]  # action name of every step


@dataclass
class ReplayPage:
    frames: int  # animation frames per pane (of the first run)
    fps: float
    size_mb: float


# ---- reading a run -------------------------------------------------------------------------


def read_run(folder: Path, scenario: str | None = None) -> Run:
    """The trajectory, scenario and solver of a run folder written by ``hqp run`` (CSV or
    Parquet, read through the trajectory schema: :func:`hqp.scenarios.report.read_trajectory`)."""
    from .report import read_trajectory

    if not folder.is_dir():
        raise ReplayError(f"{folder}: no such run folder")
    summary_path = folder / "summary.json"
    if not summary_path.is_file():
        raise ReplayError(f"{folder}: no summary.json (is it an `hqp run --out` folder?)")
    try:
        summary = json.loads(summary_path.read_text())
    except (OSError, ValueError) as exc:
        raise ReplayError(f"{summary_path}: unreadable ({exc})") from None
    sc = spec.load(scenario or _scenario_source(summary, summary_path))
    try:
        traj = read_trajectory(folder)
    except hqp.HqpError as exc:
        raise ReplayError(f"{folder}: {exc}") from None
    columns = traj.columns
    if columns[schema.TIME].size < 1:
        raise ReplayError(f"{folder}: no control step in the trajectory")
    names = traj.action_names
    actions = [names[int(k)] if np.isfinite(k) else "?" for k in columns[schema.ACTION]]
    solver = summary.get("solver", "?")
    if isinstance(solver, dict):  # a structured solver entry: show its name
        solver = solver.get("name", "?")
    return Run(folder, sc, str(solver), columns, actions)


def _scenario_source(summary: dict, where: Path) -> str:
    path = summary.get("scenario_file")
    if path and Path(path).is_file():
        return path
    if "scenario" not in summary:
        raise ReplayError(f"{where}: no 'scenario' entry; pass --scenario")
    return str(summary["scenario"])


# ---- the scene -----------------------------------------------------------------------------


class _Recorder:
    """A meshcat window keeping the commands (last write per path wins), as meshcat's own
    server does for its static HTML export."""

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()

    def send(self, command) -> None:
        import umsgpack
        from meshcat.servers.tree import find_node

        data = command.lower()
        node = find_node(self.tree, [p for p in data["path"].split("/") if p])
        packed = umsgpack.packb(data)
        kind = data["type"]
        if kind == "set_object":
            node.object, node.properties = packed, []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        else:  # pragma: no cover - the replay sends nothing else
            raise hqp.ConfigurationError(f"replay: unexpected meshcat command {kind!r}")

    def commands(self) -> list[str]:
        """Every recorded command, base64 msgpack, in the order meshcat's server replays them."""
        from meshcat.servers.tree import walk

        out = []
        for node in walk(self.tree):
            blobs = [node.object, *node.properties, node.transform, node.animation]
            out += [base64.b64encode(b).decode("ascii") for b in blobs if b is not None]
        return out


def _visualizer(model):
    """Pinocchio's MeshcatVisualizer over the URDF visuals of ``model`` (a UVMSModel)."""
    from pinocchio.visualize import MeshcatVisualizer

    from .robot_visuals import visual_model

    return MeshcatVisualizer(model.pin_model, None, visual_model(model))


def _draw_scene(vis, run: Run, center: np.ndarray) -> None:
    import meshcat.geometry as mg
    import meshcat.transformations as tf

    from hqp import robots

    cols = run.columns
    # seafloor height field around everything the run visits
    lo = np.array([cols["x"].min(), cols["y"].min()]) - FLOOR_MARGIN_M
    hi = np.array([cols["x"].max(), cols["y"].max()]) + FLOOR_MARGIN_M
    gx, gy = np.meshgrid(*(np.linspace(lo[k], hi[k], FLOOR_GRID) for k in range(2)))
    gz = robots.Seafloor().height(gx, gy)
    vertices = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
    n = FLOOR_GRID
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    faces = np.vstack(
        [
            np.column_stack([a.ravel(), b.ravel(), d.ravel()]),
            np.column_stack([a.ravel(), d.ravel(), c.ravel()]),
        ]
    )
    floor_mat = mg.MeshLambertMaterial(color=FLOOR_COLOR)
    vis["scene/seafloor"].set_object(mg.TriangularMeshGeometry(vertices, faces), floor_mat)
    if run.scenario.robot == "dexrov":
        pipe = mg.Cylinder(PIPE_LENGTH_M, robots.PIPE_RADIUS)  # meshcat: axis along y
        vis["scene/pipe"].set_object(pipe, mg.MeshLambertMaterial(color=PIPE_COLOR))
        T = tf.translation_matrix(robots.PIPE_CENTER) @ tf.rotation_matrix(np.pi / 2, [0, 0, 1])
        vis["scene/pipe"].set_transform(T)
    else:
        rock = mg.Sphere(robots.ROCK_RADIUS)
        vis["scene/rock"].set_object(rock, mg.MeshLambertMaterial(color=ROCK_COLOR))
        vis["scene/rock"].set_transform(tf.translation_matrix(robots.ROCK_CENTER))
    for name, T in _goal_frames(run.scenario).items():
        vis[f"scene/goals/{name}"].set_object(mg.triad(0.5))
        vis[f"scene/goals/{name}"].set_transform(T)
    tool = np.vstack([cols["tool_x"], cols["tool_y"], cols["tool_z"]])
    path = mg.Line(mg.PointsGeometry(tool), mg.LineBasicMaterial(color=PATH_COLOR, linewidth=2))
    vis["scene/tool_path"].set_object(path)
    vis.set_transform(tf.translation_matrix(-center))  # the viewer orbits its origin


def _goal_frames(sc: Scenario) -> dict[str, np.ndarray]:
    """World poses of the scenario's goals: vehicle and tool goal frames, and target points."""
    from hqp import robots

    frames = {}
    for name, (_kind, params) in sc.tasks.items():
        if "goal" in params:
            g = np.asarray(params["goal"], float)
            frames[name] = robots.homogeneous(robots.rot(*g[3:]), g[:3])
        elif "goal_position" in params:
            rpy = params.get("goal_rpy", [0.0, 0.0, 0.0])
            frames[name] = robots.homogeneous(robots.rot(*rpy), params["goal_position"])
        elif "target" in params and isinstance(params["target"], list):
            frames[name] = robots.homogeneous(np.eye(3), params["target"])
    return frames


def _camera(vis, extent: float) -> None:
    """Camera beside and above the scene centre (:data:`CAMERA_DIRECTION`). The camera node is
    three.js's y-up frame under meshcat's z-up world: world offset (x, y, z) is (x, z, −y)."""
    r = max(CAMERA_MIN_DISTANCE_M, CAMERA_EXTENT_FACTOR * extent)
    offset_world = np.array(CAMERA_DIRECTION) * r
    position = [offset_world[0], offset_world[2], -offset_world[1]]
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(v) for v in position])


def record_pane(run: Run, stride: int) -> tuple[_Recorder, int, float]:
    """The meshcat commands of one run's pane, its number of frames and frame rate."""
    import meshcat
    from meshcat.animation import Animation

    from hqp import robots

    cols = run.columns
    model = robots.load(run.scenario.robot, arm=run.scenario.arm or "maris")
    n_arm = model.n_arm
    missing = [c for c in schema.joints(n_arm) if c not in cols]
    if missing:
        raise ReplayError(f"{run.folder}: trajectory has no joint column(s) {missing}")
    recorder = _Recorder()
    vis = meshcat.Visualizer(window=recorder)
    points = np.vstack(  # everything the run visits: vehicle origin and tool
        [np.column_stack([cols[f"{p}x"], cols[f"{p}y"], cols[f"{p}z"]]) for p in ("", "tool_")]
    )
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    extent = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))  # bbox diagonal
    _draw_scene(vis, run, center)
    _camera(vis, extent)
    for hidden in ("/Grid", "/Axes"):  # meshcat's floor grid sits at z = 0, far above ours
        vis[hidden].set_property("visible", False)
    viz = _visualizer(model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName="robot")
    steps = np.arange(0, cols["t"].size, stride)
    dt = float(np.median(np.diff(cols["t"]))) if cols["t"].size > 1 else run.scenario.dt
    fps = 1.0 / (stride * dt)
    anim = Animation(default_framerate=fps)
    eta_cols = [cols[k] for k in ("x", "y", "z", "roll", "pitch", "yaw")]
    q_cols = [cols[c] for c in schema.joints(n_arm)]
    for frame, i in enumerate(steps):
        q_pin = model.pinocchio_configuration([c[i] for c in eta_cols], [c[i] for c in q_cols])
        viz.viewer = anim.at_frame(vis, frame)  # display() writes this frame's placements
        viz.display(q_pin)
    viz.viewer = vis
    viz.display(model.pinocchio_configuration([c[0] for c in eta_cols], [c[0] for c in q_cols]))
    vis.set_animation(anim, play=False)
    return recorder, steps.size, fps


# ---- the page ------------------------------------------------------------------------------


def write_replay(
    folders: list[Path], out: Path, stride: int = 1, scenario: str | None = None
) -> ReplayPage:
    """Write the replay page of one run, or two side by side, to ``out``."""
    if stride < 1:
        raise hqp.ConfigurationError(f"stride must be at least 1, got {stride}")
    runs = [read_run(f, scenario) for f in folders]
    _require_meshcat()
    panes, frames, fps = [], 0, 0.0
    for k, run in enumerate(runs):
        recorder, n, rate = record_pane(run, stride)
        steps = np.arange(0, run.columns["t"].size, stride)
        panes.append(
            {
                "title": f"{run.scenario.name} — {run.solver}",
                "commands": recorder.commands(),
                "frames": int(n),
                "fps": rate,
                "t": [float(run.columns["t"][i]) for i in steps],
                "action": [run.actions[i] for i in steps],
            }
        )
        if k == 0:
            frames, fps = int(n), rate
    html = _page(panes)
    try:
        out.write_text(html, encoding="utf-8")
    except OSError as exc:
        raise hqp.ConfigurationError(f"cannot write {out}: {exc}") from None
    return ReplayPage(frames=frames, fps=fps, size_mb=len(html.encode()) / 1e6)


def _require_meshcat() -> None:
    try:
        with warnings.catch_warnings():  # meshcat imports pyzmq's deprecated ioloop module
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat  # noqa: F401
    except ImportError:
        raise hqp.ConfigurationError(
            "hqp replay needs meshcat: pip install 'hqp[replay]' (or pip install meshcat)"
        ) from None


def _page(panes: list[dict]) -> str:
    viewer_js = (resources.files("meshcat") / "viewer" / "dist" / "main.min.js").read_text()
    template = (resources.files(__package__) / "replay_page.html").read_text()
    data = json.dumps(panes).replace("</", "<\\/")  # keep the JSON inert inside <script>
    return template.replace("/*MESHCAT_JS*/", viewer_js).replace("/*PANES_JSON*/null", data)
