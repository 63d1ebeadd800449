"""Dog Code networks (paper sections 3.2, 3.3 and 5.0.2): FSQ, encoders, decoders, discriminators.

- ``FSQ``: each of the n latent channels is bounded by floor(L/2) tanh and rounded, with
  straight-through gradients: exactly L^n codes per chain (81 for L = 3, n = 4).
- ``ChainEncoder`` x 2 per domain (E^I, E^Q): three 1D convolutions over time (kernel 11, 128 hidden,
  the first two with stride 2 and ELU): a 60-frame window becomes 15 latent frames.
- ``Decoder`` (D^I, D^Q, D^Qrear): linear upsampling x2 before each of the first two of three
  convolutions (256 hidden, ELU).
- ``Discriminator`` (C^I, C^Q, C^Qrear): per-frame MLP 128-64-32-1 with ELU; it returns logits and the
  losses use ``binary_cross_entropy_with_logits``, the sigmoid of the paper folded in for stability.

``DogCode`` holds them all with the data normalisation and the neutral dog pose as buffers, and
saves as ``PyTorchModelHubMixin`` (config.json + model.safetensors). Its online path
(``map_last_frame``) decodes only a window's last frame, keeps E^I's values from update to update
(``EncoderStream``), and runs its convolutions of a few frames as matrix products (``_matmul_conv``);
both equal the windowed networks (tested).
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from huggingface_hub import PyTorchModelHubMixin
from torch import nn

from hub.errors import ConfigError

__all__ = ["FSQ", "ChainEncoder", "Decoder", "Discriminator", "DogCode", "EncoderStream", "streamed_latents"]


class FSQ(nn.Module):
    """Finite scalar quantisation (Mentzer et al. 2024) for odd L: z -> round(floor(L/2) tanh z)."""

    def __init__(self, levels: int) -> None:
        super().__init__()
        if levels < 2:
            raise ConfigError(f"FSQ needs L >= 2 levels, got {levels}")
        self.levels = levels
        self.half = (
            levels - 1
        ) / 2  # floor(L/2) for odd L; for even L the grid is shifted by 1/2 (the paper's "slight adjustment")
        self.offset = 0.0 if levels % 2 else 0.5

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        bounded = self.half * torch.tanh(z) - self.offset
        if not (
            torch.is_grad_enabled() and z.requires_grad
        ):  # no gradient to pass: b + (round(b) - b) is round(b) exactly
            return torch.round(bounded) + self.offset
        return bounded + (torch.round(bounded) - bounded).detach() + self.offset

    def codes(self, z: torch.Tensor) -> torch.Tensor:
        """Integer code index per latent frame (..., n) -> (...,) in [0, L^n)."""
        digits = torch.round(self.half * torch.tanh(z) - self.offset + self.half).long()
        base = self.levels ** torch.arange(z.shape[-1], device=z.device)
        return (digits * base).sum(-1)


def _conv(c_in: int, c_out: int, kernel: int, stride: int = 1) -> nn.Conv1d:
    return nn.Conv1d(c_in, c_out, kernel, stride=stride, padding=kernel // 2)


class ChainEncoder(nn.Module):
    def __init__(self, c_in: int, hidden: int, latent: int, kernel: int) -> None:
        super().__init__()
        self.net = nn.Sequential(
            _conv(c_in, hidden, kernel, 2),
            nn.ELU(),
            _conv(hidden, hidden, kernel, 2),
            nn.ELU(),
            _conv(hidden, latent, kernel),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, C, T) -> (B, n, T / 4)
        return self.net(x)


class Decoder(nn.Module):
    def __init__(self, c_in: int, hidden: int, c_out: int, kernel: int) -> None:
        super().__init__()
        up = nn.Upsample(scale_factor=2, mode="linear", align_corners=False)
        self.net = nn.Sequential(
            up,
            _conv(c_in, hidden, kernel),
            nn.ELU(),
            nn.Upsample(scale_factor=2, mode="linear", align_corners=False),
            _conv(hidden, hidden, kernel),
            nn.ELU(),
            _conv(hidden, c_out, kernel),
        )

    def forward(self, z: torch.Tensor) -> torch.Tensor:  # (B, 2n, T / 4) -> (B, C, T)
        return self.net(z)


class Discriminator(nn.Module):
    def __init__(self, c_in: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        layers, width = [], c_in
        for h in hidden:
            layers += [nn.Linear(width, h), nn.ELU()]
            width = h
        self.net = nn.Sequential(*layers, nn.Linear(width, 1))

    def forward(self, frames: torch.Tensor) -> torch.Tensor:  # (..., C) -> (...,) logits
        return self.net(frames)[..., 0]


class Domain(nn.Module):
    """One domain's autoencoder: an encoder per front chain, FSQ (or none), a decoder, a discriminator."""

    def __init__(self, chain_dim: int, cfg: dict, quantize: bool) -> None:
        super().__init__()
        k, n = cfg["kernel"], cfg["latent"]
        self.encoders = nn.ModuleList([ChainEncoder(chain_dim, cfg["encoder_hidden"], n, k) for _ in range(2)])
        self.fsq = FSQ(cfg["levels"]) if quantize else None
        self.decoder = Decoder(2 * n, cfg["decoder_hidden"], 2 * chain_dim, k)
        self.discriminator = Discriminator(2 * chain_dim, tuple(cfg["discriminator_hidden"]))
        self.chain_dim = chain_dim

    def encode(self, x: torch.Tensor) -> torch.Tensor:
        """(B, T, 2 * chain_dim) normalised -> (B, 2n, T / 4) latent (quantised when FSQ is on)."""
        x = x.transpose(1, 2)
        z = [enc(x[:, k * self.chain_dim : (k + 1) * self.chain_dim]) for k, enc in enumerate(self.encoders)]
        if self.fsq is not None:
            z = [self.fsq(c.transpose(1, 2)).transpose(1, 2) for c in z]
        return torch.cat(z, dim=1)

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        return self.decoder(z).transpose(1, 2)


class DogCode(
    nn.Module,
    PyTorchModelHubMixin,
    library_name="motionhub",
    tags=["dogcode", "motion-retargeting", "quadruped"],
    license="cc-by-nc-4.0",
):
    """E^I, D^I, C^I (intermediate domain), E^Q, D^Q, C^Q (dog front legs), D^Qrear, C^Qrear, buffers."""

    def __init__(self, config: dict, skeleton: dict, input_dim: int = 48) -> None:
        super().__init__()
        self.config, self.skeleton = dict(config), skeleton
        quantize = config["variant"] in ("ours", "nor")
        chain = config["chain_dim"]
        self.intermediate = Domain(input_dim // 2, config, quantize)
        self.dog = Domain(chain, config, quantize)
        self.rear_decoder = Decoder(
            2 * config["latent"], config["decoder_hidden"], config["rear_dim"], config["kernel"]
        )
        self.rear_discriminator = Discriminator(2 * chain + config["rear_dim"], tuple(config["discriminator_hidden"]))
        for name, size in (
            ("i_mean", input_dim),
            ("i_std", input_dim),
            ("q_mean", 2 * chain),
            ("q_std", 2 * chain),
            ("rear_mean", config["rear_dim"]),
            ("rear_std", config["rear_dim"]),
            ("neutral_pose", 6 * 21 + 3),
        ):
            self.register_buffer(name, torch.ones(size) if name.endswith("std") else torch.zeros(size))

    def set_normalisation(self, i: torch.Tensor, q: torch.Tensor, rear: torch.Tensor, neutral: torch.Tensor) -> None:
        for key, data in (("i", i), ("q", q), ("rear", rear)):
            getattr(self, f"{key}_mean").copy_(data.mean(0))
            getattr(self, f"{key}_std").copy_(data.std(0).clamp_min(1e-3))
        self.neutral_pose.copy_(neutral)

    # -- the mapping ------------------------------------------------------------------------------
    def map_front(self, intermediate: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """m^I windows (B, T, 48), unnormalised -> (dog front legs (B, T, 48), rear + hips (B, T, 69)), unnormalised."""
        z = self.intermediate.encode((intermediate - self.i_mean) / self.i_std)
        front = self.dog.decode(z) * self.q_std + self.q_mean
        rear = self.rear_decoder(z).transpose(1, 2) * self.rear_std + self.rear_mean
        return front, rear

    def map_last_frame(
        self, intermediate: torch.Tensor, streams: list[EncoderStream] | None = None, ends: list[int] | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The last frame of ``map_front`` (B, 48) and (B, 69), exactly, for a fraction of the decoders' work.

        With padding p = kernel // 2, each convolution's last output frame reads its last p + 1 input
        frames (and p frames of zero padding): the decoders run on the last p + 1 latent frames, and
        every stage computes only the p + 1 frames the next one reads (``_last_decoded``). With
        ``streams`` (one per window, kept by the caller from update to update) and ``ends`` (how many
        frames each window has taken in so far), E^I computes only what the frames taken in since the
        stream's last call change (``EncoderStream``)."""
        x = (intermediate - self.i_mean) / self.i_std
        if streams is None:
            z = self.intermediate.encode(x)[..., -(self.config["kernel"] // 2 + 1) :]
        else:
            z = streamed_latents(self.intermediate, x.transpose(1, 2), streams, ends)
        front, rear = _last_decoded([self.dog.decoder, self.rear_decoder], z)
        return front * self.q_std + self.q_mean, rear * self.rear_std + self.rear_mean

    def forward(self, intermediate: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.map_front(intermediate)


def _last_decoded(decoders: list[Decoder], z: torch.Tensor) -> list[torch.Tensor]:
    """The decoders' last output frames (B, C) from their last p + 1 latent frames z (B, 2n, p + 1), p = kernel // 2.

    Upsampling x2 (linear, half-pixel) of the p + 1 frames gives 2p + 2; the next convolution's last
    p + 1 outputs read all but the first of them, whose value the crop's clamped left edge would
    change anyway, and p frames of zero padding on the right. So each stage is: drop the first
    frame, pad p zeros on the right, convolve without padding -> p + 1 frames; the last convolution
    reads those p + 1 and gives one frame (tested against ``map_front``). The decoders (D^Q and D^Qrear,
    reading the same codes) run side by side: one product for their first stages, one grouped for the second."""
    (w1, b1), (w2, b2) = _stacked(decoders, 1), _stacked(decoders, 4, groups=len(decoders))
    up, act, pad = decoders[0].net[0], nn.functional.elu, nn.functional.pad
    p = decoders[0].net[1].padding[0]
    h = act(_matmul_conv(pad(up(z)[..., 1:], (0, p)), w1, b1))
    h = act(_matmul_conv(pad(up(h)[..., 1:], (0, p)), w2, b2))
    return [
        _matmul_conv(pad(part, (0, p)), *_stacked([d], 6))[..., -1]
        for d, part in zip(decoders, h.chunk(len(decoders), dim=1))
    ]


def _matmul_conv(
    x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor, *, stride: int = 1, dilation: int = 1
) -> torch.Tensor:
    """``conv1d`` without padding, as unfold and one (batched) matrix product, with the weights as ``_stacked`` lays
    them out ((groups, C/groups x k, out/groups), bias (groups, 1, out/groups)): the online path's inputs are a few
    frames long, where oneDNN's convolution costs 20-150 us a call whatever its size (benchmarks/README.md)."""
    b, c, length = x.shape
    groups, c_group = weight.shape[0], c // weight.shape[0]
    k = weight.shape[1] // c_group
    cols = x.reshape(b, groups, c_group, length).unfold(-1, dilation * (k - 1) + 1, stride)  # (b, g, c/g, n, k)
    cols = cols[..., ::dilation] if dilation > 1 else cols
    n = cols.shape[3]
    y = torch.baddbmm(bias, cols.permute(1, 0, 3, 2, 4).reshape(groups, b * n, c_group * k), weight)  # (g, b n, out/g)
    return y.reshape(groups, b, n, -1).permute(1, 0, 3, 2).reshape(b, -1, n)


class EncoderStream:
    """A live window's E^I activations that read no padding, kept from one update to the next (``streamed_latents``).

    E^I's first two convolutions (stride 2) at every frame of the window whose kernel stays inside it: ``c1``, the
    first's outputs (after ELU) at window positions p .. T-1-p (stride 1: both phases, as the window moves on one frame
    at a time), and ``c2``, the second's at 3p .. T-1-3p (dilation 2 over ``c1``), for both chains ((2H, T-2p) and
    (2H, T-6p)). A frame's value there depends on the frames around it only, not on where the window ends, so when the
    window moves on by n frames the old values move n places and only n new ones are computed."""

    __slots__ = ("c1", "c2", "at")

    def __init__(self) -> None:
        self.c1: torch.Tensor | None = None
        self.c2: torch.Tensor | None = None
        self.at = 0  # how many frames the window had taken in when these were computed


def streamed_latents(domain: Domain, x: torch.Tensor, streams: list[EncoderStream], ends: list[int]) -> torch.Tensor:
    """The last p + 1 latent frames (B, 2n, p + 1) of ``domain.encode`` for normalised windows x (B, 2C, T) that
    have taken in ``ends`` frames so far (their ``streams`` know how many they had seen), the streams moved on with
    them.

    Beside the streams' values (``EncoderStream``) only the right edge is computed, each stage as the windowed
    encoder does it with its zero padding: the first convolution's outputs whose kernel passes the window's end,
    the second's that read them, and the p + 1 latent frames from the second's last frames. For T = 60, p = 5:
    3 + 4 + 6 output frames per chain instead of 30 + 15 + 15; equal to ``encode`` up to float rounding (the
    sums run in another order; tested). Which frames each stage needs is worked out in ``_stream_layout``."""
    (w1, b1), (w2, b2), (w3, b3) = weights = [_stacked(list(domain.encoders), k, groups=2) for k in (0, 2, 4)]
    p = domain.encoders[0].net[0].padding[0]
    lay = _stream_layout(x.shape[-1], p)
    c1, c2 = _moved_on(weights, x, streams, ends, p)
    pad, act = nn.functional.pad, nn.functional.elu
    edge1 = act(_matmul_conv(pad(x[..., lay.edge1_from :], (0, p)), w1, b1, stride=2))
    edge2 = act(_matmul_conv(pad(torch.cat([c1[..., lay.c1_used], edge1], dim=-1), (0, p)), w2, b2, stride=2))
    z = _matmul_conv(pad(torch.cat([c2[..., lay.c2_used], edge2], dim=-1), (0, p)), w3, b3)
    if domain.fsq is not None:
        z = domain.fsq(z)
    return z


class _StreamLayout(NamedTuple):
    c1_used: slice  # the c1 values the second convolution's edge outputs read (first-stage outputs inside the window)
    edge1_from: int  # the window frame the first convolution's edge outputs start reading from
    c2_used: slice  # the c2 values among the second convolution's outputs the latent frames read


def _stream_layout(window: int, p: int) -> _StreamLayout:
    """Which frames each stage needs for the last p + 1 latent frames of a window of T frames.

    The last p + 1 of the T/4 latent frames read the second convolution's outputs from i2 = T/4 - 2p - 1 on; of those,
    the ones at window position 4i <= T-1-3p are in c2 (c2 index 4i - 3p), the rest are computed from the first
    convolution's outputs from m = 2 (last c2 output + 1) - p on: those at position 2m <= T-1-p from c1 (index
    2m - p), the rest from the window with its zero padding."""
    if window % 4 or window // 4 - 2 * p - 1 < 0 or 4 * (window // 4 - 2 * p - 1) < 3 * p:
        raise ValueError(
            f"a streamed encoder needs windows of 4k frames long enough for kernel {2 * p + 1}, got {window}"
        )
    i2, last2 = window // 4 - 2 * p - 1, (window - 1 - 3 * p) // 4
    m, last1 = 2 * (last2 + 1) - p, (window - 1 - p) // 2
    return _StreamLayout(
        slice(2 * m - p, 2 * last1 - p + 1, 2), 2 * (last1 + 1) - p, slice(4 * i2 - 3 * p, 4 * last2 - 3 * p + 1, 4)
    )


def _stacked(modules: list[nn.Module], k: int, groups: int = 1) -> tuple[torch.Tensor, torch.Tensor]:
    """Layer k of each module's ``net``, concatenated along the outputs and laid out for ``_matmul_conv`` with
    ``groups`` groups (one product over all of them, or a grouped one), kept on the first layer until a parameter
    changes."""
    convs = [m.net[k] for m in modules]
    key = (groups, *((id(c), c.weight._version, c.bias._version) for c in convs))
    cached = getattr(convs[0], "_stacked", None)
    if cached is None or cached[0] != key:
        weight, bias = torch.cat([c.weight for c in convs]).detach(), torch.cat([c.bias for c in convs]).detach()
        out, c_group, kernel = weight.shape
        layout = weight.reshape(groups, out // groups, c_group * kernel).transpose(1, 2).contiguous()
        cached = (key, layout, bias.reshape(groups, 1, out // groups).contiguous())
        object.__setattr__(convs[0], "_stacked", cached)
    return cached[1], cached[2]


def _moved_on(
    weights: list, x: torch.Tensor, streams: list[EncoderStream], ends: list[int], p: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Each window's c1 (B, 2H, T-2p) and c2 (B, 2H, T-6p), the streams moved on to their ``ends``: the windows moved
    on by the same number of frames in one batch, a stream seen for the first time (or moved on by its whole c2) anew."""
    (w1, b1), (w2, b2), _ = weights
    conv, act, t = _matmul_conv, nn.functional.elu, x.shape[-1]
    c1, c2 = [None] * len(streams), [None] * len(streams)
    groups: dict[int, list[int]] = {}
    for b, (s, end) in enumerate(zip(streams, ends)):
        n, s.at = end - s.at, end
        groups.setdefault(n if s.c1 is not None and 0 < n < t - 6 * p else 0, []).append(b)
    for n, rows in groups.items():
        xs = x if len(rows) == len(streams) else x[rows]
        if n == 0:
            a1 = act(conv(xs, w1, b1))
            a2 = act(conv(a1, w2, b2, dilation=2))
        else:
            a1 = torch.cat(
                [torch.stack([streams[b].c1 for b in rows])[..., n:], act(conv(xs[..., -(2 * p + n) :], w1, b1))], -1
            )
            a2 = torch.cat(
                [
                    torch.stack([streams[b].c2 for b in rows])[..., n:],
                    act(conv(a1[..., -(4 * p + n) :], w2, b2, dilation=2)),
                ],
                -1,
            )
        for b, v1, v2 in zip(rows, a1.unbind(0), a2.unbind(0)):
            streams[b].c1, streams[b].c2, c1[b], c2[b] = v1, v2, v1, v2
    return (a1, a2) if len(groups) == 1 else (torch.stack(c1), torch.stack(c2))  # one group: all the windows, in order
