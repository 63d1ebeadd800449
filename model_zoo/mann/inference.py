"""A MANN step at batch 1 without torch, its ONNX export, and the autoregressive rollout along a recorded trajectory.

``NumpyMANN`` holds the checkpoint's weights as float32 arrays with the K experts of a layer stacked into one
matrix, so a step is three products of (K x out, in) by a vector plus the small gating network; whether it beats
torch at batch 1 here is measured in ``benchmarks/bench_mann.py``.

``rollout_along(model, x, steps)``: the network's own joints fed back as the next input's joint block, the
trajectory blocks taken from the recorded inputs ``x`` (ADHERENT's rollout with the future trajectory given),
returning the generated joints, the base motion it predicts and the blending coefficients per step.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from model_zoo.mann.features import X_SLICES, Y_SLICES
from model_zoo.mann.modeling import MANN, residual_blocks

__all__ = ["NumpyMANN", "export_onnx", "export_onnx_checked", "rollout_along", "Rollout"]


def _elu(v: np.ndarray) -> np.ndarray:
    return np.where(v > 0, v, np.expm1(np.minimum(v, 0)))


class NumpyMANN:
    """A MANN in numpy float32 (eval mode): ``predict(x (137,) physical) -> (y (103,) physical, omega (K,))``."""

    def __init__(self, model: MANN) -> None:
        state = {k: v.detach().numpy().astype(np.float32) for k, v in model.state_dict().items()}
        self.gating = [(state[f"gating.{i}.weight"], state[f"gating.{i}.bias"]) for i in (1, 4, 7)]
        self.layers = [(state[f"layers.{i}.weight"], state[f"layers.{i}.bias"]) for i in range(3)]
        self.stacked = [w.reshape(-1, w.shape[2]) for w, _ in self.layers]
        self.x_mean, self.x_std, self.y_mean, self.y_std = (state[k] for k in ("x_mean", "x_std", "y_mean", "y_std"))
        self.residual = residual_blocks(model.config.get("residual", "none"))
        self.start_joints, self.start_joint_velocities = state["start_joints"], state["start_joint_velocities"]

    def predict(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xn = ((np.asarray(x, dtype=np.float32) - self.x_mean) / self.x_std).astype(np.float32)
        g = xn
        for k, (w, b) in enumerate(self.gating):
            g = w @ g + b
            if k < 2:
                g = _elu(g)
        omega = np.exp(g - g.max())
        omega /= omega.sum()
        h = xn
        for k, ((w, b), stacked) in enumerate(zip(self.layers, self.stacked)):
            h = omega @ (stacked @ h).reshape(w.shape[0], w.shape[1]) + omega @ b
            if k < 2:
                h = _elu(h)
        y = h * self.y_std + self.y_mean
        for ys, xs in self.residual:
            y[ys] += x[xs] - self.y_mean[ys]  # the layers give the change in y's z-scores
        return y, omega

    def predict_batch(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``predict`` of B inputs at once: (B, 137) -> (B, 103), (B, K); one product per layer for all of them."""
        x = np.asarray(x, dtype=np.float32)
        g = ((x - self.x_mean) / self.x_std).astype(np.float32)
        h = g
        for k, (w, b) in enumerate(self.gating):
            g = (w @ g.T).T + b
            if k < 2:
                g = _elu(g)
        omega = np.exp(g - g.max(axis=1, keepdims=True))
        omega /= omega.sum(axis=1, keepdims=True)
        for k, ((w, b), stacked) in enumerate(zip(self.layers, self.stacked)):
            per_expert = (stacked @ h.T).T.reshape(len(h), w.shape[0], w.shape[1])  # OpenBLAS: 2.6x h @ stacked.T
            h = np.matmul(omega[:, None, :], per_expert)[:, 0] + omega @ b
            if k < 2:
                h = _elu(h)
        y = h * self.y_std + self.y_mean
        for ys, xs in self.residual:
            y[:, ys] += x[:, xs] - self.y_mean[ys]
        return y, omega


class _Physical(torch.nn.Module):
    """The exported graph: physical x (B, 137) -> physical y (B, 103), omega (B, K)."""

    def __init__(self, model: MANN) -> None:
        super().__init__()
        self.model = model

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.model.predict(x)


def export_onnx(model: MANN, path: Path) -> Path:
    """Write the model as ONNX (opset 17; input ``x`` (batch, 137) physical, outputs ``y`` and ``omega``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.onnx.export(
        _Physical(model.eval()),
        (torch.zeros(1, 137),),
        str(path),
        input_names=["x"],
        output_names=["y", "omega"],
        dynamic_axes={"x": {0: "batch"}, "y": {0: "batch"}, "omega": {0: "batch"}},
        opset_version=17,
        dynamo=False,
    )
    model.eval()  # the exporter can leave the module in training mode (dropout on)
    return path


def export_onnx_checked(model: MANN, path: Path, inputs: int = 16) -> tuple[Path, float]:
    """``export_onnx``, then ONNX Runtime against torch on ``inputs`` random inputs of the training data's spread:
    the file and the largest difference of any output."""
    import onnxruntime

    path = export_onnx(model, path)
    x = torch.randn(inputs, model.x_mean.numel()) * model.x_std + model.x_mean
    with torch.no_grad():
        expected = [t.numpy() for t in model.predict(x)]
    session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    got = session.run(None, {"x": x.numpy()})
    return path, max(float(np.abs(a - b).max()) for a, b in zip(got, expected))


class Rollout:
    """An autoregressive rollout: joints (S, 32) rad, the predicted base velocity (S, 2) m/s (forward, left in the
    previous ground-base frame) and yaw rate (S,) rad/s, and the blending coefficients (S, K)."""

    def __init__(self, joints: np.ndarray, base_velocity: np.ndarray, yaw_rate: np.ndarray, omega: np.ndarray) -> None:
        self.joints, self.base_velocity, self.yaw_rate, self.omega = joints, base_velocity, yaw_rate, omega


def rollout_along(model: NumpyMANN, x: np.ndarray, steps: int) -> Rollout:
    """``steps`` steps from the recorded input x[0]: each next input is the recorded x[s + 1] with its joint block
    replaced by the network's previous output (joints and joint velocities of the frame just generated)."""
    steps = min(steps, len(x))
    joints, velocity, yaw, omegas = [], [], [], []
    current = np.array(x[0], dtype=np.float32)
    for s in range(steps):
        y, omega = model.predict(current)
        joints.append(y[Y_SLICES["joints"]])
        velocity.append(y[Y_SLICES["base_velocity"]])
        yaw.append(float(y[Y_SLICES["yaw_rate"]][0]))
        omegas.append(omega)
        if s + 1 < steps:
            current = np.array(x[s + 1], dtype=np.float32)
            current[X_SLICES["joints"]] = y[Y_SLICES["joints"]]
            current[X_SLICES["joint_velocities"]] = y[Y_SLICES["joint_velocities"]]
    return Rollout(np.array(joints), np.array(velocity), np.array(yaw), np.array(omegas))
