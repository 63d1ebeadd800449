"""STGNet (Imitation from Videos, eqs. 14-18) and the VideoPose3D baseline (Pavllo et al. 2019), one trunk shape.

Both read a window of 2D keypoints (B, T, J, 2), screen-normalised (``cameras.normalise``), and give for the
frames their receptive field covers the root-relative joints (B, T', J, 3) and the root (B, T', 3), metres in the
camera frame. The first thing each does is ``features``: every joint relative to the root in units of the 2D body
size, plus the root's screen position and that size (our choice: the pose needs the shape, the trajectory the
position and size; against raw screen coordinates, 250 budget steps gave 137 instead of 151 mm held-out MPJPE).
The two heads start at zero (measured: with PyTorch's default initialisation the first predictions were 2.4 m off
and STGNet fitted one batch of 256 windows to 122 mm in 150 steps; from zero, to 25 mm). Receptive field 3^(N+1):
an input layer of kernel 3, then N residual modules with kernel 3 and dilations 3, 9, 27, 81.

**STGNet**: features per joint (B, J, c, T). The input layer is VideoPose3D's (a temporal convolution of the 5 J
input features to J x c channels); each STG module is
``F_GCN = Lambda^-1/2 (A + I) Lambda^-1/2 F W`` (eq. 15, A the keypoint skeleton's adjacency, W: c x c shared by the
joints), ``F_TCN = Conv(F_GCN)`` (eq. 16, a dilated temporal convolution over the J x c channels, so joints far
apart in the graph meet too) and ``STG(F) = SELU(BN(F_TCN)) + slice(F)`` (eq. 18; slice = the residual cropped to
the frames the convolution keeps). Two 1x1 heads: pose and root. (With a graph convolution in the input layer as
well, information went through the smoothing A_hat without a residual path around it, and one batch fitted to 94
instead of 80 mm in 150 steps: the input layer is left without one.)

**VideoPose3D**: the 5 J input features as channels; input Conv1d(5 J, C, 3); blocks of [Conv1d(C, C, 3, dilation d),
BN, ReLU, dropout, Conv1d(C, C, 1), BN, ReLU, dropout] + the cropped residual. The original trains its root
trajectory with a second, separate network; here it is a second head on the same trunk, as STGNet's, so the two
compare at one budget (Table II).

Training runs the strided form (VideoPose3D's "optimised" training: stride 3 instead of dilation, the same
weights, one output frame per window); inference the dilated form over a whole clip (``dense=True``).
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from huggingface_hub import PyTorchModelHubMixin
from torch import nn

from model_zoo.lifting.keypoints import video_dog

__all__ = ["Lifter", "normalised_adjacency", "INPUT_FEATURES", "load_model"]

INPUT_FEATURES = 5  # per joint: root-relative x, y in body sizes; the root's screen x, y; the body size


def normalised_adjacency(adjacency: np.ndarray) -> np.ndarray:
    """Lambda^-1/2 (A + I) Lambda^-1/2 (eqs. 15, 17)."""
    a = adjacency + np.eye(len(adjacency))
    d = 1.0 / np.sqrt(a.sum(1))
    return a * d[:, None] * d[None, :]


def _crop(x: torch.Tensor, dilation: int, dense: bool) -> torch.Tensor:
    """slice(F): the residual's frames that a kernel-3 convolution keeps."""
    return x[:, :, dilation:-dilation] if dense else x[:, :, 1::3]


class Lifter(nn.Module, PyTorchModelHubMixin, library_name="motionhub", tags=["lifting", "stgnet", "dog"]):
    """``Lifter(config)`` (``LiftingConfig.to_dict()``); ``forward(x (B, T, J, 2), dense) -> (pose, root)``."""

    def __init__(self, config: dict) -> None:
        super().__init__()
        self.config = dict(config)
        kp = video_dog()
        self.joints, self.root = kp.num_joints, kp.root
        self.stgnet = config["model"] == "stgnet"
        n, p = config["modules"], config["dropout"]
        self.dilations = [3**i for i in range(1, n + 1)]
        if self.stgnet:
            c = config["joint_features"]
            width = self.joints * c
            self.register_buffer("adjacency", torch.tensor(normalised_adjacency(kp.adjacency()), dtype=torch.float32))
            self.gcn = nn.ModuleList(nn.Linear(c, c, bias=False) for _ in range(n))
            self.conv_in = nn.Conv1d(INPUT_FEATURES * self.joints, width, 3, bias=False)
            self.convs = nn.ModuleList(nn.Conv1d(width, width, 3, bias=False) for _ in range(n))
            self.pointwise = None
        else:
            width = config["channels"]
            self.conv_in = nn.Conv1d(INPUT_FEATURES * self.joints, width, 3, bias=False)
            self.convs = nn.ModuleList(nn.Conv1d(width, width, 3, bias=False) for _ in range(n))
            self.pointwise = nn.ModuleList(nn.Conv1d(width, width, 1, bias=False) for _ in range(n))
            self.bn_point = nn.ModuleList(nn.BatchNorm1d(width, momentum=0.1) for _ in range(n))
        self.bn_in = nn.BatchNorm1d(width, momentum=0.1)
        self.bns = nn.ModuleList(nn.BatchNorm1d(width, momentum=0.1) for _ in range(n))
        self.act = nn.SELU() if self.stgnet else nn.ReLU()
        self.drop = nn.Dropout(p)
        self.pose_head = nn.Conv1d(width, 3 * self.joints, 1)
        self.root_head = nn.Conv1d(width, 3, 1)
        for head in (self.pose_head, self.root_head):  # start at zero, not at metres of noise (README)
            nn.init.zeros_(head.weight)
            nn.init.zeros_(head.bias)

    @property
    def receptive_field(self) -> int:
        return 3 ** (len(self.dilations) + 1)

    def _graph_conv(self, conv: nn.Conv1d, linear: nn.Linear) -> torch.Tensor:
        """The weights of Conv(GCN(F)) (eqs. 15-16) as one convolution's.

        The graph convolution is linear and per frame: on joint-major channels it is the matrix
        kron(A_hat, W^T) (J c_out x J c_in), so Conv(GCN(F)) is a convolution with weights W_k kron(A_hat, W^T), k the
        kernel taps: the same function as the two steps in sequence (tested), at the cost of one convolution."""
        graph = torch.kron(self.adjacency, linear.weight)  # (J c_out, J c_in)
        return torch.einsum("oik,ij->ojk", conv.weight, graph)

    def _conv(self, k: int | None, x: torch.Tensor, dilation: int, dense: bool) -> torch.Tensor:
        conv = self.conv_in if k is None else self.convs[k]
        weight = conv.weight
        if self.stgnet and k is not None:
            weight = self._graph_conv(conv, self.gcn[k])
        if dense:
            return F.conv1d(x, weight, conv.bias, dilation=dilation)
        return F.conv1d(x, weight, conv.bias, stride=3)

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """(B, T, J, 2) screen coordinates -> (B, T, J, 5): each joint relative to the root in units of the 2D body
        size (the larger bounding-box side), then the root's screen position and that size, repeated per joint."""
        root = x[:, :, self.root : self.root + 1]
        rel = x - root
        size = (rel.amax(2) - rel.amin(2)).amax(-1, keepdim=True).clamp(min=1e-4)  # (B, T, 1)
        glob = torch.cat([root[:, :, 0], size], dim=-1)[:, :, None].expand(-1, -1, x.shape[2], -1)
        return torch.cat([rel / size[..., None], glob], dim=-1)

    def forward(self, x: torch.Tensor, dense: bool = False) -> tuple[torch.Tensor, torch.Tensor]:
        b, t, j, _ = x.shape
        h = self.features(x).permute(0, 2, 3, 1).reshape(b, INPUT_FEATURES * j, t)  # (B, J * 5, T), joint-major
        h = self.drop(self.act(self.bn_in(self._conv(None, h, 1, dense))))
        for k, d in enumerate(self.dilations):
            res = _crop(h, d, dense)
            h = self.drop(self.act(self.bns[k](self._conv(k, h, d, dense))))
            if self.pointwise is not None:
                h = self.drop(self.act(self.bn_point[k](self.pointwise[k](h))))
            h = res + h
        pose = self.pose_head(h).view(b, j, 3, -1).permute(0, 3, 1, 2)  # (B, T', J, 3)
        pose = pose - pose[:, :, self.root : self.root + 1]
        root = self.root_head(h).permute(0, 2, 1)
        return pose, root


def load_model(path) -> Lifter:
    """The checkpoint at ``path`` (config.json + model.safetensors), strictly, in eval mode."""
    return Lifter.from_pretrained(str(path), strict=True).eval()
