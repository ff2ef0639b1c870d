"""``capermoma perception``: render data sets, train and evaluate the learned detector.

``dataset`` renders procedural scenes in the simulator; ``train`` fits the network on CPU and
writes the weights after every epoch; ``eval`` runs the learned detector (or any detector that
needs no ground truth) on a validation set and prints per-class mask IoU, precision, recall,
AP50, decoy confusions and latency. torch and pybullet are imported by the handlers only.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from capermoma_bt import cli_args
from capermoma_bt.errors import UserError
from capermoma_bt.framework.registry import load_group
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.perception.detection import Detector

# named here, imported on use: the renderer needs the simulator, training and evaluation need torch
perception_data = lazy_module("capermoma_bt.sim.perception_data", cache=False)
dataset_settings = lazy_module("capermoma_bt.sim.dataset_settings", cache=False)
learning = lazy_module("capermoma_bt.perception.learning", cache=False)
evaluation = lazy_module("capermoma_bt.perception.evaluation", cache=False)
dataset = lazy_module("capermoma_bt.perception.dataset", cache=False)
segnet = lazy_module("capermoma_bt.perception.segnet", cache=False)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT (e.g. 320x240), not {text!r}") from None
    if w < 32 or h < 32 or w % 16 or h % 16:
        raise argparse.ArgumentTypeError(f"size {text}: width and height must be multiples of 16, at least 32")
    return w, h


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, not {v}")
    return v


def register(subparsers: argparse._SubParsersAction) -> None:
    """the learned detector: render training data, train, evaluate

    Render labelled RGB-D frames of procedural scenes in the simulator, train the learned detector's
    network on them (CPU) and evaluate it on frames rendered with other seeds and settings. See
    docs/perception-model.md.
    """
    sub = cli_args.add_command_group(subparsers, "perception", metavar="STEP", **cli_args.doc_help(register))

    ds = sub.add_parser(
        "dataset",
        help="render a labelled data set of procedural scenes",
        description="Render N labelled frames (RGB, depth, class and instance maps from the "
        "segmentation buffer) into npz shards under --out; a seed fixes them all.",
    )
    ds.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    ds.add_argument("--images", type=_positive_int, required=True, metavar="N", help="how many frames")
    ds.add_argument("--seed", type=int, required=True, metavar="S", help="generator seed")
    ds.add_argument("--size", type=_size, default=(320, 240), metavar="WxH", help="frame size (default 320x240)")
    ds.add_argument(
        "--preset",
        choices=("train", "val"),
        default="train",
        help="generator settings: train (default) or val (more clutter and decoys, other lighting mix)",
    )
    cli_args.add_no_progress_option(ds)
    ds.set_defaults(func=dataset_command)

    tr = sub.add_parser(
        "train",
        help="train the network from scratch on CPU",
        description="Train on one or more data sets; the weights are written after every epoch.",
    )
    tr.add_argument("--data", type=Path, nargs="+", required=True, metavar="DIR", help="training data set(s)")
    tr.add_argument("--val", type=Path, metavar="DIR", help="validation set: pixel IoU printed after each epoch")
    tr.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="FILE",
        help="weights file (default: the package's capermoma_bt/data/segnet.pt)",
    )
    tr.add_argument(
        "--init",
        type=Path,
        default=None,
        metavar="FILE",
        help="go on from these weights (same classes) instead of starting from scratch",
    )
    tr.add_argument("--epochs", type=_positive_int, default=12, metavar="N", help="epochs (default 12)")
    tr.add_argument(
        "--stop-after",
        type=_positive_int,
        default=None,
        metavar="N",
        help="stop after N epochs of the --epochs-long learning-rate schedule",
    )
    tr.add_argument(
        "--object-crops",
        type=float,
        default=0.7,
        metavar="P",
        help="share of the training crops centred near an object (default 0.7)",
    )
    tr.add_argument(
        "--focus-crops",
        type=float,
        default=0.0,
        metavar="P",
        help="share of the crops centred near an apple, mustard bottle or coffee cup (default 0)",
    )
    tr.add_argument(
        "--decoy-crops",
        type=float,
        default=0.0,
        metavar="P",
        help="share of the crops centred near a red non-round decoy (default 0)",
    )
    tr.add_argument(
        "--class-weight-max",
        type=float,
        default=8.0,
        metavar="W",
        help="cap of the object classes' loss weights (default 8)",
    )
    tr.add_argument(
        "--output-stride",
        type=int,
        choices=(1, 2),
        default=2,
        metavar="S",
        help="1: full-resolution logits (a refinement on top of the 1/2 decoder); 2: half (default)",
    )
    tr.add_argument(
        "--dice",
        type=float,
        default=0.0,
        metavar="W",
        help="weight of a soft Dice loss of the object classes, added to the cross-entropy (default 0)",
    )
    tr.add_argument(
        "--dice-present-only",
        action="store_true",
        help="the Dice counts only the classes a batch contains, not those predicted but absent",
    )
    tr.add_argument("--batch", type=_positive_int, default=8, metavar="N", help="crops per step (default 8)")
    tr.add_argument("--lr", type=float, default=4e-3, help="peak learning rate (default 4e-3)")
    tr.add_argument("--threads", type=_positive_int, default=2, metavar="N", help="torch threads (default 2)")
    tr.add_argument("--seed", type=int, default=0, metavar="S", help="training seed (default 0)")
    tr.add_argument("--limit", type=_positive_int, default=None, metavar="N", help="use only the first N frames")
    cli_args.add_no_progress_option(tr)
    tr.set_defaults(func=train_command)

    ev = sub.add_parser("eval", **cli_args.doc_help(eval_command))
    ev.add_argument("--data", type=Path, nargs="+", required=True, metavar="DIR", help="validation set(s)")
    ev.add_argument(
        "--detector",
        default="learned",
        metavar="NAME",
        help="detector plugin (default learned; color also works; oracle needs ground truth)",
    )
    ev.add_argument("--weights", type=Path, default=None, metavar="FILE", help="weights of the learned detector")
    ev.add_argument("--json", type=Path, default=None, metavar="FILE", help="also write the result as JSON")
    ev.add_argument(
        "--min-gt-pixels",
        type=_positive_int,
        default=20,
        metavar="N",
        help="smaller instances are ignore regions (default 20, the oracle's min_pixels)",
    )
    ev.add_argument("--limit", type=_positive_int, default=None, metavar="N", help="use only the first N frames")
    cli_args.add_no_progress_option(ev)
    ev.set_defaults(func=eval_command)


class _Bar:
    """A rich progress bar (or nothing)."""

    def __init__(self, what: str, total: int, enabled: bool) -> None:
        self.enabled = enabled
        if enabled:
            self._progress = Progress(
                TextColumn(what), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), TimeRemainingColumn()
            )
            self._task = self._progress.add_task(what, total=total)

    def __enter__(self) -> _Bar:
        if self.enabled:
            self._progress.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self.enabled:
            self._progress.__exit__(*exc)

    def advance(self, n: int = 1) -> None:
        if self.enabled:
            self._progress.advance(self._task, n)

    def log(self, line: str) -> None:
        if self.enabled:
            self._progress.console.print(line)
        else:
            print(line, flush=True)


def dataset_command(args: argparse.Namespace) -> int:
    settings = replace(dataset_settings.PRESETS[args.preset], width=args.size[0], height=args.size[1])
    with _Bar("rendering", args.images, not args.no_progress) as bar:
        manifest = perception_data.generate(
            args.out, images=args.images, seed=args.seed, settings=settings, preset=args.preset, progress=bar.advance
        )
    print(
        f"{manifest['images']} frames in {len(manifest['shards'])} shard(s) under {args.out}; classes: "
        f"{', '.join(manifest['classes'][1:])} (catalogue {manifest['catalog_hash']})"
    )
    return 0


def train_command(args: argparse.Namespace) -> int:
    data = dataset.load_data(args.data, limit=args.limit, labels_only=args.decoy_crops <= 0)
    val = dataset.load_data([args.val], labels_only=True) if args.val is not None else None
    settings = cli_args.settings_from_args(
        learning.TrainSettings, args, dice_weight=args.dice, dice_predicted=not args.dice_present_only
    )
    out = args.out or segnet.DEFAULT_WEIGHTS
    steps = (settings.stop_after or settings.epochs) * max(1, len(data) // settings.batch)
    with _Bar("training", steps, not args.no_progress) as bar:
        meta = learning.train(
            data,
            out,
            settings,
            val=val,
            init=args.init,
            log=bar.log,
            progress=bar.advance,
            log_every=0 if not args.no_progress else 100,
        )
    print(
        f"weights: {out} (sha256 {segnet.file_sha256(out)}); {meta['epochs_done']} epochs, "
        f"{meta['train_seconds']:.0f} s"
    )
    return 0


def eval_command(args: argparse.Namespace) -> int:
    """per-class mask IoU, precision/recall, AP50, decoy rate and latency

    Run a detector on every frame of a validation set as a trial would (RGB-D in, detections out) and
    report the metrics; latency is timed on one CPU core.
    """
    entries = load_group("capermoma_bt.detectors", Detector)
    if args.detector not in entries:
        raise UserError(f"detector '{args.detector}' is not installed (installed: {', '.join(entries) or 'none'})")
    if args.detector == "oracle":
        raise UserError(
            "the oracle detector reads the segmentation buffer, which validation frames do not carry; "
            "evaluate learned or color"
        )
    params = {"weights": str(args.weights)} if args.weights is not None else {}
    if params and args.detector != "learned":
        raise UserError("--weights is a parameter of the learned detector only")
    cls = entries[args.detector].obj
    data = dataset.load_data(args.data, limit=args.limit)
    known = list(data.manifest["classes"][1:])

    def factory():
        if args.detector == "learned":
            return cls(**params)
        return cls(labels=[c for c in known if c in getattr(cls(), "table", {})])

    if args.detector == "learned":
        trained = list(factory().classes)
        if trained != list(data.manifest["classes"]):
            raise UserError(
                f"{args.data[0]}: its classes ({len(data.manifest['classes']) - 1} kinds) are not the ones the "
                f"weights were trained on ({len(trained) - 1} kinds); render the validation set with this "
                f"catalogue ('capermoma perception dataset --preset val')"
            )
    with _Bar("evaluating", len(data), not args.no_progress) as bar:
        result = evaluation.evaluate(
            factory,
            data,
            min_gt_pixels=args.min_gt_pixels,
            progress=bar.advance,
            one_label_factory=(lambda: cls(labels=["apple"], **params))
            if args.detector == "learned" and "apple" in known
            else None,
        )
    result["detector"] = args.detector
    det = factory()
    result.update(det.provenance())
    print(
        f"detector {args.detector}"
        + (f", weights sha256 {result['detector_weights_sha256']}" if "detector_weights_sha256" in result else "")
        + f", {result['frames']} frames of {', '.join(str(s) for s in data.manifest['sources'])}"
    )
    print(evaluation.format_report(result))
    if args.json is not None:
        evaluation.write_json(args.json, result)
        print(f"JSON: {args.json}")
    return 0


def load_result(path: Path) -> dict:
    return json.loads(Path(path).read_text())
