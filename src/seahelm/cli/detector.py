"""``seahelm detector train|eval``: the boat detector."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from seahelm.cli.console import console
from seahelm.errors import SeahelmError

__all__ = ["detector_eval", "detector_train"]


def detector_train(
    seed: Annotated[int, typer.Option(help="seed of the weights, batch order, augmentation")] = 0,
    images: Annotated[int, typer.Option(help="training frames (seeds 0..images-1)")] = 3000,
    epochs: int = 40,
    threads: Annotated[int, typer.Option(help="torch threads (results depend on it)")] = 1,
    out: Annotated[
        Path | None,
        typer.Option(help="ONNX file (default: the packaged model-varied, or model: --no-varied)"),
    ] = None,
    varied: Annotated[
        bool,
        typer.Option(help="train under the varied conditions (--no-varied: daylight, as model)"),
    ] = True,
) -> None:
    """Train the detector on rendered frames and export it to ONNX (needs the train extra)."""
    try:
        from seahelm.training.detector_train import train
    except ModuleNotFoundError as exc:
        raise SeahelmError(
            f"detector train: expected torch to be installed (pip install -e '.[train]'), "
            f"got no module {exc.name!r}"
        ) from None
    from seahelm.perception.detector import default_model_path

    figures = train(
        out or default_model_path("boat_detector_varied.onnx" if varied else "boat_detector.onnx"),
        seed=seed,
        train_images=images,
        epochs=epochs,
        threads=threads,
        log=lambda line: console.print(line),
        varied=varied,
    )
    print(json.dumps(figures, indent=2))


def detector_eval(
    model: Annotated[
        str, typer.Option(help="'model', 'model-varied' (the packaged ones) or an .onnx path")
    ] = "model",
    images: Annotated[
        int | None,
        typer.Option(help="frames (default 500; with --split test, per condition, 200)"),
    ] = None,
    split: Annotated[
        str,
        typer.Option(help="validation (the frames models were chosen on) or test (per condition)"),
    ] = "validation",
    resamples: Annotated[
        int, typer.Option(min=10, help="with --split test: bootstrap draws per condition")
    ] = 100,
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    camera_height: Annotated[
        float, typer.Option(min=0.1, help="camera mount height above the water [m]")
    ] = 1.5,
    camera_pitch: Annotated[float, typer.Option(help="camera pitch, down positive [deg]")] = 0.0,
    width: Annotated[int, typer.Option(min=64, help="image width [px]")] = 640,
    height: Annotated[int, typer.Option(min=48, help="image height [px]")] = 360,
) -> None:
    """COCO mAP (pycocotools), precision, recall and latency on the validation frames, from a
    camera at that height and pitch, the detector searching the rows the graph gives it; with
    --split test, per condition of the test split (light, sea, boats, camera) with 95 %
    bootstrap intervals (docs/detector.md)."""
    from seahelm.errors import lookup
    from seahelm.perception.camera_model import CameraParams
    from seahelm.perception.detector import make_detector
    from seahelm.training.detector_eval import evaluate, evaluate_conditions

    lookup({"validation": 0, "test": 1}, split, "--split")
    if images is not None and images < 1:
        raise SeahelmError(f"--images: expected at least 1, got {images}")
    if split == "test":
        make_detector(model)  # a bad model is one line before any frame is drawn
        figures = evaluate_conditions(
            lambda camera: make_detector(model, camera=camera),
            n_images=images if images is not None else 200,
            resamples=resamples,
        )
        print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))
        return

    base = CameraParams()
    camera = CameraParams(
        width,
        height,
        base.hfov_deg,
        base.rate_hz,
        (base.x_body_m[0], base.x_body_m[1], camera_height),
        camera_pitch,
    )
    figures = evaluate(
        make_detector(model, camera=camera),
        n_images=images if images is not None else 500,
        camera=camera,
    )
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))
