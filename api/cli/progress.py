"""One progress report for every method's training (``model_zoo.registry.Progress``: steps done of the total, and the
latest loss): a tqdm bar on a terminal; elsewhere (a log file, CI, ``nohup``) a line every ``every_percent`` per cent
with the step, the loss and the time left, so that a long run says where it is without a terminal."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["TrainingProgress"]


class TrainingProgress:
    """``with TrainingProgress("training REPO") as progress: ...(progress)``; ``progress(done, total,
    loss)`` takes the running count of steps done (not an increment), so a method may call it every step or less
    often. ``done`` is the last count reported."""

    def __init__(self, description: str, stream: TextIO | None = None, every_percent: float = 5.0) -> None:
        self.description, self.stream, self.every = description, stream or sys.stderr, every_percent
        self.done, self.total, self.loss = 0, 0, None
        self._bar = None
        self._start = time.perf_counter()
        self._next_line = 0.0  # the per cent at which the next line is due

    def __enter__(self) -> TrainingProgress:
        if self.stream.isatty():
            from tqdm import tqdm

            self._bar = tqdm(desc=self.description, unit="step", file=self.stream)
        return self

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.close()

    def __call__(self, done: int, total: int, loss: float | None = None) -> None:
        self.done, self.total, self.loss = min(done, total), total, self.loss if loss is None else loss
        if self._bar is not None:
            self._bar.total = total
            self._bar.update(self.done - self._bar.n)
            if loss is not None:
                self._bar.set_postfix(loss=f"{loss:.4g}", refresh=False)
        elif total > 0 and (100 * self.done / total >= self._next_line or self.done == total):
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self._next_line = (100 * self.done / total // self.every + 1) * self.every

    def line(self) -> str:
        """``training X: step 300/3000 (10 %), loss 0.1234, 2 min 10 s elapsed, 19 min 30 s left``."""
        elapsed = time.perf_counter() - self._start
        left = elapsed * (self.total - self.done) / self.done if self.done else float("nan")
        loss = "" if self.loss is None else f", loss {self.loss:.4g}"
        return (
            f"{self.description}: step {self.done}/{self.total} ({100 * self.done / self.total:.0f} %){loss}, "
            f"{_duration(elapsed)} elapsed, {_duration(left)} left"
        )


def _duration(seconds: float) -> str:
    if seconds != seconds:  # NaN: nothing done yet
        return "?"
    minutes, s = divmod(round(seconds), 60)
    return f"{minutes} min {s} s" if minutes else f"{s} s"
