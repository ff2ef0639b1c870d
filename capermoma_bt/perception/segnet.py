"""The learned detector's network: a compact U-Net for semantic segmentation of RGB-D frames.

Written with ``torch.nn`` alone (no torchvision) and sized for one CPU core: a stride-2 stem,
depthwise-separable convolutions, at most 64 channels, four scales (1/2 to 1/16) and a decoder
back to 1/2 resolution; then either class logits at 1/2 that are upsampled bilinearly to the full
frame (``output_stride`` 2), or a residual refinement at full resolution that also sees the input
through a full-resolution stem, with logits at full resolution (``output_stride`` 1). Input is
four channels: RGB and the depth image (metres / 4, 0 where invalid). Instances are the connected
components of each class in the arg-max map (:func:`instances_from_probs`).

Weights are a plain ``state_dict`` saved with ``torch.save`` next to a metadata dict of strings,
numbers and lists (class names, catalogue hash, architecture, training settings), so loading uses
``torch.load(..., weights_only=True)``: no pickled code. This module imports torch; import it
lazily where torch is optional (tree tooling must not pay for it).
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from capermoma_bt.lazy_modules import lazy_module

cv2 = lazy_module("cv2")  # connected components, imported when instances are first extracted
#: The shipped weights, inside the package.
DEFAULT_WEIGHTS = Path(__file__).resolve().parent.parent / "data" / "segnet.pt"
#: The format tag stored in the metadata.
FORMAT = "capermoma-segnet-1"
#: Depth is fed as metres divided by this (and clipped to [0, 1.5]).
DEPTH_SCALE_M = 4.0
_RGB_MEAN = 0.45
_RGB_STD = 0.25


class _ConvBN(nn.Sequential):
    def __init__(
        self, cin: int, cout: int, k: int = 3, stride: int = 1, groups: int = 1, dilation: int = 1, act: bool = True
    ) -> None:
        layers: list[nn.Module] = [
            nn.Conv2d(cin, cout, k, stride, padding=dilation * (k // 2), dilation=dilation, groups=groups, bias=False),
            nn.BatchNorm2d(cout),
        ]
        if act:
            layers.append(nn.ReLU(inplace=True))
        super().__init__(*layers)


class _SepConv(nn.Sequential):
    """Depthwise 3x3 then pointwise 1x1, each with batch norm and ReLU."""

    def __init__(self, cin: int, cout: int, stride: int = 1, dilation: int = 1) -> None:
        super().__init__(_ConvBN(cin, cin, 3, stride, groups=cin, dilation=dilation), _ConvBN(cin, cout, 1))


class SegNet(nn.Module):
    """Compact U-Net: ``(N, 4, H, W)`` frames to ``(N, C, H/s, W/s)`` class logits, ``s`` = ``output_stride``.

    With ``output_stride=1`` a full-resolution refinement follows the 1/2 decoder: its features are
    upsampled to the frame and corrected by a residual branch that also sees the input through a
    full-resolution stem (``full_width`` channels), so that small far objects (a few pixels) get
    sharp masks. The branch's last batch norm starts at zero: a net grown from stride-2 weights
    starts out exactly as those weights (upsampled) and learns the refinement on top.

    Args:
        num_classes: classes including background (index 0).
        widths: channels at 1/2, 1/4, 1/8 and 1/16 of the input size.
        in_channels: 4 (RGB-D).
        output_stride: 2 (logits at 1/2 resolution) or 1 (full resolution).
        full_width: channels of the full-resolution stem (``output_stride=1`` only).
    """

    def __init__(
        self,
        num_classes: int,
        widths: Sequence[int] = (16, 24, 40, 64),
        in_channels: int = 4,
        output_stride: int = 2,
        full_width: int = 8,
    ) -> None:
        super().__init__()
        if output_stride not in (1, 2):
            raise ValueError(f"output_stride must be 1 or 2, not {output_stride}")
        self.output_stride = int(output_stride)
        w0, w1, w2, w3 = (int(w) for w in widths)
        self.stem = _ConvBN(in_channels, w0, 3, 2)
        self.down1 = nn.Sequential(_SepConv(w0, w1, 2), _SepConv(w1, w1))
        self.down2 = nn.Sequential(_SepConv(w1, w2, 2), _SepConv(w2, w2))
        self.down3 = nn.Sequential(_SepConv(w2, w3, 2), _SepConv(w3, w3, dilation=2), _SepConv(w3, w3))
        self.fuse2 = nn.Sequential(_ConvBN(w3 + w2, w2, 1), _SepConv(w2, w2))
        self.fuse1 = nn.Sequential(_ConvBN(w2 + w1, w1, 1), _SepConv(w1, w1))
        self.fuse0 = nn.Sequential(_ConvBN(w1 + w0, w0, 1), _SepConv(w0, w0))
        self.head = nn.Conv2d(w0, num_classes, 1)
        if self.output_stride == 1:
            wf = int(full_width)
            self.stem_full = _ConvBN(in_channels, wf, 3, 1)
            self.refine = nn.Sequential(
                _ConvBN(w0 + wf, w0, 1), _ConvBN(w0, w0, 3, groups=w0), _ConvBN(w0, w0, 1, act=False)
            )
            # the refine block's last _ConvBN: its batch norm starts at zero, so the block starts as a no-op
            nn.init.zeros_(cast(nn.BatchNorm2d, cast(_ConvBN, self.refine[-1])[1]).weight)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        s0 = self.stem(x)
        s1 = self.down1(s0)
        s2 = self.down2(s1)
        s3 = self.down3(s2)
        y = self.fuse2(torch.cat([_up(s3, s2), s2], 1))
        y = self.fuse1(torch.cat([_up(y, s1), s1], 1))
        y = self.fuse0(torch.cat([_up(y, s0), s0], 1))
        if self.output_stride == 1:
            y = _up(y, x)
            y = torch.relu(y + self.refine(torch.cat([y, self.stem_full(x)], 1)))
        return self.head(y)


def _up(x: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    return F.interpolate(x, size=like.shape[-2:], mode="bilinear", align_corners=False)


def frame_tensor(rgb: np.ndarray, depth_m: np.ndarray) -> torch.Tensor:
    """One ``(1, 4, H, W)`` float input from a uint8 RGB image and a depth image in metres (NaN invalid)."""
    x = np.empty((4, *rgb.shape[:2]), np.float32)
    x[:3] = (np.moveaxis(rgb[..., :3], -1, 0).astype(np.float32) * np.float32(1.0 / 255.0) - _RGB_MEAN) / _RGB_STD
    d = np.nan_to_num(depth_m.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)
    x[3] = np.clip(d * np.float32(1.0 / DEPTH_SCALE_M), 0.0, 1.5)
    return torch.from_numpy(x)[None]


def batch_tensor(rgb: torch.Tensor, depth_mm: torch.Tensor) -> torch.Tensor:
    """``(N, 4, H, W)`` inputs from uint8 ``(N, H, W, 3)`` RGB and uint16-valued ``(N, H, W)`` depth (mm)."""
    x = rgb.permute(0, 3, 1, 2).float().mul_(1.0 / 255.0).sub_(_RGB_MEAN).div_(_RGB_STD)
    d = (depth_mm.float() * (0.001 / DEPTH_SCALE_M)).clamp_(0.0, 1.5)
    return torch.cat([x, d[:, None]], 1)


def full_res_probs(logits: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """Softmax of the logits upsampled (bilinear) to ``size`` = (H, W)."""
    return torch.softmax(F.interpolate(logits, size=size, mode="bilinear", align_corners=False), dim=1)


@dataclass(frozen=True)
class LoadedModel:
    """A network with its metadata (``classes``, ``catalog_hash``, ``widths``...) and file hash."""

    net: SegNet
    meta: Mapping[str, Any]
    sha256: str

    @property
    def classes(self) -> tuple[str, ...]:
        return tuple(self.meta["classes"])


def file_sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def save_weights(path: str | Path, net: SegNet, meta: Mapping[str, Any]) -> str:
    """Write the ``state_dict`` and ``meta`` (plain values only); return the file's sha256."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().clone().contiguous() for k, v in net.state_dict().items()}
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save({"format": FORMAT, "meta": dict(meta), "state_dict": state}, tmp)
    tmp.replace(path)
    return file_sha256(path)


def load_weights(path: str | Path | None = None, *, fuse: bool = False) -> LoadedModel:
    """Load weights written by :func:`save_weights` (``weights_only=True``) into an eval-mode net.

    ``fuse``: fold the batch norms into the convolutions (:func:`fuse_batch_norms`), for inference.

    Raises:
        FileNotFoundError: no such file.
        ValueError: not a weights file of this format.
    """
    path = Path(path) if path is not None else DEFAULT_WEIGHTS
    blob = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} weights file")
    meta = blob["meta"]
    net = SegNet(
        len(meta["classes"]),
        widths=meta["widths"],
        output_stride=int(meta.get("output_stride", 2)),
        full_width=int(meta.get("full_width", 8)),
    )
    net.load_state_dict(blob["state_dict"])
    net.eval()
    if fuse:
        fuse_batch_norms(net)
    return LoadedModel(net, meta, file_sha256(path))


def fuse_batch_norms(net: nn.Module) -> nn.Module:
    """Fold every eval-mode batch norm into the convolution before it (same outputs, fewer ops).

    The network can only be used for inference afterwards.
    """
    for module in net.modules():
        if not isinstance(module, _ConvBN):
            continue
        # a _ConvBN is a Conv2d then a BatchNorm2d (an Identity once folded)
        conv, bn = module[0], module[1]
        if isinstance(conv, nn.Conv2d) and isinstance(bn, nn.BatchNorm2d):
            running_mean, running_var = bn.running_mean, bn.running_var
            if running_mean is None or running_var is None:  # no running statistics: nothing to fold
                continue
            scale = bn.weight.detach() / torch.sqrt(running_var + bn.eps)
            # a Conv2d holds pairs; torch's stub types its attributes as tuple[int, ...]
            fused = nn.Conv2d(
                conv.in_channels,
                conv.out_channels,
                cast("tuple[int, int]", conv.kernel_size),
                cast("tuple[int, int]", conv.stride),
                cast("str | tuple[int, int]", conv.padding),
                cast("tuple[int, int]", conv.dilation),
                conv.groups,
                bias=True,
            )
            with torch.no_grad():
                fused.weight.copy_(conv.weight * scale[:, None, None, None])
                bias = conv.bias.detach() if conv.bias is not None else torch.zeros_like(scale)
                cast(torch.Tensor, fused.bias).copy_(bn.bias.detach() + (bias - running_mean) * scale)  # bias=True
            module[0] = fused
            module[1] = nn.Identity()
    net.eval()
    return net


def instances_from_probs(
    probs: np.ndarray, wanted: Sequence[int], *, min_pixels: int = 8
) -> list[tuple[int, float, np.ndarray, int]]:
    """Connected components of the arg-max map of full-resolution probabilities, per wanted class.

    Args:
        probs: ``(C, H, W)`` class probabilities.
        wanted: class indices to extract.
        min_pixels: smaller components are dropped.

    Returns:
        ``(class, mean probability, bool mask, pixel count)`` per component.
    """
    arg = probs.argmax(0)
    return _components([(int(c), arg == c, probs[c]) for c in wanted], min_pixels)


def instances_from_logits(
    logits: np.ndarray, size: tuple[int, int], wanted: Sequence[int], *, min_pixels: int = 8
) -> list[tuple[int, float, np.ndarray, int]]:
    """:func:`instances_from_probs` of low-resolution logits, without upsampling every class.

    For each wanted class ``c`` the margin ``l_c - max_{j != c} l_j`` (positive where ``c`` wins the
    arg-max) is upsampled bilinearly (half-pixel centres, as :func:`full_res_probs`) and thresholded
    at 0; the class probability is upsampled the same way for the score. Two channels per wanted
    class instead of all of them: the detector asks for one label in a trial.

    Args:
        logits: ``(C, h, w)`` class logits (the network's output for one frame).
        size: the full frame's ``(H, W)``.
        wanted: class indices to extract.
        min_pixels: smaller components are dropped.
    """
    h, w = size
    if logits.shape[1:] == (h, w):
        return _full_res_instances(logits, wanted, min_pixels)
    z = logits - logits.max(0, keepdims=True)
    e = np.exp(z)
    probs = e / e.sum(0, keepdims=True)
    items = []
    for c in wanted:
        others = np.delete(logits, c, axis=0).max(0)
        margin = logits[c] - others
        if margin.max() <= 0.0:
            continue
        if margin.shape == (h, w):  # full-resolution logits
            up, p = margin, probs[c]
        else:
            up = cv2.resize(np.ascontiguousarray(margin, np.float32), (w, h), interpolation=cv2.INTER_LINEAR)
            p = cv2.resize(np.ascontiguousarray(probs[c], np.float32), (w, h), interpolation=cv2.INTER_LINEAR)
        items.append((int(c), up > 0.0, p))
    return _components(items, min_pixels)


def _full_res_instances(
    logits: np.ndarray, wanted: Sequence[int], min_pixels: int
) -> list[tuple[int, float, np.ndarray, int]]:
    """:func:`instances_from_logits` of full-resolution logits (``output_stride`` 1).

    A class wins a pixel where its logit reaches the maximum over the classes (one plane-wise
    maximum, much faster than an arg-max along the class axis); each wanted class's components and
    probabilities are taken only inside the bounding box of its pixels (a far apple costs a few
    hundred pixels, not a frame).
    """
    top_all = logits.max(0)
    h, w = top_all.shape
    out = []
    for c in wanted:
        binary = logits[c] >= top_all
        rows = np.flatnonzero(binary.any(1))
        if rows.size == 0:
            continue
        cols = np.flatnonzero(binary[rows[0] : rows[-1] + 1].any(0))
        y0, y1, x0, x1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
        sub = binary[y0:y1, x0:x1]
        region = logits[:, y0:y1, x0:x1]
        top = region.max(0)
        prob = np.exp(region[c] - top) / np.exp(region - top).sum(0)
        for cls, score, mask, count in _components([(int(c), sub, prob)], min_pixels):
            full = np.zeros((h, w), bool)
            full[y0:y1, x0:x1] = mask
            out.append((cls, score, full, count))
    return out


def _components(items, min_pixels: int) -> list[tuple[int, float, np.ndarray, int]]:
    out = []
    for c, binary, prob in items:
        if not binary.any():
            continue
        n, lab, stats, _ = cv2.connectedComponentsWithStats(binary.astype(np.uint8), connectivity=8)
        for k in range(1, n):
            count = int(stats[k, cv2.CC_STAT_AREA])
            if count < min_pixels:
                continue
            x, y, bw, bh = (
                int(stats[k, i]) for i in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH, cv2.CC_STAT_HEIGHT)
            )
            mask = np.zeros(binary.shape, bool)
            sub = lab[y : y + bh, x : x + bw] == k
            mask[y : y + bh, x : x + bw] = sub
            score = float(prob[y : y + bh, x : x + bw][sub].mean())
            out.append((int(c), score, mask, count))
    return out
