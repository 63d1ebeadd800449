"""Dog Code for the service: the model of the store (``motionhub/dogcode``), loaded once per worker."""

from __future__ import annotations

import asyncio
import logging

from hub.errors import MotionhubError
from hub.skeleton import Skeleton
from hub.store import HubStore

__all__ = ["LiveUpdates", "MappingService", "NoModelError"]

log = logging.getLogger("motionhub.api")


class NoModelError(MotionhubError):
    """The store has no Dog Code checkpoint (409: train one first)."""


class MappingService:
    def __init__(self, store: HubStore, repo_id: str = "motionhub/dogcode") -> None:
        self.store, self.repo_id = store, repo_id
        self.mapper = None
        self.revision: str | None = None
        self.error: str | None = None
        self.live = LiveUpdates()

    def load(self) -> MappingService:
        from hub.store import content_revision
        from model_zoo.dogcode.inference import Mapper, load_model

        path = self.store.model_dir(self.repo_id)
        if (path / "config.json").exists():
            try:
                model = load_model(path)
            except (
                OSError,
                ValueError,
                RuntimeError,
                KeyError,
                TypeError,
            ) as exc:  # a broken checkpoint: serve the rest, say why
                log.warning("%s could not be loaded (%s): the mapping routes answer 409", self.repo_id, exc)
                self.error = f"{self.repo_id} in the store could not be loaded ({type(exc).__name__}: {exc}); retrain it with: motionhub models train dogcode"
                return self
            self.mapper = Mapper(model, Skeleton.from_dict(model.skeleton))
            self.revision = content_revision(path)
        return self

    def require(self):
        if self.mapper is None:
            raise NoModelError(
                self.error or f"{self.repo_id} is not in the store; train it with: motionhub models train dogcode"
            )
        return self.mapper


class LiveUpdates:
    """The 20 Hz updates of this worker's live sessions (``WS /v1/map/stream``), in its event loop: the sessions whose
    frames complete a 20 fps frame in one pass of the loop are updated together right after it, in one batch
    (``update_sessions``: 8 at once cost about what 2 cost one by one). In the loop, not a thread: a thread of its
    own waited for the interpreter lock behind the loop's messages (update p99 63-106 ms for an 11 ms tick)."""

    def __init__(self) -> None:
        self._due: dict = {}

    def update(self, session) -> asyncio.Future:
        """A future done when ``session`` (an ``OnlineMapper`` with a frame made) has its new target."""
        loop = asyncio.get_running_loop()
        if not self._due:
            loop.call_soon(self._flush)
        if session not in self._due:
            self._due[session] = loop.create_future()
        return self._due[session]

    def _flush(self) -> None:
        from model_zoo.dogcode.inference import update_sessions

        due, self._due = self._due, {}
        try:
            update_sessions(list(due))
        except Exception as exc:  # each waiting session gets the error rather than waiting for ever
            for future in due.values():
                future.set_exception(exc)
            return
        for future in due.values():
            future.set_result(None)
