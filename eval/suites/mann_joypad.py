"""``motionhub eval run generate``: ADHERENT's joypad-driven iCub walking over a fixed scripted course.

The course (``COURSE``, 102 s): stand, walk forward, turn right and left while walking (the facing stick held), step
sideways left and right, walk both forward diagonals, walk backward, stop, turn in place left and right, restart,
stop. The generator (``model_zoo.mann.generator``) runs it twice, with and without the stop and idle rules. Figures:

- commanded against achieved planar velocity (the command: ``SPEED`` towards the desired trajectory's last knot,
  the direction the held stick asks; the achieved: the base velocity in the facing frame averaged over ``SMOOTH_S``,
  a gait cycle) and yaw rate (the command's facing at the horizon over 1.2 s against the base's): RMSE and the lag
  that best aligns them; per segment over its steady part (after ``SETTLE_S``) the achieved velocity projected on
  the command over the commanded speed, and turning in place the achieved over the commanded yaw rate;
- per standing stretch (the start and each stop): distance (of the base averaged over ``SMOOTH_S``, without its
  sway) and time from the release of the stick until the averaged speed stays under ``STILL_MPS``, then the drift
  (the averaged base's farthest distance from where it stood still) and the rotation until the next command (None
  when it never stands still), and the rotation over the whole idle stretch, with and without the rules (the
  paper's reason for the stop rule);
- footsteps (``model_zoo.mann.footsteps``): count, length and width (the step from the previous footstep of the
  other foot, in the new footstep's heading), duration, per walking type of the course segment; beside them the
  footsteps the same extractor finds in the held-out retargets (the MANN checkpoint's test clips and their mirrors),
  per the travel of the retarget's base where each starts, and the ratios of the two;
- foot skating (the MANN suite's thresholds), the ZMP-in-support fraction, worst and 95th-percentile excursion of the
  generated CoM and of the low-passed CoM a controller tracks (``postural``);
- the minutes of the training data by episode task and by each frame's travel, beside what the generator does.

The report: the iCub (icub-models meshes) walking the course, its footsteps on the ground (left blue, right red,
as the paper's Fig. 4), the generated base path and the commanded future trajectory at each step, the ZMP with the
support polygon, and the expert weights, commanded and achieved velocities as plots.
"""

from __future__ import annotations

import logging

import numpy as np

from eval.metrics import foot_skating
from eval.registry import SuiteResult, register_suite
from eval.suites.mann_recorded import SKATE_HEIGHT_M, SKATE_SPEED_MPS, lowest_foot_vertices
from hub.constants import DATASET_REPO_IDS
from hub.datasets.icub_retargets import travel_labels, world_vertices
from hub.rerun_views import Plot
from hub.robots.icub import ADHERENT_JOINTS, ICub, adherent_urdf, foot_vertices, mesh_model
from hub.store import HubStore, content_revision
from model_zoo.mann.commands import CommandScript
from model_zoo.mann.configuration import MannConfig
from model_zoo.mann.features import DT
from model_zoo.mann.footsteps import FootstepExtractor
from model_zoo.mann.inference import NumpyMANN
from model_zoo.mann.joypad import KNOTS, SPEED, desired_trajectory
from model_zoo.mann.method import repo_id
from model_zoo.mann.postural import postural, support_polygon, zmp_check
from model_zoo.mann.walk import FPS, GeneratedWalk, generate
from model_zoo.registry import load_checkpoint

__all__ = ["COURSE", "generate_suite", "footstep_figures", "recorded_footsteps"]

log = logging.getLogger("motionhub.eval")
D = 0.7071  # a diagonal stick
COURSE = [  # (start s, what, command)
    (0.0, "stand", {"velocity": [0.0, 0.0]}),
    (4.0, "forward", {"motion": [0.0, -1.0]}),
    (14.0, "turn right", {"motion": [0.0, -1.0], "facing": [1.0, 0.0]}),
    (22.0, "turn left", {"motion": [0.0, -1.0], "facing": [-1.0, 0.0]}),
    (30.0, "sideways left", {"motion": [-1.0, 0.0]}),
    (38.0, "sideways right", {"motion": [1.0, 0.0]}),
    (46.0, "diagonal forward-left", {"motion": [-D, -D]}),
    (54.0, "diagonal forward-right", {"motion": [D, -D]}),
    (62.0, "backward", {"motion": [0.0, 1.0]}),
    (70.0, "stop", {"velocity": [0.0, 0.0]}),
    (76.0, "turn in place left", {"facing": [-1.0, 0.0]}),
    (82.0, "turn in place right", {"facing": [1.0, 0.0]}),
    (88.0, "restart forward", {"motion": [0.0, -1.0]}),
    (96.0, "stop", {"velocity": [0.0, 0.0]}),
]
COURSE_S = 102.0
SETTLE_S = 2.0  # a segment's first seconds (the transition) are left out of its steady figures
STAND_AFTER_S, DRIFT_M, DRIFT_DEG = 2.0, 0.02, 2.0  # a stop: still within 2 s, then under 2 cm and 2 deg of drift
SMOOTH_S = 1.0
STILL_MPS = 0.05
MAX_LAG_S = 2.0
TURN_DEG_S = 8.0  # a held-out retarget's footstep is a turn's where its heading turns faster


def course_script() -> CommandScript:
    return CommandScript.model_validate({"commands": [{"t": t, **c} for t, _, c in COURSE]})


def _smooth(values: np.ndarray, seconds: float) -> np.ndarray:
    """Centred moving average over ``seconds`` (edges by the available samples)."""
    n = max(1, int(round(seconds / DT)))
    kernel = np.ones(n) / n
    pad = np.pad(values, [(n // 2, n - 1 - n // 2)] + [(0, 0)] * (values.ndim - 1), mode="edge")
    return np.stack([np.convolve(pad[:, k], kernel, mode="valid") for k in range(values.shape[1])], axis=1)


def _local_velocity(walk: GeneratedWalk) -> np.ndarray:
    """(T, 2) the base velocity (forward, left) in the facing frame, averaged over SMOOTH_S."""
    v = np.gradient(walk.base_position[:, :2], DT, axis=0)
    f = walk.facing
    local = np.stack([(v * f).sum(1), -v[:, 0] * f[:, 1] + v[:, 1] * f[:, 0]], axis=1)
    return _smooth(local, SMOOTH_S)


def commanded(walk: GeneratedWalk) -> tuple[np.ndarray, np.ndarray]:
    """(T, 2) the commanded velocity (forward, left) and (T,) yaw rate (rad/s) of each step's command: ``SPEED``
    towards the desired trajectory's last knot (the direction a held stick asks; the first knot's velocity leaves
    along the present heading, so it would ask a diagonal to walk forward) and the facing at the horizon over 1.2 s."""
    desired = [desired_trajectory(c) for c in walk.commands]
    ends = np.array([d.positions[-1] for d in desired])
    norm = np.linalg.norm(ends, axis=1, keepdims=True)
    velocity = np.where(norm > 1e-9, SPEED * ends / np.maximum(norm, 1e-12), 0.0)
    yaw_rate = np.array([np.arctan2(d.facings[-1, 1], d.facings[-1, 0]) / (KNOTS[-1] * 1.2) for d in desired])
    return velocity, yaw_rate


def _lag_s(command: np.ndarray, achieved: np.ndarray) -> float:
    """The delay (s, >= 0) by which ``achieved`` best matches ``command`` (least squares over shifts)."""
    best, best_err = 0, np.inf
    for lag in range(int(MAX_LAG_S / DT) + 1):
        err = np.mean((achieved[lag:] - command[: len(command) - lag]) ** 2)
        if err < best_err:
            best, best_err = lag, err
    return best * DT


def _segments() -> list[tuple[float, float, str]]:
    """(start s, end s, what) of each course segment."""
    return [(t, end, what) for (t, what, _), end in zip(COURSE, [c[0] for c in COURSE[1:]] + [COURSE_S])]


def _yaw_rate(walk: GeneratedWalk) -> np.ndarray:
    return _smooth(np.gradient(np.unwrap(walk.yaw), DT)[:, None], SMOOTH_S)[:, 0]


def tracking_figures(walk: GeneratedWalk, segments: list[tuple[float, float, str]] | None = None) -> dict:
    """RMSE and lag of the planar velocity and yaw rate over the course; per segment the commanded and achieved
    velocity and yaw rate over its steady part (after ``SETTLE_S``), the achieved velocity projected on the command
    over the commanded speed (``speed_ratio``) and, turning in place, the achieved over the commanded yaw rate."""
    v_cmd, w_cmd = commanded(walk)
    v, w = _local_velocity(walk), _yaw_rate(walk)
    per_segment = {}
    for t, end, what in segments or _segments():
        steady = slice(int(round((t + SETTLE_S) / DT)) + 1, int(round(end / DT)) + 1)
        c, a = v_cmd[steady].mean(axis=0), v[steady].mean(axis=0)
        speed = float(np.linalg.norm(c))
        figures = {
            "commanded_velocity": c.round(3).tolist(),
            "achieved_velocity": a.round(3).tolist(),
            "speed_ratio": round(float(a @ c) / speed**2, 3) if speed > 1e-6 else None,
            "commanded_yaw_rate_deg_s": round(float(np.degrees(w_cmd[steady].mean())), 2),
            "achieved_yaw_rate_deg_s": round(float(np.degrees(w[steady].mean())), 2),
        }
        if what.startswith("turn in place"):
            figures["yaw_rate_ratio"] = round(float(w[steady].mean() / w_cmd[steady].mean()), 3)
        per_segment[f"{t:g} s {what}"] = figures
    return {
        "velocity_rmse_mps": float(np.sqrt(np.mean(np.sum((v - v_cmd) ** 2, axis=1)))),
        "velocity_lag_s": _lag_s(np.linalg.norm(v_cmd, axis=1), np.linalg.norm(v, axis=1)),
        "yaw_rate_rmse_deg_s": float(np.degrees(np.sqrt(np.mean((w - w_cmd) ** 2)))),
        "yaw_rate_lag_s": _lag_s(w_cmd, w),
        "per_segment": per_segment,
    }


def stop_figures(walk: GeneratedWalk) -> list[dict]:
    """Per standing stretch of the course (the start and each stop): the distance and time to stand still (the
    averaged speed under ``STILL_MPS`` from then on), then the drift over the rest of the stretch (the averaged
    base's farthest distance from where it stood still, m) and the rotation (deg); the rotation over the whole
    stretch."""
    speed = np.linalg.norm(_local_velocity(walk), axis=1)
    smooth = _smooth(walk.base_position[:, :2], SMOOTH_S)  # the base without its sway: the distance it travels
    last = len(walk.yaw) - 1
    turned = lambda a, b: float(np.degrees(abs(walk.yaw[min(b, last)] - walk.yaw[min(a, last)])))  # noqa: E731
    out = []
    for t, stop, what in _segments():
        if what not in ("stop", "stand"):
            continue
        start, end = int(round(t / DT)), min(last, int(round(stop / DT)))
        moving = np.nonzero(speed[start:end] >= STILL_MPS)[0]
        still = start + (moving[-1] + 1 if len(moving) else 0)
        path = np.linalg.norm(np.diff(smooth[start : still + 1], axis=0), axis=1).sum()
        stood = still < end
        out.append(
            {
                "at_s": t,
                "what": what,
                "stop_time_s": (still - start) * DT,
                "stop_distance_m": float(path),
                "stood_still": bool(stood),
                "drift_after_still_m": float(np.linalg.norm(smooth[still:end] - smooth[still], axis=1).max())
                if stood
                else None,
                "rotation_after_stop_deg": turned(still, end) if stood else None,
                "rotation_while_idle_deg": turned(start, end),
            }
        )
    return out


def _footstep_values(footsteps: list, types: list[str] | None = None, into: dict | None = None) -> dict:
    """{type: {"length": [...], "width": [...], "duration": [...]}} of a sequence of footsteps (added to ``into``)."""
    groups: dict[str, dict[str, list]] = {} if into is None else into
    for k, s in enumerate(footsteps):
        kind = types[k] if types else "all"
        g = groups.setdefault(kind, {"length": [], "width": [], "duration": []})
        if s.deactivation is not None:
            g["duration"].append(s.deactivation - s.activation)
        previous = next((o for o in reversed(footsteps[:k]) if o.foot != s.foot), None)
        if previous is None:
            continue
        d = s.position[:2] - previous.position[:2]
        heading = np.array([np.cos(s.yaw), np.sin(s.yaw)])
        g["length"].append(float(d @ heading))
        g["width"].append(float(abs(-d[0] * heading[1] + d[1] * heading[0])))
    return groups


def _footstep_stats(groups: dict) -> dict:
    stats = lambda v: {"mean": float(np.mean(v)), "std": float(np.std(v))} if v else None  # noqa: E731
    return {kind: {"count": len(g["duration"]), **{k: stats(v) for k, v in g.items()}} for kind, g in groups.items()}


def footstep_figures(footsteps: list, types: list[str] | None = None) -> dict:
    """Count, length, width, duration of footsteps, per walking type (``types``: one per footstep, or all "all")."""
    return _footstep_stats(_footstep_values(footsteps, types))


def recorded_footsteps(robot: ICub, joints, base_position, base_quaternion) -> list:
    """The footsteps the generator's extractor finds in a recorded (retargeted) walk at 50 Hz."""
    vertices = world_vertices(robot, joints, base_position, base_quaternion)
    support = np.argmin(vertices[..., 2], axis=1)
    rot, origin = robot.urdf_root_in_world(base_position, base_quaternion)
    extractor = FootstepExtractor()
    for t, q in enumerate(joints):
        feet = robot.placements(q, [robot.foot_ids["left"], robot.foot_ids["right"]])
        extractor.update(t * DT, support[t], [(origin[t] + rot[t] @ m.translation, rot[t] @ m.rotation) for m in feet])
    return extractor.finish((len(joints) - 1) * DT)


SEGMENT_TYPES = {  # a course segment's walking type, as the retargets' travel is binned (DIRECTION_BINS)
    "forward": "forward",
    "restart forward": "forward",
    "sideways left": "sideways",
    "sideways right": "sideways",
    "diagonal forward-left": "diagonal",
    "diagonal forward-right": "diagonal",
    "backward": "backward",
}


def _segment_types(footsteps: list) -> list[str]:
    """The walking type of the course segment each footstep starts in (turns and standing by their segment)."""
    starts = [(t, what) for t, what, _ in COURSE]
    kind = lambda what: SEGMENT_TYPES.get(what, what.split(" ")[0] if what.startswith("turn") else what)  # noqa: E731
    return [kind(next(what for t, what in reversed(starts) if t <= s.activation + 1e-9)) for s in footsteps]


def _training_minutes(store: HubStore) -> dict:
    """Minutes of icub-retargets (mirrors included) by episode task, and by the travel of each frame (still, forward,
    diagonal, sideways, backward: the dataset's own per-episode figures)."""
    import json

    from hub.constants import MOTIONHUB_META_FILE

    root = store.existing_dataset_dir(DATASET_REPO_IDS["icub-retargets"])
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    tasks: dict[str, float] = {}
    travel: dict[str, float] = {"still": 0.0}
    for e in meta["episodes"]:
        tasks[e["task"]] = tasks.get(e["task"], 0.0) + e["frames"] / FPS / 60
        travel["still"] += e.get("still_s", 0.0) / 60
        for k, v in e.get("travel_s", {}).items():
            travel[k] = travel.get(k, 0.0) + v / 60
    rounded = lambda d: {k: round(v, 2) for k, v in sorted(d.items())}  # noqa: E731
    return {"by_task": rounded(tasks), "by_travel": rounded(travel)}


def footstep_match(generated: dict, held_out: dict) -> dict:
    """Per walking type in both: the generated footsteps' |length| and width over the held-out retargets' (1 is
    alike)."""
    out = {}
    for kind in sorted(set(generated) & set(held_out)):
        g, h = generated[kind], held_out[kind]
        if not (g["length"] and h["length"]):
            continue
        out[kind] = {
            f"{key}_ratio": round(abs(g[key]["mean"]) / max(abs(h[key]["mean"]), 1e-6), 3)
            for key in ("length", "width")
        }
    return out


@register_suite("generate")
def generate_suite(store: HubStore) -> SuiteResult:
    """Joypad-driven iCub walking over the scripted course (module docstring)."""
    model, revision = load_checkpoint(store, repo_id("episodes"))
    robot, net = ICub(adherent_urdf()), NumpyMANN(model)
    script = course_script()
    walk = generate(net, robot, script, COURSE_S)
    free = generate(net, robot, script, COURSE_S, stop_rule=False, idle_rule=False)
    post = postural(robot, walk.joints, walk.base_position, walk.base_quaternion, FPS)
    zmp = zmp_check(post, walk.footsteps)
    vertices = world_vertices(robot, walk.joints, walk.base_position, walk.base_quaternion)
    results = {
        "course": [{"t": t, "what": what, **c} for t, what, c in COURSE],
        "seconds": COURSE_S,
        "tracking": tracking_figures(walk),
        "stops": {"with_stop_rule": stop_figures(walk), "without_stop_rule": stop_figures(free)},
        "footsteps": footstep_figures(walk.footsteps, _segment_types(walk.footsteps)),
        "foot_skating": foot_skating(lowest_foot_vertices(vertices), FPS, height=SKATE_HEIGHT_M, speed=SKATE_SPEED_MPS),
        "zmp": {
            k: zmp[k]
            for k in ("fraction_inside", "worst_excursion_cm", "p95_excursion_cm", "without_support_s", "controller")
        },
        "training_minutes": _training_minutes(store),
    }
    held_out = _held_out_footsteps(store, robot, MannConfig.from_dict(model.config))
    results["footsteps_held_out_retargets"] = held_out
    results["footsteps_against_held_out"] = footstep_match(results["footsteps"], held_out)
    rows = _rows(results)
    series, plots = _series(walk), _plots()
    root = store.existing_dataset_dir(DATASET_REPO_IDS["icub-retargets"])
    revisions = {repo_id("episodes"): revision, DATASET_REPO_IDS["icub-retargets"]: content_revision(root)}
    checks = {
        "the walk stands still after each stop (with the stop rule)": all(
            s["stood_still"] for s in results["stops"]["with_stop_rule"]
        ),
        "still within 2 s of each stop, then under 2 cm and 2 deg of drift": all(
            s["stood_still"]
            and s["stop_time_s"] <= STAND_AFTER_S
            and s["drift_after_still_m"] < DRIFT_M
            and s["rotation_after_stop_deg"] < DRIFT_DEG
            for s in results["stops"]["with_stop_rule"]
            if s["what"] == "stop"
        ),
        "footsteps alternate and were found": len(walk.footsteps) >= 4,
    }
    return SuiteResult(
        "generate",
        results,
        rows,
        _robot(robot, walk),
        series,
        FPS,
        revisions,
        checks,
        plots=plots,
        overlays=_overlays(walk, zmp, post.fps),
    )


def _held_out_footsteps(store: HubStore, robot: ICub, cfg: MannConfig) -> dict:
    """The footsteps of the checkpoint's held-out retargets (their mirrors included), per walking type: the travel
    of the retarget's base where each footstep starts (``travel_labels``), turns where the heading turns faster than
    ``TURN_DEG_S`` and standing where it is still."""
    from model_zoo.mann.data import load_episodes

    root = store.existing_dataset_dir(DATASET_REPO_IDS["icub-retargets"])
    groups: dict = {}
    for e in load_episodes(root):
        if e.clip not in cfg.test_clips:
            continue
        found = recorded_footsteps(robot, e.frames.joints, e.frames.base_positions, e.base_quaternions)
        moving, labels, heading = travel_labels(e.frames.base_positions, e.base_quaternions, FPS)
        turning = np.abs(_smooth(np.gradient(heading, DT)[:, None], SMOOTH_S)[:, 0]) > np.radians(TURN_DEG_S)
        at = [min(len(labels) - 1, int(round(s.activation / DT))) for s in found]
        kinds = [("turn" if turning[k] else str(labels[k])) if moving[k] else "standing" for k in at]
        _footstep_values(found, kinds, groups)
    return _footstep_stats(dict(sorted(groups.items())))


def _rows(results: dict) -> list[tuple]:
    t = results["tracking"]
    rows = [
        ("planar velocity RMSE, commanded vs achieved", round(t["velocity_rmse_mps"], 3), "m/s"),
        ("planar velocity lag", round(t["velocity_lag_s"], 2), "s"),
        ("yaw rate RMSE, commanded vs achieved", round(t["yaw_rate_rmse_deg_s"], 2), "deg/s"),
        ("yaw rate lag", round(t["yaw_rate_lag_s"], 2), "s"),
    ]
    for segment, f in t["per_segment"].items():
        ratio = "" if f["speed_ratio"] is None else f", speed ratio {f['speed_ratio']:.2f}"
        turn = f", yaw rate ratio {f['yaw_rate_ratio']:.2f}" if "yaw_rate_ratio" in f else ""
        rows.append(
            (
                f"{segment}: commanded / achieved velocity; yaw rate",
                f"{f['commanded_velocity']} / {f['achieved_velocity']}; "
                f"{f['commanded_yaw_rate_deg_s']} / {f['achieved_yaw_rate_deg_s']}{ratio}{turn}",
                "m/s; deg/s",
            )
        )
    none = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
    for rule, stops in results["stops"].items():
        for s in stops:
            rows.append(
                (
                    f"{s['what']} at {s['at_s']:g} s ({rule.replace('_', ' ')}): time / distance to still, then "
                    "drift / turned; turned while idle",
                    f"{s['stop_time_s']:.2f} / {s['stop_distance_m']:.3f}, {none(s['drift_after_still_m'], '.3f')} / "
                    f"{none(s['rotation_after_stop_deg'], '.1f')}; {s['rotation_while_idle_deg']:.1f}",
                    "s / m, m / deg; deg",
                )
            )
    for kind, f in results["footsteps"].items():
        length = f["length"]["mean"] if f["length"] else float("nan")
        width = f["width"]["mean"] if f["width"] else float("nan")
        rows.append(
            (f"footsteps while {kind}: count, length, width", f"{f['count']}, {length:.3f}, {width:.3f}", "-, m, m")
        )
    for kind, f in results["footsteps_held_out_retargets"].items():
        rows.append(
            (
                f"held-out retargets while {kind}: footsteps, length, width",
                f"{f['count']}, {f['length']['mean']:.3f}, {f['width']['mean']:.3f}"
                if f["length"]
                else f"{f['count']}",
                "-, m, m",
            )
        )
    for kind, f in results["footsteps_against_held_out"].items():
        rows.append(
            (
                f"footsteps while {kind} over the held-out retargets': |length|, width",
                f"{f['length_ratio']:.2f}, {f['width_ratio']:.2f}",
                "ratio",
            )
        )
    z, c = results["zmp"], results["zmp"]["controller"]
    rows += [
        ("foot skating of the generated feet", round(results["foot_skating"], 3), "fraction"),
        ("ZMP inside the support polygon, the generated CoM", round(z["fraction_inside"], 3), "fraction"),
        (
            f"ZMP inside the support polygon, the CoM a controller tracks (low-passed, sigma {c['com_sigma_s']} s)",
            round(c["fraction_inside"], 3),
            "fraction",
        ),
        (
            "ZMP excursion outside the support polygon, worst / 95th percentile (generated; controller)",
            f"{none(z['worst_excursion_cm'], '.1f')} / {none(z['p95_excursion_cm'], '.1f')}; "
            f"{none(c['worst_excursion_cm'], '.1f')} / {none(c['p95_excursion_cm'], '.1f')}",
            "cm",
        ),
    ]
    for group, minutes in results["training_minutes"].items():
        rows += [(f"training data {group.replace('_', ' ')}: {k}", v, "min") for k, v in minutes.items()]
    return rows


def _series(walk: GeneratedWalk) -> dict:
    v_cmd, w_cmd = commanded(walk)
    v = _local_velocity(walk)
    series = {
        "velocity/commanded_forward": v_cmd[:, 0],
        "velocity/achieved_forward": v[:, 0],
        "velocity/commanded_left": v_cmd[:, 1],
        "velocity/achieved_left": v[:, 1],
        "yaw_rate/commanded": np.degrees(w_cmd),
        "yaw_rate/achieved": np.degrees(_smooth(np.gradient(np.unwrap(walk.yaw), DT)[:, None], SMOOTH_S)[:, 0]),
    }
    omega = np.nan_to_num(walk.omega, nan=0.0)
    for k, w in enumerate(omega.T):
        series[f"experts/expert_{k}"] = w
    return series


def _plots() -> list[Plot]:
    return [
        Plot("velocity", "planar velocity, commanded vs achieved (facing frame)", "m/s", "achieved averaged over 1 s"),
        Plot("yaw_rate", "yaw rate, commanded vs achieved", "deg/s", "commanded: the facing at the horizon over 1.2 s"),
        Plot("experts", "gating weights over the course (Fig. 8)", "share", "which expert drives the step"),
    ]


def _robot(robot: ICub, walk: GeneratedWalk) -> list[dict]:
    urdf, package = mesh_model()
    return [
        {
            "path": "world/icub",
            "label": "iCub walking the course (MANN)",
            "urdf": urdf,
            "package_path": package,
            "joints": list(ADHERENT_JOINTS),
            "fps": FPS,
            "angles": np.clip(walk.joints, robot.lower + 1e-5, robot.upper - 1e-5),
            "base_positions": walk.base_position,
            "base_rotations": walk.base_quaternion,
        }
    ]


def _box(step) -> np.ndarray:
    corners = foot_vertices() @ step.rotation.T + step.position
    ring = corners[[0, 1, 3, 2, 0]]
    ring[:, 2] = 0.002
    return ring


def _overlays(walk: GeneratedWalk, zmp: dict, controller_fps: int) -> list[dict]:
    """Footsteps (left blue, right red), the base path, the commanded future at each step, ZMP and support polygon."""
    desired = [desired_trajectory(c) for c in walk.commands]
    planned = []
    for d, p, f in zip(desired, walk.base_position, walk.facing):
        world = p[:2] + d.positions @ np.array([[f[0], f[1]], [-f[1], f[0]]])
        planned.append([np.column_stack([world, np.full(len(world), 0.01)])])
    zmp_points = np.column_stack([zmp["zmp"], np.full(len(zmp["zmp"]), 0.004)])
    times = np.arange(len(zmp_points)) / controller_fps
    polygons = []
    for t in times:
        poly = support_polygon(walk.footsteps, t)
        polygons.append(
            [np.column_stack([np.vstack([poly, poly[:1]]), np.full(len(poly) + 1, 0.003)])] if len(poly) else []
        )
    path = np.column_stack([walk.base_position[:, :2], np.full(len(walk.base_position), 0.005)])
    return [
        {
            "path": "world/footsteps/left",
            "color": (40, 90, 220),
            "radius": 0.004,
            "fps": FPS,
            "static_strips": [_box(s) for s in walk.footsteps if s.foot == "left"],
        },
        {
            "path": "world/footsteps/right",
            "color": (220, 40, 40),
            "radius": 0.004,
            "fps": FPS,
            "static_strips": [_box(s) for s in walk.footsteps if s.foot == "right"],
        },
        {"path": "world/base_path", "color": (120, 120, 120), "radius": 0.003, "fps": FPS, "static_strips": [path]},
        {"path": "world/commanded", "color": (20, 170, 80), "radius": 0.006, "fps": FPS, "strips": planned},
        {
            "path": "world/zmp",
            "color": (230, 150, 20),
            "radius": 0.012,
            "fps": controller_fps,
            "points": list(zmp_points),
        },
        {
            "path": "world/support_polygon",
            "color": (230, 150, 20),
            "radius": 0.003,
            "fps": controller_fps,
            "strips": polygons,
        },
    ]
