"""The object detector (causeway_train.detector): exported graph layout and metadata, the
assigner, the AP evaluation, and the shipped file against its card."""

import ast
import json
from pathlib import Path

import numpy as np
import onnxruntime as ort
import pytest
import torch

from causeway_train.detector import CLASS_NAMES, INPUT_HEIGHT, INPUT_WIDTH, STRIDES
from causeway_train.detector.card import commands
from causeway_train.detector.data import Letterbox
from causeway_train.detector.export import export_onnx, read_metadata, sha256
from causeway_train.detector.loss import assign, detection_loss
from causeway_train.detector.metrics import evaluate_detections, postprocess, summarise
from causeway_train.detector.model import Detector, DetectorConfig

MODELS = Path(__file__).resolve().parents[1]
SHIPPED_ONNX = MODELS / "causeway-detector-v1.onnx"
SHIPPED_CARD = MODELS / "causeway-detector-v1.card.json"
N_ANCHORS = sum((INPUT_HEIGHT // s) * (INPUT_WIDTH // s) for s in STRIDES)
NAMES = "{0: 'vehicle', 1: 'pedestrian', 2: 'cyclist'}"


def tiny_model() -> Detector:
    torch.manual_seed(0)
    model = Detector(DetectorConfig(stem=8, widths=(8, 16, 16, 16), depths=(1, 1, 1, 1), neck=16, head=16))
    # non-trivial BatchNorm statistics, so the exported graph is tested with them
    model.train()
    with torch.no_grad():
        model.raw(torch.rand(2, 3, INPUT_HEIGHT, INPUT_WIDTH))
    return model.eval()


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    model = tiny_model()
    path = export_onnx(model, tmp_path_factory.mktemp("detector") / "tiny.onnx")
    return model, path


def test_exported_graph_has_the_ultralytics_layout(exported):
    model, path = exported
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    (inp,), (out,) = sess.get_inputs(), sess.get_outputs()
    assert inp.name == "images" and inp.shape == [1, 3, INPUT_HEIGHT, INPUT_WIDTH]
    assert out.name == "output0"
    x = torch.rand(1, 3, INPUT_HEIGHT, INPUT_WIDTH, generator=torch.Generator().manual_seed(1))
    y = sess.run(["output0"], {"images": x.numpy()})[0]
    assert y.shape == (1, 4 + len(CLASS_NAMES), N_ANCHORS)
    scores = y[0, 4:]
    assert scores.min() >= 0 and scores.max() <= 1
    assert (y[0, 2:4] > 0).all()  # widths and heights
    with torch.no_grad():
        ref = model(x).numpy()
        logits, ltrb = model.raw(x)
        xyxy = model.decode(ltrb)[0].numpy()
    np.testing.assert_allclose(y, ref, atol=1e-3, rtol=1e-4)
    # the in-graph decode is the centre/size form of the training decode
    cx, cy, w, h = y[0, :4]
    np.testing.assert_allclose(np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], 1), xyxy,
                               atol=1e-3, rtol=1e-4)
    np.testing.assert_allclose(scores.T, torch.sigmoid(logits[0]).numpy(), atol=1e-5)


def test_exported_graph_carries_ultralytics_metadata(exported):
    _, path = exported
    meta = read_metadata(path)
    for key in ("names", "imgsz", "stride", "task", "batch", "description", "author"):
        assert key in meta, key
    assert meta["names"] == NAMES
    assert ast.literal_eval(meta["names"]) == dict(enumerate(CLASS_NAMES))
    assert ast.literal_eval(meta["imgsz"]) == [INPUT_HEIGHT, INPUT_WIDTH]
    assert meta["stride"] == str(max(STRIDES)) and meta["task"] == "detect"


def test_export_is_deterministic(exported, tmp_path):
    model, path = exported
    again = export_onnx(model, tmp_path / "again.onnx")
    assert sha256(again) == sha256(path)


def test_letterbox_of_a_320x180_frame_pads_6_rows_top_and_bottom():
    lb = Letterbox.for_size(320, 180)
    assert (lb.scale, lb.left, lb.top, lb.new_w, lb.new_h) == (1.0, 0, 6, 320, 180)
    img = lb.image(np.zeros((180, 320, 3), np.uint8))
    assert img.shape == (3, 192, 320)
    assert (img[:, :6] == 114).all() and (img[:, 186:] == 114).all() and (img[:, 6:186] == 0).all()
    box = np.array([[10, 20, 30, 40]], np.float32)
    np.testing.assert_allclose(lb.to_frame(lb.to_input(box)), box)
    lb2 = Letterbox.for_size(640, 360)  # scale 0.5, same pad
    assert (lb2.scale, lb2.top, lb2.new_h) == (0.5, 6, 180)


def test_assigner_gives_every_box_positives_even_a_thin_one():
    model = tiny_model()
    n = model.points.shape[0]
    scores = torch.full((n, 3), 0.1)
    # every anchor predicts a 16 px box around itself
    p = model.points
    boxes = torch.cat([p - 8, p + 8], 1)
    gt = torch.tensor([[40.0, 40.0, 120.0, 100.0], [201.0, 50.0, 205.0, 63.0]])  # a car, a 4x13 px pedestrian
    labels = torch.tensor([0, 1])
    cls_t, box_t, pos = assign(scores, boxes, model.points, model.strides, gt, labels, topk=5)
    assert pos.sum() >= 2
    for k in range(2):
        mine = pos & (box_t == gt[k]).all(1)
        assert mine.sum() >= 1
        assert (cls_t[mine, labels[k]] > 0).all()
        assert (cls_t[mine].argmax(1) == labels[k]).all()
    assert (cls_t[~pos] == 0).all()
    loss, parts = detection_loss(torch.zeros(1, n, 3, requires_grad=True), boxes[None], model.points,
                                 model.strides, [gt], [labels])
    loss.backward()
    assert torch.isfinite(loss) and parts["pos"] >= 2


def test_postprocess_decodes_thresholds_and_suppresses():
    out = np.zeros((7, 4), np.float32)
    out[:4, 0] = [50, 50, 20, 10]  # vehicle 0.9
    out[:4, 1] = [51, 50, 20, 10]  # duplicate 0.8 -> suppressed
    out[:4, 2] = [51, 50, 20, 10]  # same box as pedestrian 0.7 -> kept (per-class NMS)
    out[:4, 3] = [200, 100, 8, 16]  # below threshold
    out[4, 0], out[4, 1], out[5, 2], out[6, 3] = 0.9, 0.8, 0.7, 0.1
    boxes, scores, labels = postprocess(out, conf=0.25, iou=0.5)
    assert labels.tolist() == [0, 1]
    np.testing.assert_allclose(boxes[0], [40, 45, 60, 55])
    np.testing.assert_allclose(scores, [0.9, 0.7])


def test_average_precision_counts_and_ignores():
    gt_boxes = np.array([[0, 0, 50, 40], [100, 100, 105, 110], [200, 20, 210, 50]], np.float32)
    gt_labels = np.array([0, 1, 1])  # the 10 px tall pedestrian is ignored
    dets = (np.array([[1, 0, 50, 40], [100, 100, 105, 110], [200, 20, 210, 50], [300, 10, 310, 40]], np.float32),
            np.array([0.9, 0.95, 0.8, 0.3], np.float32), np.array([0, 1, 1, 1]))
    per = evaluate_detections([dets], [(gt_boxes, gt_labels)], 3, min_height=12)
    s = summarise(per, CLASS_NAMES)
    assert s["vehicle"]["ap50"] == pytest.approx(1.0)
    assert s["vehicle"]["ground_truth"] == 1 and s["pedestrian"]["ground_truth"] == 1
    # the detection on the ignored box is not a false positive; the one at 0.3 is, after the TP
    assert s["pedestrian"]["ap50"] == pytest.approx(1.0)
    assert np.isnan(s["cyclist"]["ap50"])
    missed = evaluate_detections([(dets[0][:1], dets[1][:1], dets[2][:1])], [(gt_boxes, gt_labels)], 3, 12)
    assert summarise(missed, CLASS_NAMES)["pedestrian"]["ap50"] == 0.0


def test_shipped_detector_matches_its_card():
    card = json.loads(SHIPPED_CARD.read_text())
    assert card["file"] == SHIPPED_ONNX.name
    assert sha256(SHIPPED_ONNX) == card["sha256"]
    assert SHIPPED_ONNX.stat().st_size == card["bytes"] <= 10_000_000
    meta = read_metadata(SHIPPED_ONNX)
    assert meta["names"] == NAMES and card["metadata_props"]["names"] == NAMES
    assert meta["task"] == "detect" and ast.literal_eval(meta["imgsz"]) == [INPUT_HEIGHT, INPUT_WIDTH]
    assert card["class_names"] == {str(i): c for i, c in enumerate(CLASS_NAMES)}
    sess = ort.InferenceSession(str(SHIPPED_ONNX), providers=["CPUExecutionProvider"])
    assert sess.get_outputs()[0].shape == card["output"]["shape"]
    # the seeds it was trained/measured on are not the project's benchmark or development seeds
    seeds = [d["seed"] for d in card["training_data"]] + [card[r]["seed"] for r in ("validation_data",
                                                                                   "evaluation_data")]
    assert len(set(seeds)) == len(seeds) and not set(seeds) & {7, 2026}


def test_shipped_card_yields_the_retraining_commands(tmp_path):
    card = json.loads(SHIPPED_CARD.read_text())
    cmds = commands(card, tmp_path, Path("models"), "causeway", "python")
    simulate = [c for c in cmds if c[1] == "simulate"]
    sets = [*card["training_data"], card["validation_data"], card["evaluation_data"]]
    assert [c[c.index("--seed") + 1] for c in simulate] == [str(d["seed"]) for d in sets]
    assert [c[c.index("--clips") + 1] for c in simulate] == [str(d["clips"]) for d in sets]
    for c, d in zip(simulate, sets):
        if d["config_file"] != "default":
            assert c[c.index("--config") + 1] == d["config_file"]
            assert (MODELS.parent / d["config_file"]).exists()
    train = next(c for c in cmds if c[3] == "train")
    assert train.count("--out") == 1 and train.count("--train") == 1 and train.count("--val") == 1
    assert train[train.index("--train") + 1:train.index("--val")] == [
        str(tmp_path / f"training-{k}") for k in range(len(card["training_data"]))]
    # the recipe's own flags come through unchanged
    for flag in ("--max-steps", "--seed", "--threads"):
        assert flag in train
    assert cmds[-1][3] == "card"
