"""Boat detectors (report III-A): boxes b = [xmin, ymin, xmax, ymax, confidence, label].

Every detector returns an array of shape (n, 6), float64, in pixel coordinates of the input image
(OpenCV convention: the centre of pixel (i, j) at (i, j)), after non-maximum suppression, sorted
by decreasing confidence. Label 0 is "boat", the only class.

- :class:`OnnxDetector`: the trained single-stage grid detector (``seahelm.models``, trained by
  :mod:`seahelm.perception.detector_train`) run with onnxruntime on the CPU. No torch here.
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
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from seahelm.errors import SeahelmError, UnknownNameError
from seahelm.sim.camera import CameraParams, sea_row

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
    "nms",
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
    it: those down to the flat sea ``forward_m`` ahead (:func:`seahelm.sim.camera.sea_row`),
    with the camera's field of view, mount height and pitch and the image's own size (an image
    of another size than the configured one has its own focal length and principal point).

    The one place the graph (:func:`seahelm.graph.build_graph`) and ``seahelm detector eval``
    take the detector's search from: give :class:`OnnxDetector` the ``camera``.
    """
    sized = replace(camera, width_px=int(width_px), height_px=int(height_px))
    return max(0, math.ceil(sea_row(sized, forward_m) + 0.5))


def nms(boxes: FloatArray, scores: FloatArray, iou_threshold: float) -> NDArray[np.int64]:
    """Greedy non-maximum suppression (vectorised numpy): indices kept, by decreasing score."""
    order = np.argsort(-scores, kind="stable")
    boxes = np.asarray(boxes, dtype=np.float64)
    area = np.maximum(boxes[:, 2] - boxes[:, 0], 0) * np.maximum(boxes[:, 3] - boxes[:, 1], 0)
    keep: list[int] = []
    while order.size:
        i = int(order[0])
        keep.append(i)
        rest = order[1:]
        iw = np.minimum(boxes[i, 2], boxes[rest, 2]) - np.maximum(boxes[i, 0], boxes[rest, 0])
        ih = np.minimum(boxes[i, 3], boxes[rest, 3]) - np.maximum(boxes[i, 1], boxes[rest, 1])
        inter = np.maximum(iw, 0) * np.maximum(ih, 0)
        iou = inter / np.maximum(area[i] + area[rest] - inter, 1e-9)
        order = rest[iou <= iou_threshold]
    return np.asarray(keep, dtype=np.int64)


class Detector(abc.ABC):
    """A boat detector: ``detect(image_bgr) -> (n, 6)`` [xmin, ymin, xmax, ymax, conf, label]."""

    name: str = "detector"

    @abc.abstractmethod
    def detect(self, image_bgr: NDArray[np.uint8]) -> FloatArray:
        """Detections in pixels of ``image_bgr`` after NMS, by decreasing confidence."""


def default_model_path() -> Path:
    """The committed model ``seahelm/models/boat_detector.onnx`` inside the package."""
    ref = importlib.resources.files("seahelm.models").joinpath("boat_detector.onnx")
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

    Pre-processing: the frame's top :func:`searched_rows` rows (at least ``min_rows``),
    letterboxed (scale, pad right/bottom with grey 114), BGR -> RGB, /255. Post-processing:
    score threshold, back to image pixels, clip to the searched rows, NMS (but end to end).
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

    def raw(self, image_bgr: NDArray[np.uint8]) -> tuple[NDArray[np.float32], float, int]:
        """The model's (N, 5) output for ``image_bgr``, the letterbox scale, the rows searched."""
        h, w = image_bgr.shape[:2]
        rows = self.rows_for(w, h)
        img, s = letterbox(image_bgr[:rows], self.input_w, self.input_h)
        x = cv2.dnn.blobFromImage(img, 1.0 / 255.0, swapRB=True)  # (1, 3, H, W) float32
        out = self._session.run(None, {self._input: x})[0][0]
        if self._end_to_end:  # (N, 6) [x1, y1, x2, y2, score, class]
            out = out[np.rint(out[:, 5]) == self._boat_class, :5]
        elif self._boat_class is not None:  # Ultralytics: (4 + C, N) centre, size, class scores
            c, half = out[:2], out[2:4] / 2
            out = np.column_stack([(c - half).T, (c + half).T, out[4 + self._boat_class]])
        return out, s, rows

    def detect(
        self, image_bgr: NDArray[np.uint8], conf_threshold: float | None = None
    ) -> FloatArray:
        """Detections (n, 6); ``conf_threshold`` overrides the detector's threshold."""
        out, s, rows = self.raw(image_bgr)
        thr = self.conf_threshold if conf_threshold is None else conf_threshold
        sel = out[out[:, 4] >= thr].astype(np.float64)
        sel = sel[np.isfinite(sel).all(axis=1)]  # a model's NaN or inf rows are no boats
        if not len(sel):
            return np.zeros((0, 6))
        boxes = (sel[:, :4] + 0.5) / s - 0.5
        boxes[:, [0, 2]] = boxes[:, [0, 2]].clip(0.0, image_bgr.shape[1] - 1)
        boxes[:, [1, 3]] = boxes[:, [1, 3]].clip(0.0, rows - 1)
        if self._end_to_end:  # the model's one-to-one head has no duplicates to suppress
            keep = np.argsort(-sel[:, 4], kind="stable")
        else:
            keep = nms(boxes, sel[:, 4], self.iou_threshold)
        return np.column_stack([boxes[keep], sel[keep, 4], np.full(len(keep), float(BOAT))])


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


DETECTORS = ("model",)


def make_detector(
    name_or_path: str | Path, camera: CameraParams | None = None, **kwargs: float
) -> Detector:
    """``"model"``: the committed ONNX model; a path to an ``.onnx`` file: that model (this
    project's format or an Ultralytics export, see :class:`OnnxDetector`).

    Raises :class:`~seahelm.errors.UnknownNameError` for an unknown name and
    :class:`DetectorFileError` (a ``FileNotFoundError``) for a missing or non-ONNX file.

    ``camera``: the camera whose frames it will see; it then searches the rows down to the sea
    :data:`SEARCH_FORWARD_M` ahead of it in each frame (:func:`search_rows`), as the graph
    configures it. Keyword arguments go to :class:`OnnxDetector` (conf_threshold,
    iou_threshold, threads, min_rows).
    """
    name = str(name_or_path)
    if name == "model":
        return OnnxDetector(default_model_path(), camera=camera, **kwargs)  # type: ignore[arg-type]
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
        f"unknown detector {name!r}: use one of {', '.join(DETECTORS)} or a path to an .onnx file"
    )
