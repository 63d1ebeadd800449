"""GMM-Mahalanobis score of Dog Code (section 6.1.1), fitted on ``motionhub/dog-mocap``.

"We fit a Gaussian Mixture Model (GMM) with n = 10 components to the real quadruped motion data
... given a pose or sequence of poses m, we compute the Mahalanobis distance between m and each of
the Gaussians ... The final score S for m is the minimum of these distances. The lower the better."

Features (Dog Code 5.0.1 pose representation, ``observation.state`` of dog-mocap):
- ``half``: the local 6D rotations of the two front-leg chains (Left/Right Shoulder, Arm, ForeArm,
  Hand: 8 joints, 48 numbers), the part the joint autoencoders synthesise.
- ``full``: all 21 joints' 6D rotations (the Hips' in the root-centric frame) plus the root-centric
  Hips position (129 numbers).
- ``window``: 5 consecutive poses concatenated (``window=5``); frame order matters for windows
  and not for poses. Windows live on a time scale: ``window_fps`` is the rate of the poses in the
  window in mocap time. 60 = consecutive frames of the 60 fps mocap, which is also the time scale
  of Dog Code's output (it trains on the dog slowed x3 and runs at 20 Hz); 20 = real time at 20 Hz.

Choices: full covariances, ``reg_covar`` 1e-3 (6D rotations lie on a 3-D manifold per joint, so
the raw covariances are singular), k-means init, seeded; fits use at most ``max_samples`` poses or
windows drawn with the seed. The score is the distance (not squared).
"""

from __future__ import annotations

import json
import logging
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from huggingface_hub import ModelHubMixin

from hub.datasets.frames import episode_frames
from hub.errors import MotionhubError, MotionValueError
from hub.rerun_views import Plot
from hub.store import HubStore

__all__ = [
    "DOG_GMMS",
    "GMMConfig",
    "PoseGMM",
    "fit_dog_gmms",
    "load_dog_gmms",
    "pose_features",
    "windows_of",
    "FRONT_LEG_JOINTS",
    "score_plot",
]

log = logging.getLogger("motionhub.eval")
# The fits of Dog Code's Table 1, by row: half / full pose, per pose and per window of 5 frames of the 60 fps mocap;
# each is the store's model ``motionhub/<name>`` (``GMMConfig.name``), fitted by ``fit_dog_gmms``.
DOG_GMMS = {
    "half_pose": "dog-gmm-half-pose",
    "half_pose_window": "dog-gmm-half-window5-60fps",
    "full_pose": "dog-gmm-full-pose",
    "full_pose_window": "dog-gmm-full-window5-60fps",
}
FRONT_LEG_JOINTS = [f"{side}{part}" for side in ("Left", "Right") for part in ("Shoulder", "Arm", "ForeArm", "Hand")]


@dataclass
class GMMConfig:
    """What was fitted, on what, and how (saved as config.json beside the weights)."""

    part: str = "half"  # "half" (front-leg chains) or "full"
    window: int = 1  # 1 = single poses; 5 = windows of 5 consecutive poses (paper)
    window_fps: int = 60  # rate of the poses inside a window, in mocap time
    n_components: int = 10  # paper: n = 10
    reg_covar: float = 1e-3
    seed: int = 0
    max_samples: int = 50_000
    max_iter: int = 100
    feature_names: list[str] = field(default_factory=list)
    dataset: str = "motionhub/dog-mocap"
    dataset_revision: str = ""
    train_episodes: list[int] = field(default_factory=list)
    fitted_samples: int = 0

    def __post_init__(self) -> None:
        if self.part not in ("half", "full"):
            raise MotionValueError(f"part must be 'half' or 'full', got {self.part!r}")
        if self.window < 1 or self.n_components < 1:
            raise MotionValueError(f"window and n_components must be >= 1, got {self.window}, {self.n_components}")

    @property
    def name(self) -> str:
        return f"dog-gmm-{self.part}-{'pose' if self.window == 1 else f'window{self.window}-{self.window_fps}fps'}"


def pose_features(state: np.ndarray, names: list[str], part: str) -> tuple[np.ndarray, list[str]]:
    """(T, D) feature columns of ``observation.state`` for ``part`` and their names."""
    if part == "full":
        cols = list(range(len(names)))
    elif part == "half":
        cols = [i for i, n in enumerate(names) if n.split(".")[0] in FRONT_LEG_JOINTS and ".rot6d." in n]
    else:
        raise MotionValueError(f"part must be 'half' or 'full', got {part!r}")
    if not cols or (part == "half" and len(cols) != 48):
        raise MotionValueError(
            f"the pose names lack the front-leg joints {FRONT_LEG_JOINTS}; is this dog-mocap's observation.state?"
        )
    state = np.asarray(state, dtype=np.float64)
    if state.ndim != 2 or state.shape[1] != len(names):
        raise MotionValueError(f"poses must be (T, {len(names)}), got {state.shape}")
    return state[:, cols], [names[i] for i in cols]


def windows_of(features: np.ndarray, window: int, step: int = 1) -> np.ndarray:
    """(N, window * D): ``window`` consecutive rows (``step`` apart) concatenated, every start frame."""
    span = (window - 1) * step + 1
    if len(features) < span:
        return np.zeros((0, window * features.shape[1]))
    starts = np.arange(len(features) - span + 1)
    return features[starts[:, None] + step * np.arange(window)[None, :]].reshape(len(starts), -1)


class PoseGMM(
    ModelHubMixin,
    library_name="motionhub",
    tags=["motionhub", "gmm", "motion-quality"],
    license="cc-by-nc-4.0",
    repo_url="https://github.com/motionhub",
):
    """A fitted GMM that scores poses or windows by their smallest Mahalanobis distance to a component."""

    def __init__(
        self, config: GMMConfig, weights: np.ndarray, means: np.ndarray, precisions_cholesky: np.ndarray
    ) -> None:
        self.config = config
        self.weights, self.means, self.precisions_cholesky = weights, means, precisions_cholesky
        k, d = means.shape
        # One GEMM for all components: X @ [L_1 .. L_k] - [mu_1 L_1 .. mu_k L_k]
        self._stacked = np.ascontiguousarray(
            np.transpose(precisions_cholesky, (1, 0, 2)).reshape(d, k * d), dtype=np.float32
        )
        self._offsets = np.einsum("kd,kde->ke", means, precisions_cholesky).reshape(1, k * d).astype(np.float32)

    @classmethod
    def fit(cls, samples: np.ndarray, config: GMMConfig) -> PoseGMM:
        """Fit on (N, D) samples (subsampled to ``config.max_samples`` with the seed)."""
        from sklearn.mixture import GaussianMixture

        samples = np.asarray(samples, dtype=np.float64)
        if samples.ndim != 2 or len(samples) < config.n_components * 2:
            raise MotionValueError(
                f"need at least {config.n_components * 2} samples of shape (N, D) to fit, got {samples.shape}"
            )
        if len(config.feature_names) != samples.shape[1]:
            raise MotionValueError(f"{len(config.feature_names)} feature names for {samples.shape[1]} columns")
        rng = np.random.default_rng(config.seed)
        if len(samples) > config.max_samples:
            samples = samples[np.sort(rng.choice(len(samples), config.max_samples, replace=False))]
        gmm = GaussianMixture(
            n_components=config.n_components,
            covariance_type="full",
            reg_covar=config.reg_covar,
            random_state=config.seed,
            max_iter=config.max_iter,
        ).fit(samples)
        config.fitted_samples = int(len(samples))
        return cls(config, gmm.weights_, gmm.means_, gmm.precisions_cholesky_)

    @property
    def dim(self) -> int:
        return self.means.shape[1]

    def distances(self, samples: np.ndarray) -> np.ndarray:
        """(N, K) Mahalanobis distance of each sample to each component."""
        x = np.asarray(samples)
        if x.ndim != 2 or x.shape[1] != self.dim:
            raise MotionValueError(f"samples must be (N, {self.dim}) for this {self.config.name} fit, got {x.shape}")
        if len(x) == 0:
            raise MotionValueError("empty sequence: nothing to score")
        if not np.isfinite(x).all():
            raise MotionValueError(
                f"samples have NaN or infinite values (first at row {int(np.argwhere(~np.isfinite(x))[0][0])})"
            )
        k, d = self.means.shape
        y = x.astype(np.float32, copy=False) @ self._stacked - self._offsets  # (N, K*D)
        return np.sqrt(np.einsum("nkd,nkd->nk", y.reshape(-1, k, d), y.reshape(-1, k, d)))

    def score(self, samples: np.ndarray) -> np.ndarray:
        """(N,) Dog Code score: the smallest Mahalanobis distance to a component."""
        return self.distances(samples).min(axis=1)

    def score_motion(self, state: np.ndarray, names: list[str]) -> np.ndarray:
        """Scores of a dog motion given as Dog Code poses (T, 129) with their names: per pose, or per window."""
        features, _ = pose_features(state, names, self.config.part)
        if self.config.window > 1:
            features = windows_of(features, self.config.window)
        return self.score(features)

    # -- storage (huggingface_hub ModelHubMixin: config.json + model.safetensors) -------------------
    def _save_pretrained(self, save_directory: Path) -> None:
        from safetensors.numpy import save_file

        save_directory = Path(save_directory)
        (save_directory / "config.json").write_text(json.dumps(asdict(self.config), indent=1) + "\n")
        save_file(
            {"weights": self.weights, "means": self.means, "precisions_cholesky": self.precisions_cholesky},
            str(save_directory / "model.safetensors"),
        )
        (save_directory / "README.md").write_text(_card(self.config))

    @classmethod
    def _from_pretrained(
        cls, *, model_id: str, revision: str | None, cache_dir, force_download, local_files_only, token, **kwargs
    ) -> PoseGMM:
        from huggingface_hub import hf_hub_download
        from safetensors.numpy import load_file

        def fetch(name: str) -> Path:
            local = Path(model_id) / name
            if local.exists():
                return local
            return Path(
                hf_hub_download(
                    model_id,
                    name,
                    revision=revision,
                    cache_dir=cache_dir,
                    force_download=force_download,
                    local_files_only=local_files_only,
                    token=token,
                )
            )

        raw = json.loads(fetch("config.json").read_text())
        unknown = sorted(set(raw) - set(GMMConfig.__dataclass_fields__))
        if unknown:
            raise MotionValueError(f"{model_id}: config.json has unknown keys {unknown}; is it a motionhub PoseGMM?")
        tensors = load_file(str(fetch("model.safetensors")))
        missing = sorted({"weights", "means", "precisions_cholesky"} - set(tensors))
        if missing:
            raise MotionValueError(f"{model_id}: model.safetensors lacks {missing}")
        return cls(GMMConfig(**raw), tensors["weights"], tensors["means"], tensors["precisions_cholesky"])


def _card(config: GMMConfig) -> str:
    return f"""---
library_name: motionhub
license: cc-by-nc-4.0
tags: [motionhub, gmm, motion-quality, quadruped]
datasets: [{config.dataset}]
---

# {config.name}

The GMM-Mahalanobis motion-quality score of Dog Code (section 6.1.1): a Gaussian mixture with
{config.n_components} components and full covariances (reg_covar {config.reg_covar}), fitted with seed {config.seed} on
{config.fitted_samples} {"poses" if config.window == 1 else f"windows of {config.window} consecutive poses at {config.window_fps} fps (mocap time)"}
of the **{config.part} pose** ({len(config.feature_names)} numbers: {", ".join(config.feature_names[:4])}, ...) from
`{config.dataset}` (revision {config.dataset_revision[:12]}, training episodes {config.train_episodes}).

Score of a pose or window: its smallest Mahalanobis distance to a component (lower is better).

Licence: fitted on the MANN dog motion capture, CC BY-NC 4.0 (Zhang, Starke, Komura, Saito,
Mode-Adaptive Neural Networks for Quadruped Motion Control, SIGGRAPH 2018). Non-commercial use only.

```python
from eval.gmm import PoseGMM
gmm = PoseGMM.from_pretrained("motionhub/{config.name}")
```
"""


def score_plot(origin: str, model: str) -> Plot:
    """The report's plot of per-frame scores of the GMM ``model`` (e.g. ``dog-gmm-half-pose``) under ``origin``."""
    return Plot(origin, f"{model} score", "Mahalanobis", "lower is more natural")


def fit_dog_gmms(
    store: HubStore,
    frames: dict,
    names: list[str],
    train: list[int],
    revision: str,
    *,
    seed: int = 0,
    max_iter: int = 100,
    max_samples: int = 50_000,
    max_window_samples: int = 10_000,
) -> dict[str, PoseGMM]:
    """Fit the four ``DOG_GMMS`` on the dog-mocap episodes ``train`` (their ``frames`` as read, ``names`` of
    ``observation.state``, the dataset's ``revision``) and **write each into the store** as ``motionhub/<name>``,
    replacing an earlier fit; returns them by name."""
    gmms = {}
    for part in ("half", "full"):
        per_episode = [pose_features(episode_frames(frames, e)["observation.state"], names, part) for e in train]
        part_names = per_episode[0][1]
        for window in (1, 5):  # windows are consecutive 60 fps mocap frames (window_fps 60, Dog Code's time scale)
            samples = np.concatenate([f if window == 1 else windows_of(f, window) for f, _ in per_episode])
            feature_names = part_names if window == 1 else [f"{n}@t{k}" for k in range(window) for n in part_names]
            config = GMMConfig(
                part=part,
                window=window,
                seed=seed,
                max_iter=max_iter,
                max_samples=max_samples if window == 1 else max_window_samples,
                feature_names=feature_names,
                dataset_revision=revision,
                train_episodes=[int(e) for e in train],
            )
            log.info("fitting %s on %d samples", config.name, min(len(samples), config.max_samples))
            gmm = PoseGMM.fit(samples, config)
            gmm.save_pretrained(store.model_dir(f"motionhub/{config.name}"))
            gmms[config.name] = gmm
    return gmms


def load_dog_gmms(store: HubStore) -> dict[str, PoseGMM]:
    """The store's ``DOG_GMMS`` by Table 1 row.

    Raises:
        MotionhubError: one is missing (the message says how to fit them).
    """
    out = {}
    for row, name in DOG_GMMS.items():
        path = store.model_dir(f"motionhub/{name}")
        if not (path / "config.json").exists():
            raise MotionhubError(f"{path} is missing: fit the GMMs first with: motionhub eval run datasets")
        out[row] = PoseGMM.from_pretrained(path)
    return out
