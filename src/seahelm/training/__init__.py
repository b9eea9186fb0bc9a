"""The boat detector's offline tooling: seeded labelled frames rendered by the simulator's camera
(:mod:`~seahelm.training.detector_data`), training and ONNX export
(:mod:`~seahelm.training.detector_train`, the ``train`` extra), held-out evaluation
(:mod:`~seahelm.training.detector_eval`). It sits above the simulator and the perception it
serves; the detector itself (:mod:`seahelm.perception.detector`) needs none of it.
"""
