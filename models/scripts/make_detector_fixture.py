"""Makes the detector fixtures under `server/tests/fixtures/detector/`: tiny ONNX graphs with the
exact output layouts and metadata of exported detectors, whose outputs are known in closed form,
for the Rust detector's tests (`server/tests/detector_decode.rs`, `docs/detector-contract.md`).

    models/.venv/bin/python models/scripts/make_detector_fixture.py [--out DIR]

`models/tests/test_detector_fixture.py` re-makes them and checks that the committed files give
the same outputs (and carry the same metadata), so the fixtures cannot drift from this script.

Design: each graph emits a fixed list of boxes (constants, in input pixels). Box j's score for
class c is `base[c, j] + gain[c, j] * min(images[0, channel_j, region_j])`: the *minimum* of one
colour channel over a fixed rectangle of the input, so the score is exact (no summation error)
and it is high only if the whole rectangle holds the colour. The test images paint coloured
blocks (given here in input pixels) under those rectangles, so a score says that the letterbox
put the image where Ultralytics puts it: two boxes are scored on the grey padding rows (114/255
only if the padding is at least that tall) and on the image's first rows (the block's colour only
if the image starts exactly there). Only the class the box is meant to be gets a gain; the other
classes get small constant scores, except where a test needs a runner-up class.

Graphs (all opset 18, weights inside, a few KB):
* `ultralytics.onnx`: static [1, 3, 192, 320] input `images`, output `output0` [1, 4+C, N] with
  names {0: 'person', 1: 'bicycle', 2: 'car', 3: 'dog'}, Ultralytics' metadata.
* `end_to_end.onnx`: dynamic batch, height and width; output [B, N, 6] (x1, y1, x2, y2, score,
  class); names {0: 'vehicle', 1: 'pedestrian', 2: 'cyclist'}; imgsz [256, 256].
* `bare.onnx`: Ultralytics layout, 3 classes, dynamic height and width, no metadata at all.
* `unknown_names.onnx`: Ultralytics layout with names {0: 'foo', 1: 'bar'}.
* `wrong_output.onnx`: a [1, 3, 192, 320] input and a [1, 10] output: not a detector.
"""

from __future__ import annotations

import argparse
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402
import onnx  # noqa: E402
import torch  # noqa: E402
from torch import nn  # noqa: E402

OUT = Path(__file__).resolve().parents[2] / "server" / "tests" / "fixtures" / "detector"
OPSET = 18
R, G, B = 0, 1, 2
PAD = 114


@dataclass(frozen=True)
class Box:
    """One output box: `box` x1, y1, x2, y2 and the score `region` x1, y1, x2, y2 (half-open)
    in input pixels, the scored `channel`, the `cls` it is meant to be and its `gain`; `base`
    is that class's constant score."""
    box: tuple[float, float, float, float]
    region: tuple[int, int, int, int]
    channel: int
    cls: int
    gain: float = 1.0
    base: float = 0.0
    others: dict[int, float] = field(default_factory=dict)  # constant scores of other classes


@dataclass(frozen=True)
class Fixture:
    file: str
    layout: str  # "ultralytics" | "end_to_end"
    classes: int
    boxes: tuple[Box, ...]
    input_hw: tuple[int, int]  # the example / test input size
    dynamic: tuple[int, ...]  # dynamic input axes
    metadata: dict[str, str]
    # The test scene: background colour, content rows [top, bottom) (the rest is padding),
    # and coloured blocks (x1, y1, x2, y2, (r, g, b)) in input pixels.
    content_rows: tuple[int, int]
    blocks: tuple[tuple[int, int, int, int, tuple[int, int, int]], ...]


def ultralytics_metadata(names: dict[int, str], imgsz: list[int], batch: int = 1, **extra) -> dict[str, str]:
    """What Ultralytics' ONNX export writes (each value as Python's `str()`), minus the date and
    version, which would make the fixture differ from run to run."""
    meta = {
        "description": "Causeway detector test fixture (models/scripts/make_detector_fixture.py)",
        "author": "Ultralytics",
        "license": "AGPL-3.0 License (https://ultralytics.com/license)",
        "docs": "https://docs.ultralytics.com",
        "stride": 32,
        "task": "detect",
        "batch": batch,
        "imgsz": imgsz,
        "names": names,
        **extra,
    }
    return {k: str(v) for k, v in meta.items()}


ULTRALYTICS = Fixture(
    file="ultralytics.onnx",
    layout="ultralytics",
    classes=4,
    boxes=(
        Box((40, 70, 120, 130), (50, 80, 110, 120), R, cls=2),  # car: 200/255
        Box((44, 72, 124, 132), (50, 80, 110, 120), R, cls=2, gain=0.7),  # the same car, lower: NMS drops it
        Box((200, 55, 230, 115), (205, 60, 225, 110), G, cls=0),  # rider: 180/255
        Box((195, 95, 245, 145), (200, 100, 240, 140), B, cls=1),  # their bicycle: 90/255
        Box((260, 140, 310, 180), (265, 145, 305, 175), B, cls=3, others={2: 0.3}),  # a dog (car 0.3 second)
        Box((130, 150, 160, 185), (0, 0, 320, 6), G, cls=0),  # a person scored on the top padding: 114/255
        Box((280, 20, 300, 60), (280, 6, 320, 10), B, cls=0),  # a person scored on the first image rows: 150/255
        Box((10, 10, 30, 30), (10, 20, 30, 40), R, cls=2, base=0.2),  # a car on black: 0.2, under the threshold
    ),
    input_hw=(192, 320),
    dynamic=(),
    metadata=ultralytics_metadata({0: "person", 1: "bicycle", 2: "car", 3: "dog"}, [192, 320],
                                  args={"batch": 1, "half": False, "dynamic": False, "nms": False}),
    content_rows=(6, 186),  # a 16:9 image letterboxed into 320x192
    blocks=(
        (40, 70, 120, 130, (200, 0, 0)),
        (190, 50, 250, 150, (0, 180, 90)),
        (255, 135, 315, 182, (0, 0, 220)),
        (270, 6, 320, 20, (0, 0, 150)),
    ),
)

END_TO_END = Fixture(
    file="end_to_end.onnx",
    layout="end_to_end",
    classes=3,
    boxes=(
        Box((20, 100, 100, 150), (30, 110, 90, 140), R, cls=0),  # vehicle: 200/255
        Box((150, 90, 170, 140), (0, 0, 256, 56), G, cls=1),  # pedestrian scored on the top padding: 114/255
        Box((180, 110, 230, 210), (185, 115, 225, 185), B, cls=2),  # cyclist reaching into the bottom padding: 90/255
        Box((0, 0, 0, 0), (0, 0, 1, 1), R, cls=0, gain=0.0),  # empty slots, score 0 (as end-to-end graphs pad)
        Box((0, 0, 0, 0), (0, 0, 1, 1), R, cls=0, gain=0.0),
        Box((100, 60, 140, 80), (100, 60, 140, 80), R, cls=0, base=0.2),  # vehicle on black: 0.2, under the threshold
        Box((200, 60, 250, 90), (210, 56, 250, 60), R, cls=0),  # vehicle scored on the first image rows: 120/255
    ),
    input_hw=(256, 256),
    dynamic=(0, 2, 3),
    metadata=ultralytics_metadata({0: "vehicle", 1: "pedestrian", 2: "cyclist"}, [256, 256],
                                  end2end=True, args={"batch": 1, "dynamic": True, "nms": True}),
    content_rows=(56, 200),  # a 16:9 image letterboxed into 256x256
    blocks=(
        (10, 90, 110, 160, (200, 0, 0)),
        (175, 105, 235, 195, (0, 0, 90)),
        (200, 56, 256, 75, (120, 0, 0)),
    ),
)

BARE = Fixture(
    file="bare.onnx",
    layout="ultralytics",
    classes=3,
    boxes=(
        Box((10, 10, 50, 40), (0, 0, 320, 2), G, cls=0, gain=0.5, base=0.5),  # 0.5 + 0.5 * 114/255
        Box((100, 100, 140, 150), (0, 0, 320, 2), G, cls=2, gain=0.0, base=0.5),
    ),
    input_hw=(192, 320),
    dynamic=(2, 3),
    metadata={},
    content_rows=(6, 186),
    blocks=(),
)

UNKNOWN_NAMES = Fixture(
    file="unknown_names.onnx",
    layout="ultralytics",
    classes=2,
    boxes=(Box((10, 10, 20, 20), (0, 0, 4, 4), R, cls=0),),
    input_hw=(64, 64),
    dynamic=(),
    metadata=ultralytics_metadata({0: "foo", 1: "bar"}, [64, 64]),
    content_rows=(0, 64),
    blocks=(),
)

DETECTORS = (ULTRALYTICS, END_TO_END, BARE, UNKNOWN_NAMES)


class FixedBoxes(nn.Module):
    """The closed-form detector of the module docs, in either output layout."""

    def __init__(self, fx: Fixture):
        super().__init__()
        self.layout = fx.layout
        self.regions = [(b.channel, *b.region) for b in fx.boxes]
        n, c = len(fx.boxes), fx.classes
        base = torch.zeros(c, n)
        gain = torch.zeros(c, n)
        for j, b in enumerate(fx.boxes):
            for k in range(c):
                base[k, j] = 0.01 * (k + 1)
            for k, v in b.others.items():
                base[k, j] = v
            base[b.cls, j] = b.base
            gain[b.cls, j] = b.gain
        xyxy = torch.tensor([b.box for b in fx.boxes], dtype=torch.float32)
        if fx.layout == "ultralytics":
            cxcywh = torch.stack([(xyxy[:, 0] + xyxy[:, 2]) / 2, (xyxy[:, 1] + xyxy[:, 3]) / 2,
                                  xyxy[:, 2] - xyxy[:, 0], xyxy[:, 3] - xyxy[:, 1]])  # [4, N]
            self.register_buffer("boxes", cxcywh)
            self.register_buffer("base", base)  # [C, N]
            self.register_buffer("gain", gain)
        else:
            cls = torch.tensor([b.cls for b in fx.boxes])
            self.register_buffer("boxes", xyxy)  # [N, 4]
            self.register_buffer("base", base[cls, torch.arange(n)])  # [N]
            self.register_buffer("gain", gain[cls, torch.arange(n)])
            self.register_buffer("cls", cls.to(torch.float32))

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        mins = torch.stack([images[:, ch, y1:y2, x1:x2].amin(dim=(1, 2)) for ch, x1, y1, x2, y2 in self.regions],
                           dim=1)  # [B, N]
        batch = images.shape[0]
        if self.layout == "ultralytics":
            scores = self.base.unsqueeze(0) + self.gain.unsqueeze(0) * mins.unsqueeze(1)  # [B, C, N]
            return torch.cat([self.boxes.unsqueeze(0).expand(batch, -1, -1), scores], dim=1)
        score = self.base.unsqueeze(0) + self.gain.unsqueeze(0) * mins  # [B, N]
        return torch.cat([self.boxes.unsqueeze(0).expand(batch, -1, -1), score.unsqueeze(2),
                          self.cls.view(1, -1, 1).expand(batch, -1, -1)], dim=2)


class WrongOutput(nn.Module):
    """A [1, 3, H, W] → [1, 10] graph: an image classifier's shape, not a detector's."""

    def __init__(self):
        super().__init__()
        self.register_buffer("w", torch.linspace(0.1, 1.0, 10))

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return images.mean(dim=(1, 2, 3)).unsqueeze(1) * self.w.unsqueeze(0)


def scene(fx: Fixture) -> torch.Tensor:
    """The letterboxed test input `[1, 3, H, W]` of a fixture: padding grey outside the content
    rows, black inside, the blocks painted on."""
    h, w = fx.input_hw
    img = np.full((h, w, 3), PAD, dtype=np.uint8)
    top, bottom = fx.content_rows
    img[top:bottom] = 0
    for x1, y1, x2, y2, rgb in fx.blocks:
        img[y1:y2, x1:x2] = rgb
    return torch.from_numpy(img).permute(2, 0, 1).unsqueeze(0).float() / 255.0


def example(fx: Fixture) -> torch.Tensor:
    return scene(fx)


def export(module: nn.Module, example_input: torch.Tensor, path: Path, dynamic: tuple[int, ...],
           metadata: dict[str, str]) -> None:
    # Dim.DYNAMIC, not named Dims: a named Dim with min < 2 does not export (see
    # /work/shared/notes/environment.md); the symbols are renamed afterwards, as Ultralytics names them.
    shapes = ({a: torch.export.Dim.DYNAMIC for a in dynamic},) if dynamic else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        program = torch.onnx.export(module.eval(), (example_input,), dynamo=True, opset_version=OPSET,
                                    input_names=["images"], output_names=["output0"], dynamic_shapes=shapes,
                                    external_data=False, verbose=False)
    model = program.model_proto
    names = {0: "batch", 2: "height", 3: "width"}
    symbols = {}
    for axis, dim in enumerate(model.graph.input[0].type.tensor_type.shape.dim):
        if dim.dim_param and axis in names:
            symbols[dim.dim_param] = names[axis]
    for info in [*model.graph.input, *model.graph.output]:
        for dim in info.type.tensor_type.shape.dim:
            if dim.dim_param in symbols:
                dim.dim_param = symbols[dim.dim_param]
    # The exporter's per-node provenance (this file's path, line numbers, stack traces) and its
    # intermediate shapes: two thirds of the bytes, and they would change the file whenever this
    # script is edited. The graph itself is untouched.
    del model.graph.value_info[:]
    del model.graph.metadata_props[:]
    for node in model.graph.node:
        del node.metadata_props[:]
        node.doc_string = ""
    del model.metadata_props[:]
    for k, v in metadata.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = k, v
    model.producer_name = "causeway make_detector_fixture.py"
    model.producer_version = ""
    onnx.checker.check_model(model)
    path.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(path))


def make(out: Path) -> list[Path]:
    written = []
    torch.manual_seed(0)
    for fx in DETECTORS:
        path = out / fx.file
        export(FixedBoxes(fx), example(fx), path, fx.dynamic, fx.metadata)
        written.append(path)
    path = out / "wrong_output.onnx"
    export(WrongOutput(), torch.zeros(1, 3, 192, 320), path, (),
           ultralytics_metadata({0: "car"}, [192, 320]))
    written.append(path)
    return written


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(OUT), help="where to write the graphs")
    a = p.parse_args()
    for path in make(Path(a.out)):
        print(f"wrote {path} ({path.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
