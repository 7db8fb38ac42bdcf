"""The committed detector fixtures (`server/tests/fixtures/detector/`) are what
`models/scripts/make_detector_fixture.py` makes: the script re-exports every graph into a
temporary directory, and each committed graph must give the fresh one's outputs (and the torch
module's) on its test scene and on random inputs, declare the same inputs and outputs, and carry
the same metadata. Also checks the closed-form values the Rust tests rely on."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "server" / "tests" / "fixtures" / "detector"
SCRIPT = ROOT / "models" / "scripts" / "make_detector_fixture.py"


def _load_script():
    spec = importlib.util.spec_from_file_location("make_detector_fixture", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


fx = _load_script()
FILES = [f.file for f in fx.DETECTORS] + ["wrong_output.onnx"]


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    out = tmp_path_factory.mktemp("detector-fixtures")
    fx.make(out)
    return out


def _session(path: Path) -> ort.InferenceSession:
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    return ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])


def _signature(s: ort.InferenceSession):
    return ([(i.name, i.type, i.shape) for i in s.get_inputs()], [(o.name, o.type, o.shape) for o in s.get_outputs()])


def _inputs(name: str):
    if name == "wrong_output.onnx":
        scene = torch.zeros(1, 3, 192, 320)
        h, w = 192, 320
    else:
        f = next(f for f in fx.DETECTORS if f.file == name)
        scene = fx.scene(f)
        h, w = f.input_hw
    g = torch.Generator().manual_seed(3)
    return [scene, torch.rand(1, 3, h, w, generator=g)]


@pytest.mark.parametrize("name", FILES)
def test_committed_fixture_is_what_the_script_makes(fresh, name):
    committed, made = COMMITTED / name, fresh / name
    assert committed.is_file(), f"{committed} is missing: run {SCRIPT.relative_to(ROOT)}"
    a, b = _session(committed), _session(made)
    assert _signature(a) == _signature(b)
    meta_a = {p.key: p.value for p in onnx.load(str(committed)).metadata_props}
    meta_b = {p.key: p.value for p in onnx.load(str(made)).metadata_props}
    assert meta_a == meta_b
    for x in _inputs(name):
        ya = a.run(None, {"images": x.numpy()})[0]
        yb = b.run(None, {"images": x.numpy()})[0]
        assert ya.shape == yb.shape
        np.testing.assert_allclose(ya, yb, rtol=0, atol=1e-6)


@pytest.mark.parametrize("f", fx.DETECTORS, ids=lambda f: f.file)
def test_onnxruntime_gives_the_torch_modules_outputs(f):
    module = fx.FixedBoxes(f).eval()
    s = _session(COMMITTED / f.file)
    for x in _inputs(f.file):
        with torch.no_grad():
            want = module(x).numpy()
        got = s.run(None, {"images": x.numpy()})[0]
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)


def test_ultralytics_fixture_closed_form():
    out = _session(COMMITTED / "ultralytics.onnx").run(None, {"images": fx.scene(fx.ULTRALYTICS).numpy()})[0][0]
    assert out.shape == (8, 8)  # 4 + C rows (C = 4), N = 8 boxes
    cx, cy, w, h = out[:4]
    np.testing.assert_array_equal([cx[0] - w[0] / 2, cy[0] - h[0] / 2, cx[0] + w[0] / 2, cy[0] + h[0] / 2],
                                  [40, 70, 120, 130])
    scores = out[4:]
    f32 = np.float32
    assert scores[2, 0] == f32(200) / f32(255)  # car on the red block
    assert scores[0, 2] == f32(180) / f32(255)  # rider on the green
    assert scores[1, 3] == f32(90) / f32(255)  # bicycle on the blue
    assert scores[0, 5] == f32(114) / f32(255)  # scored on the padding rows
    assert scores[0, 6] == f32(150) / f32(255)  # scored on the first image rows
    assert scores[:, 4].argmax() == 3  # the dog is a dog
    # Padding one row short (content from row 5) loses the padding-scored person.
    shifted = fx.scene(fx.ULTRALYTICS)
    shifted[:, :, 5] = 0
    out = _session(COMMITTED / "ultralytics.onnx").run(None, {"images": shifted.numpy()})[0][0]
    assert out[4, 5] == 0


def test_end_to_end_fixture_closed_form_at_other_sizes():
    s = _session(COMMITTED / "end_to_end.onnx")
    out = s.run(None, {"images": fx.scene(fx.END_TO_END).numpy()})[0][0]
    assert out.shape == (7, 6)
    np.testing.assert_array_equal(out[0], np.array([20, 100, 100, 150, 200 / 255, 0], dtype=np.float32))
    # Dynamic batch and size: two images of 320x320 run.
    out = s.run(None, {"images": np.zeros((2, 3, 320, 320), dtype=np.float32)})[0]
    assert out.shape == (2, 7, 6)


def test_metadata_is_ultralytics_style():
    meta = {p.key: p.value for p in onnx.load(str(COMMITTED / "ultralytics.onnx")).metadata_props}
    assert meta["names"] == "{0: 'person', 1: 'bicycle', 2: 'car', 3: 'dog'}"
    assert meta["imgsz"] == "[192, 320]"
    assert meta["stride"] == "32"
    assert meta["task"] == "detect"
    assert not onnx.load(str(COMMITTED / "bare.onnx")).metadata_props
