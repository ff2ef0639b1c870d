"""The learned detector: our compact U-Net, trained only on our simulator's renders.

It reads the RGB image and the depth image of a frame (never the segmentation buffer), runs
:class:`~capermoma_bt.perception.segnet.SegNet` on one CPU thread, and turns each connected
component of a wanted class in the arg-max map into a :class:`Detection` whose mask is the
component. Score: ``mean class probability * (1 - exp(-pixels / score_scale_px))``: like the
oracle's, a small far blob scores low, so the tracker waits for a clearer view.

torch is imported when the detector is made, not when this module is: tree tooling that only
lists plugins never pays for it. The weights (``capermoma_bt/data/segnet.pt``, see
``docs/perception-model.md``) hold their class names and the hash of the catalogue they were
trained on; asking for a label outside them is a :class:`UserError` that names the known ones.
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from capermoma_bt.errors import UserError
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.perception.detection import Detection, Detector, box_from_mask
from capermoma_bt.robot.interface import CameraFrame

# the network's module stands on torch: imported when the detector is made (tree tooling never makes one)
segnet = lazy_module("capermoma_bt.perception.segnet")


class LearnedDetector(Detector):
    """Semantic segmentation by the shipped network, connected components to instances.

    Parameters (keyword, see :attr:`defaults`):
        weights: path of a weights file (``None``: the shipped ``capermoma_bt/data/segnet.pt``).
        min_pixels: components with fewer pixels are dropped.
        score_scale_px: pixel count at which the size term of the score reaches ``1 - 1/e``.
        threads: torch threads for inference (1: the latency target's one core).
    """

    name: ClassVar[str] = "learned"
    defaults: ClassVar[Mapping[str, Any]] = {
        "weights": None,
        "min_pixels": 8,
        "score_scale_px": 60.0,
        "threads": 1,
    }

    def __init__(self, labels=None, rng=None, **params: Any) -> None:
        super().__init__(labels, rng, **params)
        try:
            import torch  # noqa: F401, PLC0415 - torch is imported when the detector is made; here only to give a clear message when it is missing
        except ImportError:  # pragma: no cover - torch is a dependency
            raise UserError("the learned detector needs torch: pip install torch==2.13.0") from None
        path = self.params["weights"]
        try:
            self.model = segnet.load_weights(Path(path) if path else None, fuse=True)
        except FileNotFoundError:
            raise UserError(
                f"learned detector: no weights file {path or segnet.DEFAULT_WEIGHTS}; train one with "
                f"'capermoma perception train' or give the 'weights' parameter"
            ) from None
        except (ValueError, RuntimeError, KeyError, TypeError, EOFError, OSError, pickle.UnpicklingError) as err:
            first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
            raise UserError(
                f"learned detector: cannot load weights {path or segnet.DEFAULT_WEIGHTS}: {first}"
            ) from None
        self.classes: tuple[str, ...] = self.model.classes
        known = self.classes[1:]
        if self.labels is not None:
            unknown = [lab for lab in self.labels if lab not in known]
            if unknown:
                raise UserError(
                    f"learned detector: not trained on {', '.join(unknown)}; it knows "
                    f"{', '.join(known)} (retrain with 'capermoma perception dataset' and "
                    f"'capermoma perception train' after adding the kind to the catalogue)"
                )
        self._wanted = [self.classes.index(lab) for lab in (self.labels if self.labels is not None else known)]
        self._segnet = segnet

    @property
    def weights_sha256(self) -> str:
        return self.model.sha256

    def provenance(self) -> dict[str, str]:
        return {"detector_weights_sha256": self.model.sha256}

    def logits(self, frame: CameraFrame) -> np.ndarray:
        """``(C, H/s, W/s)`` class logits of a frame (RGB and depth only), ``s`` the weights' output stride."""
        import torch  # noqa: PLC0415 - torch is imported on first use; tree tooling never loads it

        threads = torch.get_num_threads()
        torch.set_num_threads(int(self.params["threads"]))
        try:
            with torch.inference_mode():
                return self.model.net(self._segnet.frame_tensor(frame.rgb, frame.depth))[0].numpy()
        finally:
            torch.set_num_threads(threads)

    def probabilities(self, frame: CameraFrame) -> np.ndarray:
        """``(C, H, W)`` class probabilities of a frame (RGB and depth only)."""
        import torch  # noqa: PLC0415 - torch is imported on first use; tree tooling never loads it

        logits = torch.from_numpy(self.logits(frame))[None]
        return self._segnet.full_res_probs(logits, frame.rgb.shape[:2])[0].numpy()

    def detect(self, frame: CameraFrame) -> list[Detection]:
        logits = self.logits(frame)
        scale = float(self.params["score_scale_px"])
        out: list[Detection] = []
        for cls, prob, mask, count in self._segnet.instances_from_logits(
            logits, frame.rgb.shape[:2], self._wanted, min_pixels=int(self.params["min_pixels"])
        ):
            box = box_from_mask(mask)
            if box is None:  # an empty instance (min_pixels 0): nothing to box
                continue
            score = prob * (1.0 - math.exp(-count / scale)) if scale > 0 else prob
            out.append(Detection(self.classes[cls], float(score), box, mask))
        out.sort(key=lambda d: -d.score)
        return out
