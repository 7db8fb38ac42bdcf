"""Causeway's object detector: a small anchor-free CNN trained on the simulator's exact boxes,
exported to ONNX in the Ultralytics YOLO (v8) detect layout for the Rust perception front end.

    python -m causeway_train.detector train    --train DIR --val DIR --out RUN [flags]
    python -m causeway_train.detector export   --run RUN --out models/causeway-detector-v1.onnx
    python -m causeway_train.detector evaluate --model X.onnx --data DIR [--json OUT]
    python -m causeway_train.detector card     ... (writes the model card)
    python -m causeway_train.detector commands --card CARD --work DIR (prints the recipe)

The contract (what the Rust side relies on):
- input `images` float32 [1, 3, 192, 320], RGB in [0, 1], the 320x180 frame letterboxed
  (Ultralytics `LetterBox(auto=False)`: scale min(320/w, 192/h), centred, pad 114/255);
- output `output0` float32 [1, 4 + 3, N], N = sum over strides 8/16/32 of (192/s)(320/s) = 1260:
  rows 0-3 = box centre x, centre y, width, height in input pixels, rows 4-6 = sigmoid class
  scores for CLASS_NAMES, before any NMS (the consumer thresholds and runs per-class NMS).
"""

CLASS_NAMES = ("vehicle", "pedestrian", "cyclist")
INPUT_HEIGHT, INPUT_WIDTH = 192, 320
STRIDES = (8, 16, 32)
PAD_VALUE = 114  # letterbox fill, 0-255 (Ultralytics)
MIN_HEIGHT_PX = 12.0  # evaluation: ground truth shorter than this (in frame pixels) is "ignore"
