"""Training throughput (windows/s, forward + backward + Adam step, batch 16, T = 3, N = 8
objects) of the reference variant at several input sizes, measured in one process one after
another so that the ratio holds under whatever else shares the CPU. A size may end in
`:roiK` for an object branch on backbone stage K (`--roi-stage`), e.g. `160x96:roi1`.
Usage: python models/scripts/throughput.py [--steps 6] [--threads 2] WxH[:roiK] ..."""

import argparse
import os
import time

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402

from causeway_train.model import DrivingModel, ModelConfig, logits_of  # noqa: E402


def windows_per_s(width: int, height: int, steps: int, batch: int = 16, n: int = 8, roi_stage: int = 0) -> float:
    model = DrivingModel(ModelConfig(input_width=width, input_height=height, roi_stage=roi_stage))
    opt = torch.optim.Adam(model.parameters(), lr=5e-4)
    frames = torch.randn(batch, 3, 3, height, width)  # [B, T, 3, H, W]
    masks = torch.ones(batch, 3, 1, height, width)  # [B, T, 1, H, W]
    xy = torch.rand(batch, 3, n, 2) * torch.tensor([width * 0.8, height * 0.8])
    boxes = torch.cat([xy, xy + torch.tensor([width * 0.1, height * 0.2])], dim=-1)  # [B, T, N, 4]
    valid = torch.ones(batch, n)
    y = torch.randint(0, 2, (batch,))
    model.train()
    for step in range(steps + 1):
        if step == 1:  # the first step warms up
            start = time.perf_counter()
        loss = F.cross_entropy(logits_of(model(frames, masks, boxes, valid)), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
    return steps * batch / (time.perf_counter() - start)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("sizes", nargs="+")
    p.add_argument("--steps", type=int, default=6)
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    for s in args.sizes:
        size, _, roi = s.partition(":roi")
        w, h = (int(v) for v in size.split("x"))
        rate = windows_per_s(w, h, args.steps, roi_stage=int(roi or 0))
        print(f"{s}: {rate:.1f} windows/s", flush=True)


if __name__ == "__main__":
    main()
