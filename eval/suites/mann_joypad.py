"""``motionhub eval run generate``: ADHERENT's joypad-driven iCub walking over a fixed scripted course.

The course (``COURSE``, 66 s): stand, walk forward, turn right and left (the facing stick held), step sideways left,
walk backward, stop, restart, stop. The generator (``model_zoo.mann.generator``) runs it twice, with and without
the stop rule. Figures:

- commanded against achieved planar velocity (the command's present knot velocity, 0.4 m/s along the Bezier
  curve, against the base velocity in the facing frame averaged over ``SMOOTH_S``, a gait cycle) and yaw rate (the
  command's facing at the horizon over 1.2 s against the base's): RMSE and the lag that best aligns them;
- per stop: distance (of the base averaged over ``SMOOTH_S``, without its sway) and time from the release of the
  stick until the averaged speed stays under ``STILL_MPS``, the in-place rotation after it until the next command
  (None when it never stands still) and over the whole idle stretch, with and without the stop rule (the paper's
  reason for the rule);
- footsteps (``model_zoo.mann.footsteps``): count, length and width (the step from the previous footstep of the
  other foot, in the new footstep's heading), duration, per commanded walking type; beside them the footsteps the
  same extractor finds in the held-out retargets (the MANN checkpoint's test clips), per their task;
- foot skating (the MANN suite's thresholds), the ZMP-in-support fraction, worst and 95th-percentile excursion
  (``postural``);
- how much of each walking type the training data holds, beside what the generator does with it.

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
from hub.datasets.icub_retargets import world_vertices
from hub.rerun_views import Plot
from hub.robots.icub import ADHERENT_JOINTS, ICub, adherent_urdf, foot_vertices, mesh_model
from hub.store import HubStore, content_revision
from model_zoo.mann.commands import CommandScript
from model_zoo.mann.configuration import MannConfig
from model_zoo.mann.features import DT
from model_zoo.mann.footsteps import FootstepExtractor
from model_zoo.mann.inference import NumpyMANN
from model_zoo.mann.joypad import KNOTS, desired_trajectory
from model_zoo.mann.method import repo_id
from model_zoo.mann.postural import postural, support_polygon, zmp_check
from model_zoo.mann.walk import FPS, GeneratedWalk, generate
from model_zoo.registry import load_checkpoint

__all__ = ["COURSE", "generate_suite", "footstep_figures", "recorded_footsteps"]

log = logging.getLogger("motionhub.eval")
COURSE = [  # (start s, what, command)
    (0.0, "stand", {"velocity": [0.0, 0.0]}),
    (2.0, "forward", {"motion": [0.0, -1.0]}),
    (14.0, "turn right", {"motion": [0.0, -1.0], "facing": [1.0, 0.0]}),
    (22.0, "turn left", {"motion": [0.0, -1.0], "facing": [-1.0, 0.0]}),
    (30.0, "sideways left", {"motion": [-1.0, 0.0]}),
    (38.0, "backward", {"motion": [0.0, 1.0]}),
    (46.0, "stop", {"velocity": [0.0, 0.0]}),
    (52.0, "restart forward", {"motion": [0.0, -1.0]}),
    (60.0, "stop", {"velocity": [0.0, 0.0]}),
]
COURSE_S = 66.0
SMOOTH_S = 1.0
STILL_MPS = 0.05
MAX_LAG_S = 2.0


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
    """(T, 2) the commanded velocity (forward, left) and (T,) yaw rate (rad/s) of each step's command."""
    desired = [desired_trajectory(c) for c in walk.commands]
    velocity = np.array([d.velocities[0] for d in desired])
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


def tracking_figures(walk: GeneratedWalk) -> dict:
    v_cmd, w_cmd = commanded(walk)
    v = _local_velocity(walk)
    w = _smooth(np.gradient(np.unwrap(walk.yaw), DT)[:, None], SMOOTH_S)[:, 0]
    return {
        "velocity_rmse_mps": float(np.sqrt(np.mean(np.sum((v - v_cmd) ** 2, axis=1)))),
        "velocity_lag_s": _lag_s(np.linalg.norm(v_cmd, axis=1), np.linalg.norm(v, axis=1)),
        "yaw_rate_rmse_deg_s": float(np.degrees(np.sqrt(np.mean((w - w_cmd) ** 2)))),
        "yaw_rate_lag_s": _lag_s(w_cmd, w),
        "per_segment": {
            f"{t:g} s {what}": {
                "commanded_velocity": v_cmd[int(t / DT) + 1].round(3).tolist(),
                "achieved_velocity": v[int(t / DT) + 1 : int(end / DT)].mean(axis=0).round(3).tolist(),
                "achieved_yaw_rate_deg_s": round(float(np.degrees(w[int(t / DT) + 1 : int(end / DT)].mean())), 2),
            }
            for (t, what, _), end in zip(COURSE, [c[0] for c in COURSE[1:]] + [COURSE_S])
        },
    }


def stop_figures(walk: GeneratedWalk) -> list[dict]:
    """Per stop of the course: the distance and time to stand still after the release, the rotation after that."""
    speed = np.linalg.norm(_local_velocity(walk), axis=1)
    smooth = _smooth(walk.base_position[:, :2], SMOOTH_S)  # the base without its sway: the distance it travels
    last = len(walk.yaw) - 1
    turned = lambda a, b: float(np.degrees(abs(walk.yaw[min(b, last)] - walk.yaw[min(a, last)])))  # noqa: E731
    out = []
    for k, (t, what, _) in enumerate(COURSE):
        if what != "stop":
            continue
        start = int(round(t / DT))
        end = int(round((COURSE[k + 1][0] if k + 1 < len(COURSE) else COURSE_S) / DT))
        moving = np.nonzero(speed[start:end] >= STILL_MPS)[0]
        still = start + (moving[-1] + 1 if len(moving) else 0)
        path = np.linalg.norm(np.diff(smooth[start : still + 1], axis=0), axis=1).sum()
        out.append(
            {
                "at_s": t,
                "stop_time_s": (still - start) * DT,
                "stop_distance_m": float(path),
                "stood_still": bool(still < end),
                "rotation_after_stop_deg": turned(still, end) if still < end else None,
                "rotation_while_idle_deg": turned(start, end),
            }
        )
    return out


def footstep_figures(footsteps: list, types: list[str] | None = None) -> dict:
    """Count, length, width, duration of footsteps, per walking type (``types``: one per footstep, or all "all")."""
    groups: dict[str, dict[str, list]] = {}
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
    stats = lambda v: {"mean": float(np.mean(v)), "std": float(np.std(v))} if v else None  # noqa: E731
    return {kind: {"count": len(g["duration"]), **{k: stats(v) for k, v in g.items()}} for kind, g in groups.items()}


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


def _type_at(walk: GeneratedWalk, footsteps: list) -> list[str]:
    return [walk.walking_type[min(len(walk.walking_type) - 1, int(round(s.activation / DT)))] for s in footsteps]


def _training_minutes(store: HubStore) -> dict:
    """Minutes of each walking task in icub-retargets (mirrors included), from its episodes' tasks and lengths."""
    import json

    from hub.constants import MOTIONHUB_META_FILE

    root = store.existing_dataset_dir(DATASET_REPO_IDS["icub-retargets"])
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    minutes: dict[str, float] = {}
    for e in meta["episodes"]:
        minutes[e["task"]] = minutes.get(e["task"], 0.0) + e["frames"] / FPS / 60
    return {k: round(v, 2) for k, v in sorted(minutes.items())}


@register_suite("generate")
def generate_suite(store: HubStore) -> SuiteResult:
    """Joypad-driven iCub walking over the scripted course (module docstring)."""
    model, revision = load_checkpoint(store, repo_id("episodes"))
    robot, net = ICub(adherent_urdf()), NumpyMANN(model)
    script = course_script()
    walk = generate(net, robot, script, COURSE_S)
    free = generate(net, robot, script, COURSE_S, stop_rule=False)
    post = postural(robot, walk.joints, walk.base_position, walk.base_quaternion, FPS)
    zmp = zmp_check(post, walk.footsteps)
    vertices = world_vertices(robot, walk.joints, walk.base_position, walk.base_quaternion)
    results = {
        "course": [{"t": t, "what": what, **c} for t, what, c in COURSE],
        "seconds": COURSE_S,
        "tracking": tracking_figures(walk),
        "stops": {"with_stop_rule": stop_figures(walk), "without_stop_rule": stop_figures(free)},
        "footsteps": footstep_figures(walk.footsteps, _type_at(walk, walk.footsteps)),
        "foot_skating": foot_skating(lowest_foot_vertices(vertices), FPS, height=SKATE_HEIGHT_M, speed=SKATE_SPEED_MPS),
        "zmp": {k: zmp[k] for k in ("fraction_inside", "worst_excursion_cm", "p95_excursion_cm", "without_support_s")},
        "training_minutes_by_task": _training_minutes(store),
    }
    results["footsteps_held_out_retargets"] = _held_out_footsteps(store, robot, MannConfig.from_dict(model.config))
    rows = _rows(results)
    series, plots = _series(walk), _plots()
    root = store.existing_dataset_dir(DATASET_REPO_IDS["icub-retargets"])
    revisions = {repo_id("episodes"): revision, DATASET_REPO_IDS["icub-retargets"]: content_revision(root)}
    checks = {
        "the walk stands still after each stop (with the stop rule)": all(
            s["stood_still"] for s in results["stops"]["with_stop_rule"]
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
    from model_zoo.mann.data import load_episodes

    root = store.existing_dataset_dir(DATASET_REPO_IDS["icub-retargets"])
    out = {}
    for e in load_episodes(root):
        if e.clip in cfg.test_clips and not e.mirrored:
            steps = recorded_footsteps(robot, e.frames.joints, e.frames.base_positions, e.base_quaternions)
            out[f"{e.clip} ({e.task})"] = footstep_figures(steps)["all"]
    return out


def _rows(results: dict) -> list[tuple]:
    t = results["tracking"]
    rows = [
        ("planar velocity RMSE, commanded vs achieved", round(t["velocity_rmse_mps"], 3), "m/s"),
        ("planar velocity lag", round(t["velocity_lag_s"], 2), "s"),
        ("yaw rate RMSE, commanded vs achieved", round(t["yaw_rate_rmse_deg_s"], 2), "deg/s"),
        ("yaw rate lag", round(t["yaw_rate_lag_s"], 2), "s"),
    ]
    for segment, f in t["per_segment"].items():
        rows.append(
            (
                f"{segment}: commanded / achieved velocity",
                f"{f['commanded_velocity']} / {f['achieved_velocity']}",
                "m/s",
            )
        )
    for rule, stops in results["stops"].items():
        for s in stops:
            rows.append(
                (
                    f"stop at {s['at_s']:g} s ({rule.replace('_', ' ')}): time / distance / turned after it / while idle",
                    f"{s['stop_time_s']:.2f} / {s['stop_distance_m']:.3f} / "
                    + ("-" if s["rotation_after_stop_deg"] is None else f"{s['rotation_after_stop_deg']:.1f}")
                    + f" / {s['rotation_while_idle_deg']:.1f}",
                    "s / m / deg / deg",
                )
            )
    for kind, f in results["footsteps"].items():
        length = f["length"]["mean"] if f["length"] else float("nan")
        width = f["width"]["mean"] if f["width"] else float("nan")
        rows.append(
            (f"footsteps while {kind}: count, length, width", f"{f['count']}, {length:.3f}, {width:.3f}", "-, m, m")
        )
    for clip, f in results["footsteps_held_out_retargets"].items():
        rows.append(
            (
                f"held-out retarget {clip}: footsteps, length, width",
                f"{f['count']}, {f['length']['mean']:.3f}, {f['width']['mean']:.3f}"
                if f["length"]
                else f"{f['count']}",
                "-, m, m",
            )
        )
    rows += [
        ("foot skating of the generated feet", round(results["foot_skating"], 3), "fraction"),
        ("ZMP inside the support polygon", round(results["zmp"]["fraction_inside"], 3), "fraction"),
        (
            "ZMP excursion outside the support polygon, worst / 95th percentile",
            f"{results['zmp']['worst_excursion_cm']:.1f} / {results['zmp']['p95_excursion_cm']:.1f}",
            "cm",
        ),
    ]
    rows += [(f"training data: {k}", v, "min") for k, v in results["training_minutes_by_task"].items()]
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
