"""Writes the tiny ONNX models of tests/perception/test_detector.py that stand for Ultralytics
YOLOv8/YOLO11 exports: input ``images`` (1, 3, 320, 320), output ``output0`` (1, 4 + C, 16),
fixed candidates [cx, cy, w, h, class scores] in input pixels (three, then empty ones), and the
``names`` metadata that Ultralytics writes; one with a grey input, which is refused; and one for
the end-to-end YOLOv10/YOLO26 exports: output (1, 300, 6) [x1, y1, x2, y2, score, class]. Needs
the ``onnx`` package (the train extra):

    python tests/data/make_ultralytics_fixtures.py
"""

from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

HERE = Path(__file__).parent
# candidates (columns): a boat, a weaker copy of it (NMS removes it), a faint one (threshold)
BOXES = np.array([[120.0, 121.0, 200.0], [60.0, 61.0, 40.0], [40.0, 40.0, 10.0], [20.0, 20.0, 8.0]])


def write(name: str, out: np.ndarray, names: str | None, channels: int = 3) -> None:
    zero = np.zeros(1, np.float32)
    nodes = [
        helper.make_node("ReduceMean", ["images"], ["mean"], axes=[1, 2, 3], keepdims=0),
        helper.make_node("Mul", ["mean", "zero"], ["nothing"]),
        helper.make_node("Add", ["candidates", "nothing"], ["output0"]),
    ]
    graph = helper.make_graph(
        nodes,
        name,
        [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, channels, 320, 320])],
        [helper.make_tensor_value_info("output0", TensorProto.FLOAT, list(out.shape))],
        [numpy_helper.from_array(out, "candidates"), numpy_helper.from_array(zero, "zero")],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    if names is not None:
        helper.set_model_props(model, {"names": names, "imgsz": "[320, 320]"})
    onnx.checker.check_model(model)
    onnx.save(model, HERE / f"{name}.onnx")


def candidates(scores: list[list[float]]) -> np.ndarray:
    out = np.zeros((1, 4 + len(scores), 16), np.float32)  # (1, 4 + C, N), N > 4 + C
    out[0, :, :3] = np.vstack([BOXES, np.array(scores)])
    return out


# end to end: a boat, a boat overlapping it at IoU 0.6 (kept: no NMS), a person, a faint boat
END_TO_END = np.zeros((1, 300, 6), np.float32)
END_TO_END[0, :4] = [
    [100.0, 50.0, 140.0, 70.0, 0.9, 8.0],
    [110.0, 50.0, 150.0, 70.0, 0.6, 8.0],
    [10.0, 10.0, 30.0, 60.0, 0.95, 0.0],
    [200.0, 100.0, 210.0, 110.0, 0.1, 8.0],
]

write("ultralytics_one_class", candidates([[0.9, 0.8, 0.1]]), "{0: 'boat'}")
coco_like = candidates([[0.9, 0.8, 0.1], [0.05, 0.0, 0.7]])
write("ultralytics_coco_like", coco_like, "{0: 'person', 1: 'boat'}")
write("ultralytics_no_boat", coco_like, "{0: 'person', 1: 'car'}")
write("ultralytics_grey_input", candidates([[0.9, 0.8, 0.1]]), "{0: 'boat'}", channels=1)
write("ultralytics_end_to_end", END_TO_END, "{0: 'person', 1: 'bicycle', 8: 'boat'}")
