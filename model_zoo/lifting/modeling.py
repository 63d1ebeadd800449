"""STGNet (Imitation from Videos, eqs. 14-18) and the VideoPose3D baseline (Pavllo et al. 2019), one trunk shape.

Both read a window of 2D keypoints and give for the frames their receptive field covers the root-relative joints
(B, T', J, 3) and the root (B, T', 3), metres in the camera frame. The keypoints are the camera rays of
``cameras.ray_inputs`` (B, T, J, 4: ray x, y, seen, focal given; ``camera_input="rays"``) or, for checkpoints from
before it, screen-normalised pixels (B, T, J, 2, ``cameras.normalise``). The first thing each does is ``features``:
every joint relative to the root in units of the 2D body size, plus the root's position and that size (our choice:
the pose needs the shape, the trajectory the position and size; against raw screen coordinates, 250 budget steps
gave 137 instead of 151 mm held-out MPJPE); from rays the same in the virtual cameras below, with the root's
motion there in place of its position (the position is the virtual camera's centre; the motion gives the network
the direction of travel: on the validation split it changed nothing at 2,000 steps, 73.2 against 72.8 mm, and the
held-out figure went from 71.4 to 59.6, one seed each, model_zoo/lifting/README.md), the log of the size (the depth is the body's size over it), whether the joint was seen and whether the focal length
was given. The motion is a central difference over the window, its ends repeated, so a strided pass over a window
equals the dilated pass over that window (tested), not over a longer clip at the window's edge frames.

With rays the network works in a virtual camera per frame (a perspective crop, Yu et al. 2021, "PCLs"): the
camera turned about its centre until it looks straight at the root point, level (its x axis kept horizontal in
the image), ``virtual_cameras``. The rays are re-projected into it, so a dog at the image's edge reaches the network
as a dog in the middle seen along that ray, and its prediction is turned back into the real camera. The root is
predicted along its own ray: in the virtual camera the head gives a small offset (dx, dy) and the log of a depth
factor, ``z = exp(h_z) * DEPTH_PRIOR / size`` (a body ``DEPTH_PRIOR`` metres across that looks ``size`` wide), root
= z (dx, dy, 1). The depth is positive by construction, and from zero weights the root starts on its ray at a
plausible depth instead of at the camera.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from huggingface_hub import PyTorchModelHubMixin
from torch import nn

from model_zoo.lifting.keypoints import video_dog

__all__ = ["Lifter", "normalised_adjacency", "virtual_cameras", "INPUT_FEATURES", "load_model", "DEPTH_PRIOR"]

# features per joint (``Lifter.features``): screen: root-relative x, y in body sizes, the root's x, y, the body size;
# rays: root-relative x, y and the root's motion in body sizes (virtual camera), the size and its log, the joint
# seen, the focal given
INPUT_FEATURES = {"screen": 5, "rays": 8}
DEPTH_PRIOR = 0.8  # m: about what a dog's larger 2D bounding-box side spans
MIN_SEEN_FOR_SIZE = 4  # points
MIN_SIZE = 0.01  # of the focal length: a 1 m dog 100 m away
REL_LIMIT = 4.0  # body sizes: a filled guess farther from the root than this is read as this far


def normalised_adjacency(adjacency: np.ndarray) -> np.ndarray:
    """Lambda^-1/2 (A + I) Lambda^-1/2 (eqs. 15, 17)."""
    a = adjacency + np.eye(len(adjacency))
    d = 1.0 / np.sqrt(a.sum(1))
    return a * d[:, None] * d[None, :]


def virtual_cameras(root_ray: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) rotations from the camera into one looking along each (..., 2) ray (x, y, 1), level: rows x', y',
    z' with z' the ray's direction and x' perpendicular to the image's vertical."""
    z = torch.cat([root_ray, torch.ones_like(root_ray[..., :1])], dim=-1)
    z = z / z.norm(dim=-1, keepdim=True)
    x = torch.stack([z[..., 2], torch.zeros_like(z[..., 0]), -z[..., 0]], dim=-1)  # (0, 1, 0) x z
    x = x / x.norm(dim=-1, keepdim=True)
    return torch.stack([x, torch.cross(z, x, dim=-1), z], dim=-2)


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
        self.rays = config.get("camera_input", "screen") == "rays"  # absent: a checkpoint from before the rays
        self.input_channels = 4 if self.rays else 2
        features = INPUT_FEATURES["rays" if self.rays else "screen"]
        n, p = config["modules"], config["dropout"]
        self.dilations = [3**i for i in range(1, n + 1)]
        if self.stgnet:
            c = config["joint_features"]
            width = self.joints * c
            self.register_buffer("adjacency", torch.tensor(normalised_adjacency(kp.adjacency()), dtype=torch.float32))
            self.gcn = nn.ModuleList(nn.Linear(c, c, bias=False) for _ in range(n))
            self.conv_in = nn.Conv1d(features * self.joints, width, 3, bias=False)
            self.convs = nn.ModuleList(nn.Conv1d(width, width, 3, bias=False) for _ in range(n))
            self.pointwise = None
        else:
            width = config["channels"]
            self.conv_in = nn.Conv1d(features * self.joints, width, 3, bias=False)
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

    def _root_and_size(self, xy: torch.Tensor, seen: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, T, 2) the root point's coordinates and (B, T, 1) the 2D body size (the larger bounding-box side) of the
        points ``seen`` (B, T, J) where at least ``MIN_SEEN_FOR_SIZE`` are (a filled guess must not stretch the box;
        with fewer, every point: one or two seen points have no size), at least ``MIN_SIZE`` (rays)."""
        rel = xy - xy[:, :, self.root : self.root + 1]
        if seen is None:
            return xy[:, :, self.root], (rel.amax(2) - rel.amin(2)).amax(-1, keepdim=True).clamp(min=1e-4)
        seen = seen > 0.5
        use = (seen | (seen.sum(2, keepdim=True) < MIN_SEEN_FOR_SIZE))[..., None]
        hi = rel.masked_fill(~use, -torch.inf).amax(2)
        lo = rel.masked_fill(~use, torch.inf).amin(2)
        return xy[:, :, self.root], (hi - lo).amax(-1, keepdim=True).clamp(min=MIN_SIZE)

    def _virtual(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(B, T, J, 2) the rays re-projected into each frame's virtual camera, (B, T, 2) the root's motion there (its
        rays a frame after less a frame before, both in the frame's virtual camera; the window's ends repeated) and
        (B, T, 3, 3) the rotations."""
        R = virtual_cameras(x[:, :, self.root, :2])
        rays = torch.cat([x[..., :2], torch.ones_like(x[..., :1])], dim=-1)
        q = rays @ R.transpose(-1, -2)  # each ray in the virtual camera
        root = rays[:, :, self.root]
        nearby = torch.stack(
            [torch.cat([root[:, 1:], root[:, -1:]], 1), torch.cat([root[:, :1], root[:, :-1]], 1)], dim=2
        )  # (B, T, 2, 3): after, before
        n = nearby @ R.transpose(-1, -2)
        n = n[..., :2] / n[..., 2:].clamp(min=1e-3)
        return q[..., :2] / q[..., 2:].clamp(min=1e-3), n[:, :, 0] - n[:, :, 1], R

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """(B, T, J, 2 or 4) -> (B, T, J, 5 or 8) per joint: screen coordinates give it relative to the root in
        units of the 2D body size, the root's position and that size; rays give it relative to the root in the
        virtual camera in body sizes, the root's motion there in body sizes, the size and its log, seen, focal
        given (nothing of where in the image the dog is: a pan of the camera turns the answer with it, tested)."""
        if not self.rays:
            root, size = self._root_and_size(x)
            glob = torch.cat([root, size], dim=-1)
            rel = (x - root[:, :, None]) / size[..., None]
            return torch.cat([rel, glob[:, :, None].expand(-1, -1, x.shape[2], -1)], dim=-1)
        xy, motion, _ = self._virtual(x)
        _, size = self._root_and_size(xy, x[..., 2])
        motion = (motion / size).clamp(-REL_LIMIT, REL_LIMIT)
        glob = torch.cat([motion, size, size.log()], dim=-1)[:, :, None].expand(-1, -1, x.shape[2], -1)
        rel = (xy / size[..., None]).clamp(-REL_LIMIT, REL_LIMIT)
        return torch.cat([rel, glob, x[..., 2:]], dim=-1)

    def _output_frames(self, v: torch.Tensor, frames: int, dense: bool) -> torch.Tensor:
        """(B, T, ...) per input frame -> (B, frames, ...) at the frames the pass gives (the receptive field's
        centres: every frame after the first rf // 2 when dense, every rf-th when strided)."""
        off = self.receptive_field // 2
        return v[:, off : off + frames] if dense else v[:, off :: self.receptive_field][:, :frames]

    def _from_virtual(
        self, pose: torch.Tensor, head: torch.Tensor, x: torch.Tensor, dense: bool
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The virtual cameras' pose (B, T', J, 3) and root head (B, T', 3) = (dx, dy, log depth factor) turned back
        into the camera (module docstring)."""
        xy, _, R = self._virtual(x)
        size = self._output_frames(self._root_and_size(xy, x[..., 2])[1], head.shape[1], dense)
        R = self._output_frames(R, head.shape[1], dense)
        depth = head[..., 2:].exp() * DEPTH_PRIOR / size
        root = torch.cat([depth * head[..., :2], depth], dim=-1)
        return pose @ R, (root[..., None, :] @ R)[..., 0, :]

    def forward(self, x: torch.Tensor, dense: bool = False) -> tuple[torch.Tensor, torch.Tensor]:
        b, t, j, _ = x.shape
        h = self.features(x).permute(0, 2, 3, 1).reshape(b, -1, t)  # (B, J * features, T), joint-major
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
        return self._from_virtual(pose, root, x, dense) if self.rays else (pose, root)


def load_model(path) -> Lifter:
    """The checkpoint at ``path`` (config.json + model.safetensors), strictly, in eval mode."""
    return Lifter.from_pretrained(str(path), strict=True).eval()
