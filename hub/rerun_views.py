"""The pieces every motionhub Rerun recording is built from, so that a report explains itself when it opens.

- ``Plot``: one plot panel, the series under an entity path, titled with what it shows, its unit and a
  short line of what is good ("lower is more natural"); its series carry names (``SeriesLines``), never
  bare indices.
- ``log_skeleton`` / ``log_label``: a creature in one colour with a 3D label saying what it is; when its
  motion ends before the others' its joints are cleared and its label says "ended at X s" (motions of
  different lengths share one timeline; nothing loops).
- ``eye_on``: a 3D camera framed on what is drawn (the motions' extents), looking across the side-by-side
  layout the suites use.
- ``layout``: the blueprint: the 3D view, a text view with the description or results and the legend,
  the plots (only those with data), side panels collapsed, the ``time`` timeline selected.

Colours: the Okabe-Ito palette (distinguishable with the common colour-vision deficiencies), then four of
Paul Tol's; an item and the plot series of the same name share a colour, other series take colours no item has.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "log_overlay",
    "PALETTE",
    "COLOUR_NAMES",
    "TRACKER_COLOUR",
    "robot_extent",
    "Plot",
    "colour",
    "eye_on",
    "layout",
    "log_label",
    "group_series",
    "log_plots",
    "log_series",
    "log_skeleton",
]

PALETTE = (
    (230, 159, 0),  # orange
    (86, 180, 233),  # sky blue
    (0, 158, 115),  # bluish green
    (204, 121, 167),  # reddish purple
    (213, 94, 0),  # vermillion
    (0, 114, 178),  # blue
    (240, 228, 66),  # yellow
    (150, 150, 150),  # grey
    (230, 230, 230),  # white
    (68, 170, 153),  # teal (Paul Tol's muted scheme from here on)
    (153, 153, 51),  # olive
    (136, 34, 85),  # wine
)
COLOUR_NAMES = (
    "orange",
    "sky blue",
    "green",
    "purple",
    "vermillion",
    "blue",
    "yellow",
    "grey",
    "white",
    "teal",
    "olive",
    "wine",
)
TRACKER_COLOUR = (0, 200, 80)
LEGEND_MAX_SERIES = 8  # above this the legend would cover the plot: names show on hover


def colour(k: int) -> tuple[int, int, int]:
    return PALETTE[k % len(PALETTE)]


@dataclass(frozen=True)
class Plot:
    """A plot panel: every series logged under ``origin``, one per name.

    ``lanes``: state series (contacts) drawn as offset lanes, series k at k + value * 0.8, so that four
    paws read as four bars instead of overlapping steps.
    """

    origin: str
    title: str
    unit: str
    reading: str = ""
    lanes: bool = False

    @property
    def name(self) -> str:
        return f"{self.title} [{self.unit}]" + (f" ({self.reading})" if self.reading else "")

    def view(self, series: int):
        import rerun.blueprint as rrb

        legend = rrb.PlotLegend(corner="RightTop", visible=series <= LEGEND_MAX_SERIES)
        return rrb.TimeSeriesView(origin=self.origin, name=self.name, plot_legend=legend)


def _times(n: int, fps: float):
    import rerun as rr

    return [rr.TimeColumn("frame", sequence=np.arange(n)), rr.TimeColumn("time", duration=np.arange(n) / fps)]


def log_series(rec, path: str, values: np.ndarray, fps: float, name: str, rgb: tuple[int, int, int]) -> None:
    """One named, coloured scalar series at ``path`` (static ``SeriesLines``, values on ``frame`` and ``time``)."""
    import rerun as rr

    values = np.asarray(values, dtype=np.float64)
    rec.log(path, rr.SeriesLines(names=[name], colors=[rgb], widths=[1.5]), static=True)
    rec.send_columns(path, indexes=_times(len(values), fps), columns=rr.Scalars.columns(scalars=values))


def group_series(plots: list[Plot], series: dict[str, np.ndarray]) -> dict[Plot, list[str]]:
    """Plot -> the paths of ``series`` under it, in order; a series under no plot is a ``ValueError``."""
    grouped: dict[Plot, list[str]] = {p: [] for p in plots}
    for path in series:
        plot = next((p for p in plots if path.startswith(p.origin + "/")), None)
        if plot is None:
            raise ValueError(f"series {path!r} is under no plot: add a Plot for it")
        grouped[plot].append(path)
    return grouped


def log_plots(rec, grouped: dict[Plot, list[str]], series: dict, fps: float, named: dict | None = None) -> None:
    """Every series of ``series`` (path -> values) under its plot (``group_series``), named after its path's last
    part, coloured as the item of that name in ``named`` or else by a palette colour that no such item has."""
    named = named or {}
    free = [c for c in PALETTE if c not in named.values()] or list(PALETTE)
    for plot, paths in grouped.items():
        unnamed = [p for p in paths if p.rpartition("/")[2] not in named]
        for lane, path in enumerate(paths):
            name = path.rpartition("/")[2]
            values = np.asarray(series[path], dtype=np.float64)
            values = lane + 0.8 * values if plot.lanes else values
            rgb = named[name] if name in named else free[unnamed.index(path) % len(free)]
            log_series(rec, path, values, fps, name, rgb)


def log_label(
    rec, path: str, anchors: np.ndarray, fps: float, text: str, rgb: tuple[int, int, int], end_s: float | None
) -> None:
    """A 3D text label at ``anchors`` (T, 3) per frame; from ``end_s`` on it says the motion ended and stays put."""
    import rerun as rr

    anchors = np.asarray(anchors, dtype=np.float32)
    n = len(anchors)
    rec.log(path, rr.Points3D.from_fields(colors=[rgb], radii=[0.0], show_labels=True), static=True)
    rec.send_columns(
        path,
        indexes=_times(n, fps),
        columns=rr.Points3D.columns(positions=anchors, labels=[text] * n).partition(np.ones(n, dtype=np.int32)),
    )
    if end_s is not None:
        rec.set_time("time", duration=end_s)
        rec.set_time("frame", sequence=n)
        rec.log(path, rr.Points3D(anchors[-1:], labels=[f"{text} (ended at {end_s:.1f} s)"]))


def log_overlay(rec, item: dict) -> None:
    """Lines and points drawn beside the motions (footsteps, planned paths, a ZMP): ``item`` has ``path``, ``color``
    (RGB), ``radius`` (m), ``fps``, and any of ``static_strips`` (polylines (N_k, 3) drawn throughout),
    ``strips`` (per frame, a list of polylines: what changes over time) and ``points`` (per frame, (M, 3))."""
    import rerun as rr

    rgb, radius = tuple(item["color"]), item.get("radius", 0.005)
    if item.get("static_strips"):
        strips = [np.asarray(s, dtype=np.float32) for s in item["static_strips"]]
        rec.log(item["path"], rr.LineStrips3D(strips, colors=[rgb], radii=[radius]), static=True)
    for key, archetype in (("strips", rr.LineStrips3D), ("points", rr.Points3D)):
        frames = item.get(key)
        if frames is None:
            continue
        path = f"{item['path']}/{key}"
        rec.log(path, archetype.from_fields(colors=[rgb], radii=[radius]), static=True)
        if key == "strips":
            flat = [np.asarray(s, dtype=np.float32) for f in frames for s in f]
            columns = rr.LineStrips3D.columns(strips=flat).partition([len(f) for f in frames])
        else:
            columns = rr.Points3D.columns(positions=np.concatenate([np.reshape(f, (-1, 3)) for f in frames])).partition(
                [len(np.reshape(f, (-1, 3))) for f in frames]
            )
        rec.send_columns(path, indexes=_times(len(frames), item["fps"]), columns=columns)


def log_skeleton(
    rec,
    path: str,
    parents: list[int],
    positions: np.ndarray,
    fps: float,
    *,
    label: str,
    rgb: tuple[int, int, int],
    trackers: np.ndarray | None = None,
    ends: bool = False,
) -> None:
    """A skeleton (T, J, 3) m at ``path``: joints, bones, optional VR trackers (T, K, 3), a label above its head.

    ``ends``: the motion is shorter than the recording: its joints are cleared after the last frame.
    """
    import rerun as rr

    n, times = len(positions), _times(len(positions), fps)
    children, bone_parents = np.array([(j, p) for j, p in enumerate(parents) if p >= 0]).T
    finite = np.isfinite(positions).all(axis=-1)  # (T, J)
    rec.log(f"{path}/joints", rr.Points3D.from_fields(colors=[rgb], radii=[0.012]), static=True)
    rec.log(f"{path}/bones", rr.LineStrips3D.from_fields(colors=[rgb], radii=[0.006]), static=True)
    rec.send_columns(
        f"{path}/joints",
        indexes=times,
        columns=rr.Points3D.columns(positions=positions[finite]).partition(finite.sum(1)),
    )
    drawn = finite[:, children] & finite[:, bone_parents]  # (T, B)
    strips = np.stack([positions[:, bone_parents], positions[:, children]], axis=2)[drawn]  # (N, 2, 3)
    rec.send_columns(
        f"{path}/bones",
        indexes=times,
        columns=rr.LineStrips3D.columns(strips=strips.astype(np.float32)).partition(drawn.sum(1)),
    )
    if trackers is not None:
        ok = np.isfinite(trackers).all(axis=-1)
        rec.log(f"{path}/trackers", rr.Points3D.from_fields(colors=[TRACKER_COLOUR], radii=[0.025]), static=True)
        rec.send_columns(
            f"{path}/trackers", indexes=times, columns=rr.Points3D.columns(positions=trackers[ok]).partition(ok.sum(1))
        )
    end_s = len(positions) / fps if ends else None
    if ends:
        rec.set_time("time", duration=end_s)
        rec.set_time("frame", sequence=n)
        rec.log(path, rr.Clear(recursive=True))
    log_label(rec, f"{path}_label", _head_anchor(positions), fps, label, rgb, end_s)


def _head_anchor(positions: np.ndarray) -> np.ndarray:
    """Per frame, 25 cm above the highest joint, over the joints' middle."""
    top = np.nanmax(positions[..., 2], axis=1)
    middle = np.nanmean(positions[..., :2], axis=1)
    anchor = np.concatenate([middle, top[:, None] + 0.25], axis=1)
    return np.where(np.isfinite(anchor), anchor, 0.0)


def robot_extent(base_positions: np.ndarray, reach: float = 0.6) -> np.ndarray:
    """Points that bound a robot moved along ``base_positions`` (T, 3): ``reach`` m around its base, down to the ground."""
    base = np.asarray(base_positions, dtype=np.float64)
    return np.concatenate(
        [base + [0.0, 0.0, reach], base - [reach, reach, 0.0], base + [reach, reach, 0.0], base * [1, 1, 0]]
    )


def eye_on(points: np.ndarray, fov_deg: float = 50.0):
    """An orbit camera that has every point of ``points`` (N, 3) in view (Z up).

    The suites and views put creatures side by side along Y, facing X: the camera looks at them from the front,
    15 degrees to their right and 18 degrees above, at the centre of the points' box (0.5-99.5 percentiles, down
    to the ground), back far enough that the box's bounding sphere nearly fills the vertical field of view.
    """
    import rerun.blueprint as rrb

    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    points = points[np.isfinite(points).all(axis=1)]
    if len(points) == 0:
        points = np.array([[-1.0, -1.0, 0.0], [1.0, 1.0, 1.0]])
    low, high = np.percentile(points, 0.5, axis=0), np.percentile(points, 99.5, axis=0)
    low[2] = min(low[2], 0.0)  # the ground is part of the picture
    target, extent = (low + high) / 2, high - low
    radius = max(float(np.linalg.norm(extent)) / 2, 0.5)
    azimuth, elevation = np.radians(-15.0), np.radians(18.0)  # from the front (+X), a little to the right
    direction = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    distance = 0.85 * radius / np.tan(np.radians(fov_deg) / 2)
    return rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital, position=target + distance * direction, look_target=target, eye_up=[0, 0, 1]
    )


def layout(
    *,
    text: str,
    text_name: str,
    space: str,
    eye,
    hidden: list[str],
    plots: dict[Plot, list[str]],
    space_name: str = "motions",
):
    """The blueprint: 3D view over text (left), the plots with series (right; ``group_series``); ``hidden``
    entities start invisible."""
    import rerun.blueprint as rrb

    spatial = rrb.Spatial3DView(
        origin=space,
        name=space_name,
        eye_controls=eye,
        overrides={path: rrb.EntityBehavior(visible=False) for path in hidden},
    )
    left = rrb.Vertical(spatial, rrb.TextDocumentView(origin=text, name=text_name), row_shares=[3, 2])
    views = [plot.view(len(paths)) for plot, paths in plots.items() if paths]
    body = rrb.Horizontal(left, rrb.Vertical(*views), column_shares=[3, 2]) if views else left
    return rrb.Blueprint(
        body,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="time"),
    )


def read_back(rrd, which: str = "first") -> tuple[list[dict], dict[str, dict]]:
    """What a viewer opening ``rrd`` gets: the default blueprint's views (``class``, ``name``, ``origin``,
    ``hidden``: entities made invisible) and, per entity of the recording, each component's ``which`` ("first" or
    "last") logged value; static data as the viewer takes it: the last written."""
    from rerun.experimental import RrdReader

    reader = RrdReader(str(rrd))
    views: dict[str, dict] = {}
    for entry in reader.blueprints()[-1:]:
        for chunk in reader.store(store=entry).stream().to_chunks():
            path, row = chunk.entity_path, chunk.to_record_batch().to_pydict()
            if path.startswith("/view/") and path.count("/") == 2:
                views.setdefault(path, {"hidden": []}).update(
                    {
                        "class": row["ViewBlueprint:class_identifier"][-1][0],
                        "name": (row.get("ViewBlueprint:display_name") or [[None]])[-1][0],
                        "origin": row["ViewBlueprint:space_origin"][-1][0],
                    }
                )
            elif "/ViewContents/overrides/" in path and row.get("EntityBehavior:visible", [[True]])[-1] == [False]:
                view, _, hidden = path.partition("/ViewContents/overrides/")
                views.setdefault(view, {"hidden": []})["hidden"].append(hidden.removesuffix("/visualizers"))
    data: dict[str, dict] = {}
    for chunk in reader.store().stream().to_chunks():
        row = chunk.to_record_batch().to_pydict()
        found = data.setdefault(chunk.entity_path, {})
        for name, values in row.items():
            if ":" in name and values and (which == "last" or chunk.is_static or name not in found):
                found[name] = values[-1] if which == "last" or chunk.is_static else values[0]
    return list(views.values()), data


def layout_problems(rrd, robots: dict[str, tuple] | None = None) -> list[str]:
    """What would keep the recording ``rrd`` from explaining itself on opening, as sentences (none: it is fine).

    Checked: a text view with a document; no view whose entities have no data; plot series named (``SeriesLines``
    names, not bare indices); for each robot ``path -> (urdf, package_path)``, every mesh logged at its URDF scale
    times the unit its file declares, and the collision geometry hidden in every 3D view.
    """
    from hub.rerun_robot import mesh_poses

    views, data = read_back(rrd)
    problems = []
    texts = [v for v in views if v["class"] == "TextDocument"]
    if not any(_under(data, v["origin"], "TextDocument:text") for v in texts):
        problems.append("no text view shows a document")
    for view in views:
        if not any(_under(data, view["origin"], "")):
            problems.append(f"view {view['name']!r} ({view['origin']}) has no data")
        if view["class"] == "TimeSeries":
            for path, components in _under(data, view["origin"], "Scalars:scalars"):
                names = components.get("SeriesLines:names") or []
                if not names or any(n.isdigit() or "[" in n for n in names):
                    problems.append(f"series {path} is not named ({names})")
    for path, (urdf, package_path) in (robots or {}).items():
        for pose in mesh_poses(urdf, package_path):
            entity = next(
                (
                    e
                    for e in data
                    if e.startswith(f"/{path}/{pose.kind}_geometries/")
                    and e.endswith(f"/{pose.link}/{pose.kind}_{pose.index}")
                ),
                None,
            )
            scale = data.get(entity, {}).get("InstancePoses3D:scales")
            if scale is None or not np.allclose(scale[0], pose.scale):
                problems.append(
                    f"{path}: mesh {pose.file.name} of {pose.link} logged at scale {scale}, not {pose.scale}"
                )
        for view in (v for v in views if v["class"] == "3D"):
            if f"{path}/collision_geometries".removeprefix("/") not in [h.removeprefix("/") for h in view["hidden"]]:
                problems.append(f"{path}: collision geometry shown in view {view['name']!r}")
    return problems


def _under(data: dict[str, dict], origin: str, component: str) -> list[tuple[str, dict]]:
    root = "/" + origin.strip("/")
    return [
        (path, components)
        for path, components in data.items()
        if (path == root or path.startswith(root.rstrip("/") + "/")) and any(component in c for c in components)
    ]
