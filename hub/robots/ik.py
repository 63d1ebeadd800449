"""The damped Gauss-Newton step with bounds that the retargeters of ``hub.robots`` share."""

from __future__ import annotations

import numpy as np

__all__ = ["bounded_step"]


def bounded_step(
    jac: np.ndarray,
    err: np.ndarray,
    position: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    damping: float,
    max_step: float,
) -> np.ndarray:
    """The damped least-squares step that lowers ``|err + jac @ step|`` without pushing a variable past its bound.

    Variables that sit on a bound and that the step pushes further are dropped and the step is solved again
    (a projected step); the largest component is then capped at ``max_step`` so that a warm-started solution
    stays on its branch. Unbounded variables (a floating base) have infinite bounds.
    """
    n = jac.shape[1]
    free = np.ones(n, bool)
    step = np.zeros(n)
    while free.any():
        j = jac[:, free]
        step[:] = 0.0
        step[free] = -np.linalg.solve(j.T @ j + damping * np.eye(int(free.sum())), j.T @ err)
        blocked = free & (((position <= lower + 1e-9) & (step < 0)) | ((position >= upper - 1e-9) & (step > 0)))
        if not blocked.any():
            break
        free &= ~blocked
    largest = np.abs(step).max()
    return step if largest <= max_step else step * (max_step / largest)
