"""The checkpoints the service serves, one per method with a ``MethodService``: loaded on first use and again when
the store holds a new revision (a model trained or a card rewritten while the service runs)."""

from __future__ import annotations

import logging
import threading

from api.repos import RepoIndex
from hub.errors import CheckpointError, RepoNotFoundError
from model_zoo.registry import Method, MethodService, Served, methods, open_checkpoint

__all__ = ["ServedModels"]

log = logging.getLogger("motionhub.api")


class ServedModels:
    """Per method: its service and its checkpoint as served now (``require``)."""

    def __init__(self, index: RepoIndex) -> None:
        self.index = index
        self.methods: dict[str, tuple[Method, MethodService]] = {
            m.name: (m, m.service()) for m in methods() if m.service
        }
        self._served: dict[str, Served] = {}
        self._failed: dict[str, tuple[str, str]] = {}  # method -> (revision, why it could not be loaded)
        self._lock = threading.Lock()

    def load(self) -> ServedModels:
        """Load what the store holds now (start-up), so that the first request does not wait for it."""
        for name in self.methods:
            try:
                self.require(name)
            except (RepoNotFoundError, CheckpointError) as exc:
                log.warning("%s: %s", name, exc)
        return self

    def require(self, name: str) -> Served:
        """The checkpoint of method ``name`` at the store's current revision.

        Raises:
            RepoNotFoundError: the store has none (the message says how to train it).
            CheckpointError: the revision in the store cannot be loaded (the same remedy).
        """
        m, service = self.methods[name]
        repo = self.index.current().get("models", service.repo_id)
        if repo is None:
            raise RepoNotFoundError(
                service.repo_id, "model", self.index.store.root, remedy=m.train_command(m.variant_of(service.repo_id))
            )
        served = self._served.get(name)
        if served is not None and served.revision == repo.sha:
            return served
        with self._lock:
            served = self._served.get(name)
            if served is not None and served.revision == repo.sha:
                return served
            failed = self._failed.get(name)
            if failed is not None and failed[0] == repo.sha:
                raise CheckpointError(failed[1])
            remedy = m.train_command(m.variant_of(service.repo_id))
            try:
                served = Served(
                    service.repo_id, repo.sha, open_checkpoint(service.repo_id, repo.root, service.load, remedy)
                )
            except CheckpointError as exc:  # a broken checkpoint: serve the rest
                self._failed[name] = (repo.sha, str(exc))
                raise
            log.debug("serving %s at %s", service.repo_id, repo.sha[:12])
            self._served[name] = served
            return served
