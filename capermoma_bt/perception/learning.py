"""Training and evaluation of the learned detector's network on rendered data sets.

A data set is a directory written by :func:`capermoma_bt.sim.perception_data.generate` (npz
shards and a manifest). :func:`train` fits :class:`~capermoma_bt.perception.segnet.SegNet` from
scratch on random crops at full resolution (so objects keep the size they have in a frame),
with pixel cross-entropy weighted towards the rare object classes, AdamW and a one-cycle
learning-rate schedule, and writes the weights after every epoch. :func:`evaluate` runs the
detector exactly as a trial does (full frame in, detections out) on a validation set and
reports, per class: pixel mask IoU (over the whole set), instance precision and recall at the
detector's score threshold, AP at mask IoU 0.5, and how often a red non-round decoy is taken for
an apple; plus the latency of one frame on one CPU core.

Instances smaller than ``min_gt_pixels`` visible pixels are "ignore" regions (COCO's crowd
rule): a detection on one is neither a hit nor a false positive, and missing one costs nothing.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.nn import functional as F

from capermoma_bt.errors import UserError
from capermoma_bt.perception import segnet
from capermoma_bt.perception.dataset import load_manifest
from capermoma_bt.robot.camera_model import xtion_intrinsics
from capermoma_bt.robot.interface import CameraFrame


@dataclass(frozen=True)
class TrainSettings:
    """Training hyper-parameters (recorded in the weights' metadata)."""

    epochs: int = 12
    batch: int = 8
    crop: tuple[int, int] = (96, 128)  # (height, width) of the random training crops
    lr: float = 4e-3
    weight_decay: float = 1e-4
    widths: tuple[int, int, int, int] = (16, 32, 48, 64)
    class_weight_power: float = 0.35
    class_weight_max: float = 8.0
    seed: int = 0
    threads: int = 2
    object_crops: float = 0.7  # share of the crops centred near an object pixel
    focus: tuple[str, ...] = ("apple", "mustard_bottle", "coffee_cup")
    focus_crops: float = 0.0  # share of the crops centred near a pixel of a focus kind (when the frame has one)
    stop_after: int | None = None  # stop after this many epochs of the ``epochs``-long schedule
    decoy_crops: float = 0.0  # share of the crops centred near a red non-round decoy (when the frame has one)
    output_stride: int = 2  # 1: full-resolution logits (the refinement of :class:`segnet.SegNet`)
    dice_weight: float = 0.0  # weight of the soft Dice loss of the object classes in a batch
    dice_predicted: bool = True  # the Dice also counts classes that are predicted but absent (False: stage 6)


@dataclass
class Data:
    """A data set in memory: uint8 RGB, uint16 depth (mm), uint8 class and instance maps."""

    rgb: np.ndarray
    depth: np.ndarray
    classes: np.ndarray
    instances: np.ndarray
    inst_class: np.ndarray
    inst_decoy: np.ndarray
    manifest: dict[str, Any]

    def __len__(self) -> int:
        return int(self.rgb.shape[0])


def load_data(directories: Sequence[str | Path], limit: int | None = None, *, labels_only: bool = False) -> Data:
    """Read one or more generated data sets (their class lists must agree).

    ``labels_only``: skip the instance maps (training needs only the class maps), which saves an
    eighth of the memory; the instance fields are then empty arrays.
    """
    parts: dict[str, list[np.ndarray]] = {
        k: [] for k in ("rgb", "depth", "classes", "instances", "inst_class", "inst_decoy")
    }
    manifest: dict[str, Any] | None = None
    for d in directories:
        m = load_manifest(d)
        if manifest is not None and m["classes"] != manifest["classes"]:
            raise UserError(f"{d}: its classes differ from {directories[0]}'s; regenerate one of them")
        manifest = manifest or m
        for shard in m["shards"]:
            with np.load(Path(d) / shard) as z:
                for k in parts:
                    if labels_only and k.startswith("inst"):
                        continue
                    parts[k].append(z[k])
    assert manifest is not None
    arrays = {}
    for k in list(parts):  # one key at a time, so the peak memory is the data plus one array
        v = parts.pop(k)
        arrays[k] = np.concatenate(v) if v else np.zeros((0,), np.uint8)
        if limit is not None:
            arrays[k] = np.ascontiguousarray(arrays[k][:limit])
    return Data(**arrays, manifest={**manifest, "sources": [str(d) for d in directories]})


def class_weights(classes: np.ndarray, num_classes: int, power: float, cap: float) -> np.ndarray:
    """Cross-entropy weights: ``(f_background / f_c) ** power``, clipped to [1, cap]; background 1."""
    counts = np.bincount(classes.reshape(-1), minlength=num_classes).astype(np.float64)
    freq = counts / counts.sum()
    w = np.ones(num_classes)
    for c in range(1, num_classes):
        w[c] = cap if freq[c] == 0 else float(np.clip((freq[0] / freq[c]) ** power, 1.0, cap))
    return w


def train(
    data: Data,
    out: str | Path,
    settings: TrainSettings,
    *,
    val: Data | None = None,
    init: str | Path | None = None,
    log: Callable[[str], None] = print,
    progress: Callable[[int], None] | None = None,
    log_every: int = 0,
) -> dict[str, Any]:
    """Train (from scratch, or on from the weights ``init``); write ``out`` after every epoch.

    ``log_every``: also log the running loss every this many steps (0: only after each epoch).

    Returns:
        The metadata of the last epoch's weights.
    """
    torch.manual_seed(settings.seed)
    torch.set_num_threads(max(1, settings.threads))
    rng = np.random.default_rng(settings.seed)
    classes = list(data.manifest["classes"])
    net = segnet.SegNet(len(classes), widths=settings.widths, output_stride=settings.output_stride)
    history: list[dict[str, Any]] = []
    if init is not None:
        start = segnet.load_weights(init)
        if list(start.classes) != classes or list(start.meta["widths"]) != list(settings.widths):
            raise UserError(f"{init}: its classes or widths differ from this training's; train from scratch")
        if int(start.meta.get("output_stride", 2)) < settings.output_stride:
            raise UserError(f"{init}: full-resolution weights cannot start a stride-{settings.output_stride} training")
        # a stride-2 start grows into a stride-1 net: the refinement's layers are new (and start as identity)
        missing, unexpected = net.load_state_dict(start.net.state_dict(), strict=False)
        if unexpected or any(not k.startswith(("stem_full.", "refine.")) for k in missing):
            raise UserError(f"{init}: its layers do not fit this network ({', '.join([*unexpected, *missing][:4])})")
        if missing:
            log(
                f"{init}: grown to output stride {settings.output_stride}; new layers: "
                f"{len({k.split('.')[0] for k in missing})} ({len(missing)} tensors)"
            )
        history = [
            *start.meta.get("history", []),
            {
                "sha256": start.sha256,
                "epochs": start.meta.get("epochs_done"),
                "train_data": start.meta.get("train_data"),
                "train_settings": start.meta.get("train_settings"),
            },
        ]
    weights = torch.tensor(
        class_weights(data.classes, len(classes), settings.class_weight_power, settings.class_weight_max),
        dtype=torch.float32,
    )
    steps_per_epoch = max(1, len(data) // settings.batch)
    opt = torch.optim.AdamW(net.parameters(), lr=settings.lr, weight_decay=settings.weight_decay)
    sched = torch.optim.lr_scheduler.OneCycleLR(
        opt, max_lr=settings.lr, total_steps=settings.epochs * steps_per_epoch, pct_start=0.15
    )
    ch, cw = settings.crop
    n, h, w = data.classes.shape
    focus_ids = np.array([classes.index(f) for f in settings.focus if f in classes], np.uint8)
    if ch > h or cw > w:
        raise UserError(f"crop {ch}x{cw} is larger than the images ({h}x{w})")
    meta: dict[str, Any] = {}
    t_start = time.perf_counter()
    last = settings.epochs if settings.stop_after is None else min(settings.epochs, settings.stop_after)
    for epoch in range(last):
        net.train()
        order = rng.permutation(n)
        total, count = 0.0, 0
        for step in range(steps_per_epoch):
            idx = np.sort(order[step * settings.batch : (step + 1) * settings.batch])
            rgb, depth, lab = _crops(
                data, idx, ch, cw, rng, settings.object_crops, focus_ids, settings.focus_crops, settings.decoy_crops
            )
            x = segnet.batch_tensor(torch.from_numpy(rgb), torch.from_numpy(depth.astype(np.int32)))
            y = torch.from_numpy(lab.astype(np.int64))
            logits = net(x)
            if logits.shape[-2:] != (ch, cw):
                logits = F.interpolate(logits, size=(ch, cw), mode="bilinear", align_corners=False)
            loss = F.cross_entropy(logits, y, weight=weights)
            if settings.dice_weight > 0:
                loss = loss + settings.dice_weight * dice_loss(logits, y, predicted=settings.dice_predicted)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach())
            count += 1
            if progress is not None:
                progress(1)
            if log_every and (step + 1) % log_every == 0:
                log(
                    f"epoch {epoch + 1} step {step + 1}/{steps_per_epoch}: loss {total / count:.4f} "
                    f"({time.perf_counter() - t_start:.0f} s)"
                )
        net.eval()
        line = f"epoch {epoch + 1}/{settings.epochs}: loss {total / max(count, 1):.4f}"
        val_iou = None
        if val is not None:
            val_iou = mean_pixel_iou(net, val, classes, limit=120)
            line += "; val pixel IoU " + ", ".join(f"{c} {v:.3f}" for c, v in val_iou.items())
        meta = {
            "classes": classes,
            "catalog_hash": data.manifest["catalog_hash"],
            "widths": list(settings.widths),
            "epochs_done": epoch + 1,
            "train_settings": _plain(asdict(settings)),
            "train_data": {
                "sources": data.manifest["sources"],
                "images": len(data),
                "seed": data.manifest["seed"],
                "preset": data.manifest["preset"],
            },
            "class_weights": [float(v) for v in weights],
            "train_seconds": round(time.perf_counter() - t_start, 1),
            "final_loss": round(total / max(count, 1), 5),
            "input": "rgb+depth",
            "output_stride": settings.output_stride,
            "image_size": [int(w), int(h)],
            "history": history,
        }
        sha = segnet.save_weights(out, net, meta)
        log(line + f"; wrote {out} (sha256 {sha[:12]})")
    return meta


def dice_loss(logits: torch.Tensor, target: torch.Tensor, *, predicted: bool = True) -> torch.Tensor:
    """Soft Dice loss (1 - Dice) averaged over the object classes in ``target`` or in the arg-max.

    Each class's Dice is over the whole batch, so a class that covers a few pixels (a far apple)
    counts as much as one that fills the crop; a class that is predicted but absent costs
    ``1 - 1 / (1 + its probability mass)``, so false positives weigh as much as misses. A batch
    with no object pixels in either gives 0. ``predicted=False``: only the classes in ``target``.
    """
    probs = torch.softmax(logits, 1)
    seen = torch.unique(target)
    if predicted:
        seen = torch.cat([seen, torch.unique(logits.detach().argmax(1))])
    present = [int(c) for c in torch.unique(seen).tolist() if c > 0]
    if not present:
        return logits.new_zeros(())
    idx = torch.tensor(present, dtype=torch.long)
    p = probs[:, idx]
    g = (target[:, None] == idx[None, :, None, None]).to(p.dtype)
    inter = (p * g).sum((0, 2, 3))
    denom = p.sum((0, 2, 3)) + g.sum((0, 2, 3))
    return (1.0 - (2.0 * inter + 1.0) / (denom + 1.0)).mean()


def _plain(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def _crops(
    data: Data,
    idx: np.ndarray,
    ch: int,
    cw: int,
    rng: np.random.Generator,
    object_crops: float,
    focus_ids: np.ndarray | None = None,
    focus_crops: float = 0.0,
    decoy_crops: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n, h, w = len(idx), *data.classes.shape[1:]
    rgb = np.empty((n, ch, cw, 3), np.uint8)
    depth = np.empty((n, ch, cw), np.uint16)
    lab = np.empty((n, ch, cw), np.uint8)
    for k, i in enumerate(idx):
        # most crops are centred near an object pixel, so that small far objects are seen often
        v0, u0 = int(rng.integers(0, h - ch + 1)), int(rng.integers(0, w - cw + 1))
        r = rng.random()
        decoy = None
        if decoy_crops > 0 and r >= 1.0 - decoy_crops and data.inst_decoy.ndim == 2 and data.inst_decoy[i].any():
            decoy = np.isin(data.instances[i][::4, ::4], np.flatnonzero(data.inst_decoy[i]))
        if decoy is not None and decoy.any():
            ys, xs = np.nonzero(decoy)
            j = int(rng.integers(ys.size))
            v0 = int(np.clip(ys[j] * 4 - ch // 2 + rng.integers(-ch // 4, ch // 4 + 1), 0, h - ch))
            u0 = int(np.clip(xs[j] * 4 - cw // 2 + rng.integers(-cw // 4, cw // 4 + 1), 0, w - cw))
        elif r < object_crops + focus_crops:
            small = data.classes[i][::4, ::4]
            ys, xs = np.nonzero(np.isin(small, focus_ids) if r < focus_crops and focus_ids is not None else small)
            if ys.size == 0:
                ys, xs = np.nonzero(small)
            if ys.size:
                j = int(rng.integers(ys.size))
                v0 = int(np.clip(ys[j] * 4 - ch // 2 + rng.integers(-ch // 4, ch // 4 + 1), 0, h - ch))
                u0 = int(np.clip(xs[j] * 4 - cw // 2 + rng.integers(-cw // 4, cw // 4 + 1), 0, w - cw))
        sl = (slice(v0, v0 + ch), slice(u0, u0 + cw))
        r, d, c = data.rgb[i][sl], data.depth[i][sl], data.classes[i][sl]
        if rng.random() < 0.5:
            r, d, c = r[:, ::-1], d[:, ::-1], c[:, ::-1]
        rgb[k], depth[k], lab[k] = r, d, c
    return rgb, depth, lab


def predict_probs(net: segnet.SegNet, rgb: np.ndarray, depth_mm: np.ndarray) -> np.ndarray:
    """Full-resolution class probabilities ``(N, C, H, W)`` of a batch of stored frames."""
    with torch.inference_mode():
        x = segnet.batch_tensor(torch.from_numpy(rgb), torch.from_numpy(depth_mm.astype(np.int32)))
        return segnet.full_res_probs(net(x), rgb.shape[1:3]).numpy()


def mean_pixel_iou(
    net: segnet.SegNet, data: Data, classes: Sequence[str], batch: int = 16, limit: int = 300
) -> dict[str, float]:
    """Pixel IoU per object class over (the first ``limit`` images of) a data set."""
    inter = np.zeros(len(classes))
    union = np.zeros(len(classes))
    for s in range(0, min(len(data), limit), batch):
        e = min(s + batch, len(data), limit)
        arg = predict_probs(net, data.rgb[s:e], data.depth[s:e]).argmax(1)
        gt = data.classes[s:e]
        for c in range(1, len(classes)):
            p, g = arg == c, gt == c
            inter[c] += np.count_nonzero(p & g)
            union[c] += np.count_nonzero(p | g)
    return {classes[c]: float(inter[c] / union[c]) for c in range(1, len(classes)) if union[c] > 0}


# ------------------------------------------------------------------------------------------
# evaluation
# ------------------------------------------------------------------------------------------
def average_precision(scores: Sequence[float], hits: Sequence[bool], n_gt: int) -> float:
    """All-point interpolated AP (PASCAL VOC 2010+) of ranked detections; NaN without ground truth."""
    if n_gt == 0:
        return float("nan")
    if len(scores) == 0:
        return 0.0
    order = np.argsort(-np.asarray(scores, float), kind="stable")
    tp = np.asarray(hits, bool)[order].astype(float)
    ctp, cfp = np.cumsum(tp), np.cumsum(1.0 - tp)
    recall = ctp / n_gt
    precision = ctp / np.maximum(ctp + cfp, 1e-12)
    mrec = np.concatenate([[0.0], recall, [1.0]])
    mpre = np.concatenate([[0.0], precision, [0.0]])
    for i in range(len(mpre) - 2, -1, -1):
        mpre[i] = max(mpre[i], mpre[i + 1])
    idx = np.flatnonzero(mrec[1:] != mrec[:-1])
    return float(np.sum((mrec[idx + 1] - mrec[idx]) * mpre[idx + 1]))


def match_frame(
    dets: Sequence[tuple[str, float, np.ndarray]],
    instances: np.ndarray,
    inst_class: np.ndarray,
    classes: Sequence[str],
    *,
    min_gt_pixels: int,
    iou_threshold: float = 0.5,
) -> tuple[list[tuple[str, float, bool]], dict[str, int]]:
    """Greedy matching of one frame's detections to its ground-truth instances, per class.

    A detection that matches no counted instance but lies at least half on ignored (tiny)
    instances of its label is on an ignore region too (COCO's crowd rule: intersection over the
    detection's area), so a blob on a 12-pixel far apple is not a false positive merely because
    the IoU of two few-pixel masks is below 0.5.

    Returns:
        ``(label, score, hit)`` per detection that is not on an ignored instance, and the number
        of counted ground-truth instances per label.
    """
    ids, counts = np.unique(instances[instances > 0], return_counts=True)
    gt_by_label: dict[str, list[tuple[int, int]]] = {}
    for i, n in zip(ids.tolist(), counts.tolist(), strict=True):
        c = int(inst_class[i])
        if c > 0:
            gt_by_label.setdefault(classes[c], []).append((i, n))
    n_gt = {lab: sum(1 for _, n in v if n >= min_gt_pixels) for lab, v in gt_by_label.items()}
    used: set[int] = set()
    out: list[tuple[str, float, bool]] = []
    for label, score, mask in sorted(dets, key=lambda d: -d[1]):
        best, best_iou, best_n = None, 0.0, 0
        for i, n in gt_by_label.get(label, []):
            if i in used:
                continue
            g = instances == i
            inter = np.count_nonzero(g & mask)
            if inter == 0:
                continue
            iou = inter / float(np.count_nonzero(g | mask))
            if iou > best_iou:
                best, best_iou, best_n = i, iou, n
        if best is not None and best_iou >= iou_threshold:
            used.add(best)
            if best_n < min_gt_pixels:
                continue  # on an ignored (tiny) instance: neither hit nor false positive
            out.append((label, score, True))
        else:
            tiny = [i for i, n in gt_by_label.get(label, []) if n < min_gt_pixels]
            if tiny and np.count_nonzero(mask & np.isin(instances, tiny)) >= 0.5 * np.count_nonzero(mask):
                continue  # mostly on ignored instances: an ignore region as well
            out.append((label, score, False))
    return out, n_gt


def evaluate(
    detector_factory: Callable[[], Any],
    data: Data,
    *,
    min_gt_pixels: int = 20,
    score_threshold: float = 0.3,
    decoy_label: str = "apple",
    latency_frames: int = 50,
    one_label_factory: Callable[[], Any] | None = None,
    progress: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Run a detector on every frame of ``data``; per-class metrics, decoy confusions and latency.

    Args:
        detector_factory: makes the detector (``labels=None``: every class).
        data: the validation set.
        min_gt_pixels: smaller ground-truth instances are ignore regions.
        score_threshold: the operating point for precision and recall (the tracker's minimum).
        decoy_label: the label a red decoy must not be taken for.
        latency_frames: frames timed on one CPU core (torch.set_num_threads(1)).
        one_label_factory: makes the detector for one label, as a trial uses it; its latency is
            timed on the same frames (the evaluation itself asks for every class).
    """
    classes = list(data.manifest["classes"])
    detector = detector_factory()
    n, h, w = data.classes.shape
    intr = xtion_intrinsics(w, h)
    inter = np.zeros(len(classes))
    union = np.zeros(len(classes))
    ranked: dict[str, list[tuple[float, bool]]] = {c: [] for c in classes[1:]}
    n_gt = {c: 0 for c in classes[1:]}
    decoy_frames = confused_frames = 0
    times: list[float] = []
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        for k in range(n):
            depth = data.depth[k].astype(np.float32) * np.float32(0.001)
            depth[data.depth[k] == 0] = np.nan
            frame = CameraFrame(float(k), data.rgb[k], depth, np.full((h, w), -1, np.int32), intr, np.eye(4), {})
            t0 = time.perf_counter()
            dets = detector.detect(frame)
            dt = time.perf_counter() - t0
            if k < latency_frames:
                times.append(dt)
            sem = np.zeros((h, w), np.uint8)
            for d in sorted(dets, key=lambda d: d.score):
                sem[d.mask] = classes.index(d.label)
            gt = data.classes[k]
            for c in range(1, len(classes)):
                pm, gm = sem == c, gt == c
                inter[c] += np.count_nonzero(pm & gm)
                union[c] += np.count_nonzero(pm | gm)
            matched, counts = match_frame(
                [(d.label, d.score, d.mask) for d in dets],
                data.instances[k],
                data.inst_class[k],
                classes,
                min_gt_pixels=min_gt_pixels,
            )
            for label, score, hit in matched:
                ranked[label].append((score, hit))
            for label, m in counts.items():
                n_gt[label] += m
            decoys = [
                i
                for i in np.flatnonzero(data.inst_decoy[k])
                if np.count_nonzero(data.instances[k] == i) >= min_gt_pixels
            ]
            if decoys:
                decoy_frames += 1
                on_decoy = np.isin(data.instances[k], decoys)
                if any(
                    d.label == decoy_label
                    and d.score >= score_threshold
                    and np.count_nonzero(d.mask & on_decoy) >= 0.5 * d.pixel_count()
                    for d in dets
                ):
                    confused_frames += 1
            if progress is not None:
                progress(1)
        one_label: list[float] = []
        if one_label_factory is not None:
            single = one_label_factory()
            for k in range(min(n, latency_frames)):
                depth = data.depth[k].astype(np.float32) * np.float32(0.001)
                depth[data.depth[k] == 0] = np.nan
                frame = CameraFrame(float(k), data.rgb[k], depth, np.full((h, w), -1, np.int32), intr, np.eye(4), {})
                t0 = time.perf_counter()
                single.detect(frame)
                one_label.append(time.perf_counter() - t0)
    finally:
        torch.set_num_threads(threads)
    per_class: dict[str, dict[str, float]] = {}
    for c, label in enumerate(classes):
        if c == 0:
            continue
        r = ranked[label]
        scores = [s for s, _ in r]
        hits = [hh for _, hh in r]
        at = [(s, hh) for s, hh in r if s >= score_threshold]
        tp = sum(1 for _, hh in at if hh)
        per_class[label] = {
            "mask_iou": float(inter[c] / union[c]) if union[c] > 0 else float("nan"),
            "precision": tp / len(at) if at else float("nan"),
            "recall": tp / n_gt[label] if n_gt[label] else float("nan"),
            "ap50": average_precision(scores, hits, n_gt[label]),
            "instances": n_gt[label],
            "detections": len(at),
        }
    ms = np.asarray(times) * 1000.0
    ms1 = np.asarray(one_label) * 1000.0
    try:
        load = round(os.getloadavg()[0], 1)
    except (OSError, AttributeError):  # pragma: no cover - no load average on this platform
        load = None
    return {
        "frames": n,
        "image_size": f"{w}x{h}",
        "load_average": load,
        "classes": per_class,
        "min_gt_pixels": min_gt_pixels,
        "score_threshold": score_threshold,
        "decoy": {
            "label": decoy_label,
            "frames_with_decoy": decoy_frames,
            "frames_confused": confused_frames,
            "rate": confused_frames / decoy_frames if decoy_frames else float("nan"),
        },
        "latency_ms": {
            "frames": len(times),
            "threads": 1,
            "median": float(np.median(ms)) if ms.size else None,
            "p95": float(np.percentile(ms, 95)) if ms.size else None,
            "mean": float(ms.mean()) if ms.size else None,
            "one_label_median": float(np.median(ms1)) if ms1.size else None,
            "one_label_p95": float(np.percentile(ms1, 95)) if ms1.size else None,
        },
        "data": {
            "sources": data.manifest.get("sources"),
            "seed": data.manifest.get("seed"),
            "preset": data.manifest.get("preset"),
        },
    }


def format_report(result: Mapping[str, Any]) -> str:
    """A Markdown table of an :func:`evaluate` result."""
    lines = ["| class | mask IoU | precision | recall | AP50 | instances |", "|---|---|---|---|---|---|"]
    for label, m in result["classes"].items():
        lines.append(
            f"| {label} | {_f(m['mask_iou'])} | {_f(m['precision'])} | {_f(m['recall'])} | "
            f"{_f(m['ap50'])} | {m['instances']} |"
        )
    d, lat = result["decoy"], result["latency_ms"]
    lines.append("")
    lines.append(
        f"Red non-round decoys taken for '{d['label']}': {d['frames_confused']} of {d['frames_with_decoy']} "
        f"frames with a decoy ({_pct(d['rate'])})."
    )
    if lat["median"] is not None:
        lines.append(
            f"Latency per {result.get('image_size', 'frame')} frame, one CPU core, {lat['frames']} frames, "
            f"every class: median {lat['median']:.1f} ms, p95 {lat['p95']:.1f} ms"
            + (
                f"; one label (as a trial asks): median {lat['one_label_median']:.1f} ms, "
                f"p95 {lat['one_label_p95']:.1f} ms"
                if lat.get("one_label_median") is not None
                else ""
            )
            + f" (load average {result.get('load_average', '?')})."
        )
    return "\n".join(lines)


def _f(v: float) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3f}"


def _pct(v: float) -> str:
    return "-" if isinstance(v, float) and math.isnan(v) else f"{100.0 * v:.2f} %"


def write_json(path: str | Path, value: Any) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(value, indent=2, default=float) + "\n")
