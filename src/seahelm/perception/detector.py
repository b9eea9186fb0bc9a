"""Boat detectors (report III-A): boxes b = [xmin, ymin, xmax, ymax, confidence, label].

Every detector returns an array of shape (n, 6), float64, in pixel coordinates of the input image
(OpenCV convention: the centre of pixel (i, j) at (i, j)), after non-maximum suppression, sorted
by decreasing confidence. Label 0 is "boat", the only class.

- :class:`OnnxDetector`: the trained single-stage grid detector (``seahelm.models``, trained by
  :mod:`seahelm.training.detector_train`) run with onnxruntime on the CPU. No torch here.
- :class:`OracleDetector`: ground-truth boxes with pixel noise and misses, for tests.
- :func:`make_detector`: ``"model"`` (the committed model) or a path to an ``.onnx`` file: one with
  the same input/output format, or an Ultralytics detector exported to ONNX (YOLOv8/YOLO11, or
  the end-to-end YOLOv10/YOLO26: ``yolo export model=best.pt format=onnx``).
"""

from __future__ import annotations

import abc
import ast
import importlib.resources
import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from seahelm.errors import SeahelmError, UnknownNameError, did_you_mean
from seahelm.perception.camera_model import CameraParams, sea_row
from seahelm.perception.nms import merge_windows

__all__ = [
    "INPUT_H",
    "INPUT_W",
    "SEARCH_FORWARD_M",
    "Detector",
    "DetectorFileError",
    "OnnxDetector",
    "OracleDetector",
    "default_model_path",
    "letterbox",
    "make_detector",
    "search_rows",
    "searched_rows",
]

INPUT_W, INPUT_H = 480, 192  # network input: the top 256 rows of a 640x360 frame, scaled by 0.75
PAD_VALUE = 114
SEARCH_FORWARD_M = 6.0  # the rows of the sea nearer than this ahead of the camera are not searched
BOAT = 0
FloatArray = NDArray[np.float64]


class DetectorFileError(SeahelmError, FileNotFoundError):
    """A detector model file is missing or is not an ONNX model of the expected format."""


def letterbox(
    image_bgr: NDArray[np.uint8], width: int = INPUT_W, height: int = INPUT_H
) -> tuple[NDArray[np.uint8], float]:
    """Resize keeping the aspect ratio (INTER_AREA) into ``width x height``, pad right/bottom.

    Returns the padded image and the scale s: an input pixel u maps to (u + 0.5) s - 0.5.
    """
    h, w = image_bgr.shape[:2]
    s = min(width / w, height / h)
    nw, nh = min(width, round(w * s)), min(height, round(h * s))
    out = np.full((height, width, 3), PAD_VALUE, np.uint8)
    if (nw, nh) == (w, h):
        out[:h, :w] = image_bgr
    else:
        out[:nh, :nw] = cv2.resize(image_bgr, (nw, nh), interpolation=cv2.INTER_AREA)
    return out, s


def searched_rows(frame_w: int, frame_h: int, input_w: int, input_h: int, min_rows: int = 0) -> int:
    """How many top rows of a ``frame_w x frame_h`` frame a detector with a ``input_w x input_h``
    input searches: those that fit at the scale that fits the frame's width, or ``min_rows`` if
    more (then the letterbox scales them down to fit), at most the frame's height.

    The rows below are cut: in a forward-looking camera on a flat sea, the water just ahead of
    the bow (the bottom 104 rows of the default 640x360 frame, 1.5 m above the water: the sea
    nearer than 5.3 m ahead of the camera).
    """
    return min(frame_h, max(int(min_rows), (input_h * frame_w) // input_w))


def search_rows(
    camera: CameraParams, width_px: int, height_px: int, forward_m: float = SEARCH_FORWARD_M
) -> int:
    """The rows a detector for ``camera`` must search in a ``width_px x height_px`` image from
    it: those down to the flat sea ``forward_m`` ahead (:func:`.camera_model.sea_row`),
    with the camera's field of view, mount height and pitch and the image's own size (an image
    of another size than the configured one has its own focal length and principal point).

    The one place the graph (:func:`seahelm.graph.build_graph`) and ``seahelm detector eval``
    take the detector's search from: give :class:`OnnxDetector` the ``camera``.
    """
    sized = replace(camera, width_px=int(width_px), height_px=int(height_px))
    return max(0, math.ceil(sea_row(sized, forward_m) + 0.5))


class Detector(abc.ABC):
    """A boat detector: ``detect(image_bgr) -> (n, 6)`` [xmin, ymin, xmax, ymax, conf, label]."""

    name: str = "detector"

    @abc.abstractmethod
    def detect(self, image_bgr: NDArray[np.uint8]) -> FloatArray:
        """Detections in pixels of ``image_bgr`` after NMS, by decreasing confidence."""

    def detect_many(self, images_bgr: Sequence[NDArray[np.uint8]]) -> list[FloatArray]:
        """:meth:`detect` of each image (the frames several cameras took together)."""
        return [self.detect(image) for image in images_bgr]


def default_model_path(file: str = "boat_detector.onnx") -> Path:
    """A committed model inside the package: ``seahelm/models/boat_detector.onnx`` (trained on
    daylight frames), or ``file`` there (``boat_detector_varied.onnx``: docs/detector.md)."""
    ref = importlib.resources.files("seahelm.models").joinpath(file)
    return Path(str(ref))


def _boat_class(path: Path, n_classes: int | None, metadata: dict[str, str]) -> int:
    """The class index of boats in an Ultralytics model: its only class, or the one its
    ``names`` metadata calls "boat" (class 8 of the COCO-trained models). ``n_classes`` None:
    an end-to-end output, which does not say how many classes there are (the names do)."""
    if n_classes == 1:
        return 0
    try:
        names = ast.literal_eval(metadata.get("names", "{}"))
    except (ValueError, SyntaxError):
        names = {}
    if not isinstance(names, dict):
        names = {}
    if n_classes is None and len(names) == 1 and isinstance(next(iter(names)), int):
        return int(next(iter(names)))
    boats = [k for k, v in names.items() if isinstance(k, int) and str(v).lower() == "boat"]
    if len(boats) != 1 or boats[0] < 0 or (n_classes is not None and boats[0] >= n_classes):
        among = f"the model's {n_classes} classes" if n_classes else "the model's classes"
        raise DetectorFileError(
            f"{path}: expected one class named 'boat' among {among} "
            f"(metadata 'names'), got {metadata.get('names', 'no names')}"
        )
    return boats[0]


class OnnxDetector(Detector):
    """A detector exported to ONNX, run by onnxruntime on the CPU: the committed grid detector,
    or an Ultralytics export.

    The model maps ``images`` (1, 3, H, W) float32 RGB in [0, 1], H, W read from the model, to
    one of, in input pixels:

    - ``boxes`` (1, N, 5) [x1, y1, x2, y2, score] (this project's format);
    - Ultralytics' YOLOv8/YOLO11 (1, 4 + C, N) [cx, cy, w, h, one score per class], of which
      the boat class's score is used (the only class, or the one named "boat" in the model's
      ``names`` metadata);
    - Ultralytics' end-to-end YOLOv10/YOLO26 (1, N, 6) [x1, y1, x2, y2, score, class]: the
      boat class's rows (the only name, or the one named "boat"), without NMS (the model's
      one-to-one head has made each boat one row; NMS would drop boats it kept side by side).

    Pre-processing: the frame's top :meth:`rows_for` rows (at least ``min_rows``; with a
    ``camera``, those down to the sea :data:`SEARCH_FORWARD_M` ahead in that frame), cut into
    :meth:`windows` of as many rows as the input holds at the scale that fits the frame's width
    (one window for the default camera; a camera mounted higher or pitched down needs more),
    each letterboxed (scale, pad right/bottom with grey 114: nothing is padded at that scale but
    a row or two below), BGR -> RGB, /255. Post-processing: score threshold, back to image
    pixels, clip to the window; with several windows a box that the window above holds whole
    is left to it and a box cut by a window's inner edge gives way to the whole one of the
    next; NMS (but end to end in one window).
    """

    def __init__(
        self,
        path: str | Path | None = None,
        conf_threshold: float = 0.25,
        iou_threshold: float = 0.5,
        threads: int = 1,
        min_rows: int = 0,
        camera: CameraParams | None = None,
    ) -> None:
        import onnxruntime as ort

        self.path = Path(path) if path is not None else default_model_path()
        if not self.path.is_file():
            raise DetectorFileError(f"detector model file not found: {self.path}")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
        opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        opts.log_severity_level = 3
        self._session = ort.InferenceSession(
            str(self.path), sess_options=opts, providers=["CPUExecutionProvider"]
        )
        inp = self._session.get_inputs()[0]
        shape = inp.shape
        fixed = len(shape) == 4 and all(isinstance(d, int) for d in shape[1:])
        if not fixed or shape[1] != 3 or inp.type != "tensor(float)":
            raise DetectorFileError(
                f"{self.path}: expected a fixed float32 input (1, 3, H, W) (export it with a "
                f"fixed size, not dynamic or half), got {shape} {inp.type}"
            )
        self._input = inp.name
        self.input_h, self.input_w = int(shape[2]), int(shape[3])
        out = self._session.get_outputs()[0].shape
        self._boat_class: int | None = None  # None: this project's (1, N, 5) boxes
        self._end_to_end = False  # Ultralytics' NMS-free (1, N, 6) detections
        dims = [d if isinstance(d, int) else -1 for d in out]
        meta = self._session.get_modelmeta().custom_metadata_map
        if len(dims) == 3 and 5 <= dims[1] < dims[2]:  # Ultralytics: (1, 4 + C, N)
            self._boat_class = _boat_class(self.path, dims[1] - 4, meta)
        elif len(dims) == 3 and dims[2] == 6:  # Ultralytics end to end (YOLOv10, YOLO26)
            self._boat_class, self._end_to_end = _boat_class(self.path, None, meta), True
        elif len(dims) != 3 or dims[2] != 5:
            raise DetectorFileError(
                f"{self.path}: expected an output (1, N, 5) [x1, y1, x2, y2, score], "
                f"Ultralytics' (1, 4 + classes, N) or its end-to-end (1, N, 6), got {out}"
            )
        self.conf_threshold = float(conf_threshold)
        self.iou_threshold = float(iou_threshold)
        self.min_rows = int(min_rows)
        self.camera = camera
        self.name = f"onnx:{self.path.name}"

    def rows_for(self, width_px: int, height_px: int) -> int:
        """The top rows searched in a ``width_px x height_px`` frame: :func:`searched_rows` with
        ``min_rows``, or, with a ``camera``, the more of it and :func:`search_rows`."""
        need = self.min_rows
        if self.camera is not None:
            need = max(need, search_rows(self.camera, width_px, height_px))
        return searched_rows(width_px, height_px, self.input_w, self.input_h, need)

    def windows(self, width_px: int, height_px: int) -> tuple[tuple[int, int], ...]:
        """The row ranges [r0, r1) of a ``width_px x height_px`` frame the model looks at.

        One, the top :meth:`rows_for` rows, when they fit the input at the scale that fits the
        frame's width (the default camera). More rows than that are tiled: windows of as many
        rows as the input holds at that scale, from the top to the bottom of the searched rows,
        each overlapping the next by at least half its height, so that boats keep the size in
        input pixels that the model was trained on and no window is padded.
        """
        rows = self.rows_for(width_px, height_px)
        fit = max(1, (self.input_h * width_px) // self.input_w)
        if rows <= fit:
            return ((0, rows),)
        n = 1 + math.ceil((rows - fit) / (fit - fit // 2))
        starts = np.rint(np.linspace(0.0, rows - fit, n)).astype(int)
        return tuple((int(a), int(a) + fit) for a in starts)

    def _infer(self, crop: NDArray[np.uint8]) -> tuple[NDArray[np.float32], float]:
        """The model's (N, 5) output for one window (input pixels) and its letterbox scale."""
        img, s = letterbox(crop, self.input_w, self.input_h)
        x = cv2.dnn.blobFromImage(img, 1.0 / 255.0, swapRB=True)  # (1, 3, H, W) float32
        out = self._session.run(None, {self._input: x})[0][0]
        if self._end_to_end:  # (N, 6) [x1, y1, x2, y2, score, class]
            out = out[np.rint(out[:, 5]) == self._boat_class, :5]
        elif self._boat_class is not None:  # Ultralytics: (4 + C, N) centre, size, class scores
            c, half = out[:2], out[2:4] / 2
            out = np.column_stack([(c - half).T, (c + half).T, out[4 + self._boat_class]])
        return out, s

    def detect(
        self, image_bgr: NDArray[np.uint8], conf_threshold: float | None = None
    ) -> FloatArray:
        """Detections (n, 6); ``conf_threshold`` overrides the detector's threshold."""
        h, w = image_bgr.shape[:2]
        thr = self.conf_threshold if conf_threshold is None else conf_threshold
        windows = self.windows(w, h)
        found: list[FloatArray] = []
        cut: list[NDArray[np.bool_]] = []
        for k, (r0, r1) in enumerate(windows):
            out, s = self._infer(image_bgr[r0:r1])
            sel = out[out[:, 4] >= thr].astype(np.float64)
            sel = sel[np.isfinite(sel).all(axis=1)]  # a model's NaN or inf rows are no boats
            boxes = (sel[:, :4] + 0.5) / s - 0.5
            boxes[:, [1, 3]] += r0
            boxes[:, [0, 2]] = boxes[:, [0, 2]].clip(0.0, w - 1)
            boxes[:, [1, 3]] = boxes[:, [1, 3]].clip(float(r0), r1 - 1.0)
            edge = 1.0 / s  # an input pixel
            if k > 0:  # a box the window above holds whole is that window's: it is framed as
                p0, p1 = windows[k - 1]  # in training (the horizon where the frame puts it)
                above = (boxes[:, 3] < p1 - 1 - edge) & ((boxes[:, 1] > p0 + edge) | (p0 == 0))
                boxes, sel = boxes[~above], sel[~above]
            found.append(np.column_stack([boxes, sel[:, 4]]))
            # touching a window's edge that another window looks beyond: the boat goes on there
            top = boxes[:, 1] <= r0 + edge if r0 > 0 else np.zeros(len(boxes), bool)
            bottom = boxes[:, 3] >= r1 - 1 - edge
            cut.append(top | (bottom & (k < len(windows) - 1)))
        det = np.concatenate([np.zeros((0, 5)), *found])
        if not len(det):
            return np.zeros((0, 6))
        if self._end_to_end and len(windows) == 1:  # the one-to-one head has no duplicates
            keep = np.argsort(-det[:, 4], kind="stable")
        else:
            keep = merge_windows(det[:, :4], det[:, 4], np.concatenate(cut), self.iou_threshold)
        return np.column_stack([det[keep], np.full(len(keep), float(BOAT))])


class OracleDetector(Detector):
    """Ground truth with Gaussian pixel noise (sigma ``noise_px`` per box edge) and misses.

    It needs the truth: use :meth:`detect_truth`; :meth:`detect` (image only) raises.
    """

    name = "oracle"

    def __init__(
        self, noise_px: float = 1.0, miss_rate: float = 0.0, rng: np.random.Generator | None = None
    ) -> None:
        if noise_px < 0 or not 0.0 <= miss_rate <= 1.0:
            raise ValueError("noise_px must be >= 0 and miss_rate in [0, 1]")
        self.noise_px = float(noise_px)
        self.miss_rate = float(miss_rate)
        self.rng = rng if rng is not None else np.random.default_rng(0)

    def detect(self, image_bgr: NDArray[np.uint8]) -> FloatArray:
        raise TypeError("OracleDetector needs the ground truth: call detect_truth(boxes)")

    def detect_truth(
        self, boxes: FloatArray, image_shape: tuple[int, ...] | None = None
    ) -> FloatArray:
        """Noisy detections (n, 6) of the true boxes (m, 4), confidence 1, label 0."""
        b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
        kept = b[self.rng.random(len(b)) >= self.miss_rate]
        noisy = kept + self.rng.normal(0.0, self.noise_px, kept.shape)
        x0, x1 = np.minimum(noisy[:, 0], noisy[:, 2]), np.maximum(noisy[:, 0], noisy[:, 2])
        y0, y1 = np.minimum(noisy[:, 1], noisy[:, 3]), np.maximum(noisy[:, 1], noisy[:, 3])
        out = np.column_stack([x0, y0, x1, y1])
        if image_shape is not None:
            out[:, [0, 2]] = out[:, [0, 2]].clip(0, image_shape[1] - 1)
            out[:, [1, 3]] = out[:, [1, 3]].clip(0, image_shape[0] - 1)
        return np.column_stack([out, np.ones(len(out)), np.full(len(out), float(BOAT))])


#: detectors by name (the scenario's ``perception.detector``); any other is an .onnx file's path
DETECTORS: dict[str, Callable[..., Detector]] = {
    "model": lambda camera, **kw: OnnxDetector(default_model_path(), camera=camera, **kw),
    "model-varied": lambda camera, **kw: OnnxDetector(
        default_model_path("boat_detector_varied.onnx"), camera=camera, **kw
    ),
    "oracle-boxes": lambda camera: OracleDetector(noise_px=0.0),
}


def make_detector(
    name_or_path: str | Path, camera: CameraParams | None = None, **kwargs: float
) -> Detector:
    """``"model"``: the committed ONNX model; ``"model-varied"``: the one trained under varied
    light, sea and boat sizes (it sees at dusk; it ranges less tightly: docs/detector.md);
    ``"oracle-boxes"``: the exact boxes of the camera's ground truth; a path to an ``.onnx``
    file: that model (this project's format or an Ultralytics export, see :class:`OnnxDetector`).

    Raises :class:`~seahelm.errors.UnknownNameError` for an unknown name and
    :class:`DetectorFileError` (a ``FileNotFoundError``) for a missing or non-ONNX file.

    ``camera``: the camera whose frames it will see; it then searches the rows down to the sea
    :data:`SEARCH_FORWARD_M` ahead of it in each frame (:func:`search_rows`), as the graph
    configures it. Keyword arguments go to :class:`OnnxDetector` (conf_threshold,
    iou_threshold, threads, min_rows).
    """
    name = str(name_or_path)
    if name in DETECTORS:
        return DETECTORS[name](camera, **kwargs)
    if name.endswith(".onnx") or Path(name).suffix:
        path = Path(name)
        if not path.is_file():
            raise DetectorFileError(f"detector model file not found: {path}")
        if path.suffix == ".pt":
            raise DetectorFileError(
                f"{path}: PyTorch weights; export them to ONNX first "
                f"(Ultralytics: yolo export model={path} format=onnx)"
            )
        if path.suffix != ".onnx":
            raise DetectorFileError(f"not an ONNX model (expected a .onnx file): {path}")
        return OnnxDetector(path, camera=camera, **kwargs)  # type: ignore[arg-type]
    raise UnknownNameError(
        f"unknown detector {name!r}: use one of {', '.join(DETECTORS)} or a path to an .onnx "
        f"file{did_you_mean(name, DETECTORS)}"
    )
