"""Robust 2D keypoint tracking (Imitation from Videos, section II.A): a Kalman filter per joint, Hungarian association.

Per frame f, for all J joints at once (numpy, vectorised over joints; x and y share one 3x3 covariance per joint):

- **Prediction** (eqs. 2, 5, 6) with a variable-acceleration model: state (position, velocity, acceleration) per
  axis, ``F = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, alpha]]`` where the acceleration decays with correlation time
  ``tau`` (alpha = exp(-dt / tau), Singer's manoeuvring-target model, so a bridged gap does not fly off
  quadratically) and ``Q`` is the white-jerk covariance ``q [[dt^5/20, dt^4/8, dt^3/6], [dt^4/8, dt^3/3, dt^2/2],
  [dt^3/6, dt^2/2, dt]]``. H picks the position (eq. 3); the measurement noise (eq. 4) is ``R = (r s)^2 / c^2`` for
  a detection of confidence c.
- **Association** (eqs. 7-10), over the tracks whose own detection is farther than ``suspect`` (chi-square) from
  their prediction (a detection consistent with its own track keeps its label, so two joints that cross cannot
  trade identities for good); a cycle of the resulting permutation is kept only if each of its tracks fits the
  detection it receives (chi-square <= ``suspect``). The cost ``C[i, j] = c_p(i, j) + lambda c_d(i, j) - sigma conf_i [i == j]``
  between observation i and the prediction of track j, solved by ``scipy.optimize.linear_sum_assignment``. We
  normalise ``c_p`` (eq. 9) by track j's innovation variance, so that it is a chi-square value comparable with
  ``c_d`` (eq. 10, cosine distance 1 - cos in [0, 2] between ``o_i - T_j`` and ``p_j - T_j``, T_j the track's last
  position; 0 when the track has not moved ``min_motion`` pixels, i.e. no direction to compare) and with the
  confidence bonus. Missing observations cost ``MISSING`` everywhere, so they never displace a real one.
- **Outliers refined**: a detection below ``min_confidence``, or whose normalised innovation after association
  exceeds ``gate`` (chi-square, 2 degrees of freedom), is not used; the prediction bridges the frame. When a
  confident detection (>= ``reacquire_confidence``) is refused ``reacquire`` frames in a row, the track restarts
  from it: a lost track or a wrong association, not the detector, is then to blame.
- **Update** (eqs. 11-13), then optionally a Rauch-Tung-Striebel smoother over the whole clip (bridged gaps become
  smooth interpolations instead of extrapolations).

Scales are relative: ``s`` is the median diagonal of the detections' bounding box (pixels), so the same config
tracks a dog 200 px or 1,500 px tall; ``q`` is in (s / s^3)^2 per second.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy.optimize import linear_sum_assignment

from hub.errors import InputError

__all__ = ["TrackerConfig", "Tracked", "track", "body_scale", "transition", "process_noise", "kalman_step", "rts"]

MISSING = 1e6


@dataclass(frozen=True)
class TrackerConfig:
    """Tracking parameters (module docstring); defaults chosen on training clips of the dog mocap (README)."""

    jerk: float = 150.0  # sqrt(q): white-jerk density, body scales / s^3
    tau: float = 0.3  # s, acceleration correlation time
    noise: float = 0.012  # r: measurement std of a confidence-1 detection, body scales
    direction_weight: float = 1.0  # lambda (eq. 8); 0 = position-only association
    confidence_weight: float = 1.0  # sigma (eq. 7)
    min_confidence: float = 0.1
    gate: float = 16.0  # chi-square, 2 dof (p ~ 3e-4): a detection farther from its track is not used
    suspect: float = 4.0  # chi-square: a detection farther from its track takes part in the association
    min_motion: float = 1.0  # pixels
    reacquire: int = 2  # consecutive rejected detections of at least reacquire_confidence that restart a track
    reacquire_confidence: float = 0.5
    smooth: bool = True  # RTS smoother after the forward pass
    associate: bool = True  # False: each observation stays on its own track (no Hungarian step)

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Tracked:
    """What ``track`` returns.

    Attributes:
        xy: (T, J, 2) tracked pixels (smoothed if ``smooth``); NaN only before a joint's first and after its last
            usable detection.
        assignment: (T, J) which observation each track took (identity where nothing was swapped).
        used: (T, J) whether track j's update used a detection at frame f (False = bridged).
        outliers: (T, J) detections rejected by the gate.
        swaps: number of frames where the association permuted at least one joint.
    """

    xy: np.ndarray
    assignment: np.ndarray
    used: np.ndarray
    outliers: np.ndarray

    @property
    def swaps(self) -> int:
        return int((self.assignment != np.arange(self.assignment.shape[1])).any(axis=1).sum())

    @property
    def bridged(self) -> int:
        return int((~self.used & np.isfinite(self.xy[..., 0])).sum())


def body_scale(xy: np.ndarray) -> float:
    """Median over frames of the diagonal of the detections' bounding box (pixels); at least 1."""
    lo, hi = np.nanmin(xy, axis=1), np.nanmax(xy, axis=1)
    diag = np.linalg.norm(hi - lo, axis=-1)
    diag = diag[np.isfinite(diag)]
    return max(float(np.median(diag)) if diag.size else 1.0, 1.0)


def transition(dt: float, tau: float) -> np.ndarray:
    """F of eq. 2: constant acceleration, the acceleration decaying with correlation time tau."""
    return np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, np.exp(-dt / tau)]])


def process_noise(dt: float, q: float) -> np.ndarray:
    """Q of eq. 4: the discrete white-jerk covariance of density q."""
    return q * np.array(
        [
            [dt**5 / 20, dt**4 / 8, dt**3 / 6],
            [dt**4 / 8, dt**3 / 3, dt**2 / 2],
            [dt**3 / 6, dt**2 / 2, dt],
        ]
    )


def kalman_step(
    x: np.ndarray, P: np.ndarray, z: np.ndarray, r: np.ndarray, observed: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The update of eqs. 11-13 for J joints: x (J, 2, 3), P (J, 3, 3), z (J, 2), r (J,) measurement variances.

    Joints not ``observed`` keep their prediction."""
    S = P[:, 0, 0] + r  # H P H^T + R
    K = P[:, :, 0] / S[:, None]  # (J, 3)
    innovation = np.where(observed[:, None], z - x[:, :, 0], 0.0)
    x = x + K[:, None, :] * innovation[:, :, None]
    P_new = P - K[:, :, None] * P[:, 0, None, :]
    return x, np.where(observed[:, None, None], P_new, P)


def rts(xf: np.ndarray, Pf: np.ndarray, xp: np.ndarray, Pp: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Rauch-Tung-Striebel smoothing of filtered (T, J, 2, 3) states given the one-step predictions."""
    xs = xf.copy()
    gains_t = (Pf[:-1] @ F.T @ np.linalg.inv(Pp[1:])).transpose(0, 1, 3, 2)  # (T - 1, J, 3, 3), all at once
    for f in range(len(xf) - 2, -1, -1):
        xs[f] = xf[f] + (xs[f + 1] - xp[f + 1]) @ gains_t[f]
    return xs


def _costs(
    z: np.ndarray, valid: np.ndarray, conf: np.ndarray, pred: np.ndarray, last: np.ndarray, S: np.ndarray, cfg
) -> np.ndarray:
    """The association cost of eqs. 7-10 between observations i and tracks j (of the same joints, in order)."""
    diff = z[:, None, :] - pred[None, :, :]
    cost = (diff * diff).sum(-1) / S[None, :]
    if cfg.direction_weight:
        moved = pred - last  # (J, 2): each track's predicted displacement
        seen = z[:, None, :] - last[None, :, :]
        moved_norm = np.sqrt((moved * moved).sum(-1))
        norms = moved_norm[None, :] * np.sqrt((seen * seen).sum(-1))
        cos = (seen * moved[None]).sum(-1) / np.maximum(norms, 1e-9)
        has_direction = (moved_norm >= cfg.min_motion)[None, :] & (norms > 0)
        cost += cfg.direction_weight * np.where(has_direction, 1.0 - cos, 0.0)
    cost[np.diag_indices_from(cost)] -= cfg.confidence_weight * conf
    cost[~valid, :] = MISSING
    return np.minimum(np.nan_to_num(cost, nan=MISSING), MISSING)


def _consistent_cycles(perm: np.ndarray, fits: np.ndarray) -> np.ndarray:
    """Keep each cycle of the permutation (a swap, a 3-way rotation, ...) only if every track in it fits the detection
    it gets; undo the others (identity), so a reassignment never lands a detection where it does not belong."""
    out, seen = perm.copy(), np.zeros(len(perm), dtype=bool)
    for start in np.nonzero(perm != np.arange(len(perm)))[0]:
        if seen[start]:
            continue
        cycle, j = [], start
        while not seen[j]:
            seen[j] = True
            cycle.append(j)
            j = perm[j]
        if not fits[cycle].all():
            out[cycle] = cycle
    return out


def track(xy: np.ndarray, confidence: np.ndarray | None, fps: float, config: TrackerConfig | None = None) -> Tracked:
    """Track (T, J, 2) detections (NaN = missing) with (T, J) confidences in [0, 1] (None = all 1) at ``fps``."""
    cfg = config or TrackerConfig()
    xy = np.asarray(xy, dtype=np.float64)
    if xy.ndim != 3 or xy.shape[-1] != 2:
        raise InputError(f"keypoints must be (frames, joints, 2), got {xy.shape}")
    if not (np.isfinite(fps) and fps > 0):
        raise InputError(f"fps must be a positive number, got {fps}")
    T, J, _ = xy.shape
    conf = np.ones((T, J)) if confidence is None else np.clip(np.nan_to_num(confidence, nan=0.0), 0.0, 1.0)
    valid_in = np.isfinite(xy).all(-1) & (conf >= cfg.min_confidence)
    s = body_scale(np.where(valid_in[..., None], xy, np.nan))
    dt = 1.0 / fps
    F, Q = transition(dt, cfg.tau), process_noise(dt, (cfg.jerk * s) ** 2)
    r0 = (cfg.noise * s) ** 2
    init_P = np.diag([r0, (10.0 * s) ** 2 * dt, (100.0 * s) ** 2 * dt])  # unknown velocity and acceleration

    zs = np.where(valid_in[..., None], xy, 0.0)
    r_all = r0 / np.maximum(conf, 1e-3) ** 2
    x = np.zeros((J, 2, 3))
    P = np.tile(init_P, (J, 1, 1))
    started = np.zeros(J, dtype=bool)
    refused = np.zeros(J, dtype=int)
    xf, Pf = np.zeros((T, J, 2, 3)), np.zeros((T, J, 3, 3))
    xp, Pp = np.zeros((T, J, 2, 3)), np.zeros((T, J, 3, 3))
    assignment = np.tile(np.arange(J), (T, 1))
    used = np.zeros((T, J), dtype=bool)
    outliers = np.zeros((T, J), dtype=bool)
    eye = np.arange(J)
    Ft = F.T
    for f in range(T):
        last = x[:, :, 0].copy()
        x = x @ Ft
        P = F @ P @ Ft + Q
        xp[f], Pp[f] = x, P
        z, valid, c, r = zs[f], valid_in[f], conf[f], r_all[f]
        pred = x[:, :, 0]
        S = P[:, 0, 0] + r
        own = ((z - pred) ** 2).sum(-1) / S
        suspect = np.nonzero(started & valid & (own > cfg.suspect))[0]
        perm = eye
        if cfg.associate and len(suspect) > 1:
            sub = suspect
            cost = _costs(z[sub], valid[sub], c[sub], pred[sub], last[sub], S[sub], cfg)
            rows, cols = linear_sum_assignment(cost)
            perm = eye.copy()
            perm[sub[cols]] = sub[rows]
            fits = ((z[perm] - pred) ** 2).sum(-1) / S[perm] <= cfg.suspect
            perm = _consistent_cycles(perm, fits)
            z, valid, c, r = z[perm], valid[perm], c[perm], r[perm]
        new = valid & ~started
        if new.any():
            x[new] = 0.0
            x[new, :, 0] = z[new]
            P[new] = init_P
        gated = valid & started
        innov = ((z - x[:, :, 0]) ** 2).sum(-1) / (P[:, 0, 0] + r)
        rejected = gated & (innov > cfg.gate)
        observe = gated & ~rejected
        x, P = kalman_step(x, P, z, r, observe)
        refused = np.where(rejected & (c >= cfg.reacquire_confidence), refused + 1, 0)
        lost = refused >= cfg.reacquire  # the detector has insisted: the track, not the detector, is wrong
        if lost.any():
            x[lost] = 0.0
            x[lost, :, 0] = z[lost]
            P[lost] = init_P
            rejected &= ~lost
            new |= lost
            refused[lost] = 0
        started |= new
        xf[f], Pf[f] = x, P
        assignment[f], used[f], outliers[f] = perm, observe | new, rejected
    states = rts(xf, Pf, xp, Pp, F) if cfg.smooth else xf
    out = states[:, :, :, 0].copy()
    # before a joint's first and after its last usable detection there is nothing to track
    seen = used.cumsum(0) > 0
    seen_after = used[::-1].cumsum(0)[::-1] > 0
    out[~(seen & seen_after)] = np.nan
    return Tracked(out, assignment, used, outliers)


def position_only(config: TrackerConfig) -> TrackerConfig:
    """The same tracker with position-only association (lambda = 0), the paper's comparison."""
    return replace(config, direction_weight=0.0)
