"""Dog Code for the service: the model of the store (``motionhub/dogcode``), loaded once per worker."""

from __future__ import annotations

import logging

from hub.errors import MotionhubError
from hub.skeleton import Skeleton
from hub.store import HubStore

__all__ = ["MappingService", "NoModelError"]

log = logging.getLogger("motionhub.api")


class NoModelError(MotionhubError):
    """The store has no Dog Code checkpoint (409: train one first)."""


class MappingService:
    def __init__(self, store: HubStore, repo_id: str = "motionhub/dogcode") -> None:
        self.store, self.repo_id = store, repo_id
        self.mapper = None
        self.revision: str | None = None
        self.error: str | None = None

    def load(self) -> "MappingService":
        from hub.store import content_revision
        from model_zoo.dogcode.inference import Mapper, load_model

        path = self.store.model_dir(self.repo_id)
        if (path / "config.json").exists():
            try:
                model = load_model(path)
            except (OSError, ValueError, RuntimeError, KeyError, TypeError) as exc:  # a broken checkpoint: serve the rest, say why
                log.warning("%s could not be loaded (%s): the mapping routes answer 409", self.repo_id, exc)
                self.error = f"{self.repo_id} in the store could not be loaded ({type(exc).__name__}: {exc}); retrain it with: motionhub models train dogcode"
                return self
            self.mapper = Mapper(model, Skeleton.from_dict(model.skeleton))
            self.revision = content_revision(path)
        return self

    def require(self):
        if self.mapper is None:
            raise NoModelError(self.error or f"{self.repo_id} is not in the store; train it with: motionhub models train dogcode")
        return self.mapper
