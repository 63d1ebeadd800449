"""The Mode-Adaptive Neural Network (Zhang, Starke, Komura, Saito 2018) as ADHERENT configures it (notes section 6).

Gating network: x (137) -> 32 -> 32 -> K, ELU, softmax: the blending coefficients omega. Motion prediction network:
x -> 512 -> 512 -> 103, ELU, whose every layer's weights and biases are the omega-weighted sum of K expert sets.
Dropout 0.3 on the inputs and hidden activations of both. Both read the normalised x (z-scores with the training
split's statistics, stored in the checkpoint as buffers) and the prediction is the normalised y.

``residual`` (a departure from the paper, chosen on a validation split; see ``configuration``): with
``"positions"`` the joint positions of y are the network's output plus the previous frame's joints that x holds, so
the network predicts the change of a frame in units of y's std; ``"positions+velocities"`` the same for the joint
velocities. ``"none"`` is the paper's network.

A blended layer is computed as the blend of the K experts' outputs: (sum_k w_k W_k) h + sum_k w_k b_k =
sum_k w_k (W_k h + b_k), the same numbers (tested) without forming a weight matrix per sample.
"""

from __future__ import annotations

import math

import torch
from huggingface_hub import PyTorchModelHubMixin
from torch import nn

from model_zoo.mann.configuration import RESIDUALS
from model_zoo.mann.features import X_DIM, X_SLICES, Y_DIM, Y_SLICES

__all__ = ["MANN", "ExpertLayer", "residual_blocks", "MIN_STD", "load_model"]

MIN_STD = 1e-6  # a feature whose spread is below this is a constant: its std becomes 1


def residual_blocks(residual: str) -> tuple[tuple[slice, slice], ...]:
    """(y slice, x slice) pairs of the blocks of y predicted as a change from the same block of x."""
    return tuple((Y_SLICES[y], X_SLICES[x]) for y, x in RESIDUALS[residual])


class ExpertLayer(nn.Module):
    """K affine maps in -> out, blended per sample by omega (B, K)."""

    def __init__(self, experts: int, n_in: int, n_out: int) -> None:
        super().__init__()
        bound = math.sqrt(6.0 / (n_in + n_out))  # Glorot uniform, as the MANN code initialises its experts
        self.weight = nn.Parameter(torch.empty(experts, n_out, n_in).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.zeros(experts, n_out))

    def forward(self, h: torch.Tensor, omega: torch.Tensor) -> torch.Tensor:
        k, n_out, n_in = self.weight.shape
        per_expert = (h @ self.weight.reshape(k * n_out, n_in).T).view(-1, k, n_out) + self.bias  # one GEMM for all K
        return torch.bmm(omega.unsqueeze(1), per_expert).squeeze(1)

    def blended(self, omega: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The explicit mixture: per-sample weights (B, out, in) and biases (B, out)."""
        return torch.einsum("bk,koi->boi", omega, self.weight), omega @ self.bias


class MANN(nn.Module, PyTorchModelHubMixin, library_name="motionhub", tags=["mann", "adherent", "icub"]):
    """``MANN(config)``: ``config`` is ``MannConfig.to_dict()``; ``forward(x normalised) -> (y normalised, omega)``."""

    def __init__(self, config: dict) -> None:
        super().__init__()
        self.config = dict(config)
        k, g, h, p = config["experts"], config["gating_hidden"], config["hidden"], config["dropout"]
        p_in = p if config.get("input_dropout") is None else config["input_dropout"]
        self.gating = nn.Sequential(
            nn.Dropout(p_in),
            nn.Linear(X_DIM, g),
            nn.ELU(),
            nn.Dropout(p),
            nn.Linear(g, g),
            nn.ELU(),
            nn.Dropout(p),
            nn.Linear(g, k),
        )
        self.layers = nn.ModuleList([ExpertLayer(k, X_DIM, h), ExpertLayer(k, h, h), ExpertLayer(k, h, Y_DIM)])
        self.input_dropout, self.dropout = nn.Dropout(p_in), nn.Dropout(p)
        for name, dim in (("x_mean", X_DIM), ("y_mean", Y_DIM)):
            self.register_buffer(name, torch.zeros(dim))
        for name, dim in (("x_std", X_DIM), ("y_std", Y_DIM)):
            self.register_buffer(name, torch.ones(dim))
        for name in (
            "start_joints",
            "start_joint_velocities",
        ):  # the generator's standing start (training.choose_start)
            self.register_buffer(name, torch.zeros(Y_SLICES["joints"].stop - Y_SLICES["joints"].start))

    def set_normalisation(self, x_mean, x_std, y_mean, y_std) -> None:
        """Store the training split's statistics (a std of 0, or of float rounding, becomes 1, as the released code
        turns 0 into 1: the present facing is (1, 0) in every sample)."""
        for name, value in (("x_mean", x_mean), ("x_std", x_std), ("y_mean", y_mean), ("y_std", y_std)):
            value = torch.as_tensor(value, dtype=torch.float32)
            if name.endswith("std"):
                value = torch.where(value > MIN_STD, value, torch.ones_like(value))
            getattr(self, name).copy_(value)

    def set_start(self, joints, joint_velocities) -> None:
        """Store the generator's standing start (joints and joint velocities of a standing training sample)."""
        self.start_joints.copy_(torch.as_tensor(joints, dtype=torch.float32))
        self.start_joint_velocities.copy_(torch.as_tensor(joint_velocities, dtype=torch.float32))

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        omega = torch.softmax(self.gating(x), dim=-1)
        h = self.input_dropout(x)
        for k, layer in enumerate(self.layers):
            h = layer(h, omega)
            if k < len(self.layers) - 1:
                h = self.dropout(nn.functional.elu(h))
        return h + self._carried(x), omega

    def _carried(self, x: torch.Tensor) -> torch.Tensor:
        """The normalised y that the residual blocks start from: x's previous-frame blocks in y's z-scores."""
        carried = torch.zeros(x.shape[0], Y_DIM, dtype=x.dtype)
        for ys, xs in residual_blocks(self.config.get("residual", "none")):
            physical = x[:, xs] * self.x_std[xs] + self.x_mean[xs]
            carried[:, ys] = (physical - self.y_mean[ys]) / self.y_std[ys]
        return carried

    def normalise_x(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.x_mean) / self.x_std

    def denormalise_y(self, y: torch.Tensor) -> torch.Tensor:
        return y * self.y_std + self.y_mean

    def predict(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Physical y (B, 103) and omega (B, K) from physical x (B, 137), in eval mode (no dropout)."""
        y, omega = self(self.normalise_x(x))
        return self.denormalise_y(y), omega


def load_model(path) -> MANN:
    """A saved checkpoint (config.json + model.safetensors), strict, in eval mode."""
    return MANN.from_pretrained(str(path), strict=True).eval()
