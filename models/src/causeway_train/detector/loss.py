"""Training targets and loss: a task-aligned assigner (TOOD / YOLOv8) and BCE + GIoU.

Assignment, per image: an anchor is a *candidate* for a ground-truth box when its cell centre
lies inside the box, or when it is the cell of that level holding the box centre (so a box
narrower than a stride-8 cell still has candidates). Among the candidates of each box the
`topk` with the largest alignment score^alpha * IoU^beta (score of the box's class, IoU of the
predicted box, both detached) become positives; an anchor claimed by several boxes keeps the
one it overlaps most. The class target of a positive is its alignment, rescaled so the best
anchor of each box gets that anchor's IoU (an IoU-aware soft label); every other anchor's is 0.

Loss = cls_weight * BCE(logits, soft labels).sum() / sum(soft labels)
     + box_weight * sum over positives of soft label * (1 - GIoU) / sum(soft labels).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F


def box_iou_pairwise(a: torch.Tensor, b: torch.Tensor, eps: float = 1e-7) -> torch.Tensor:
    """a [M, 4], b [N, 4] (x1 y1 x2 y2) -> IoU [M, N]."""
    lt = torch.maximum(a[:, None, :2], b[None, :, :2])
    rb = torch.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = (rb - lt).clamp(min=0).prod(-1)
    area_a = (a[:, 2:] - a[:, :2]).prod(-1)
    area_b = (b[:, 2:] - b[:, :2]).prod(-1)
    return inter / (area_a[:, None] + area_b[None, :] - inter + eps)


def giou(a: torch.Tensor, b: torch.Tensor, eps: float = 1e-7) -> torch.Tensor:
    """Element-wise generalised IoU of a [K, 4] and b [K, 4]."""
    lt = torch.maximum(a[:, :2], b[:, :2])
    rb = torch.minimum(a[:, 2:], b[:, 2:])
    inter = (rb - lt).clamp(min=0).prod(-1)
    area_a = (a[:, 2:] - a[:, :2]).prod(-1)
    area_b = (b[:, 2:] - b[:, :2]).prod(-1)
    union = area_a + area_b - inter + eps
    hull = (torch.maximum(a[:, 2:], b[:, 2:]) - torch.minimum(a[:, :2], b[:, :2])).prod(-1) + eps
    iou = inter / union
    return iou - (hull - union) / hull


@torch.no_grad()
def assign(scores: torch.Tensor, boxes: torch.Tensor, points: torch.Tensor, strides: torch.Tensor,
           gt_boxes: torch.Tensor, gt_labels: torch.Tensor, topk: int = 10, alpha: float = 0.5,
           beta: float = 6.0) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """One image. scores [N, C] (sigmoid), boxes [N, 4] predicted, points [N, 2], strides [N],
    gt_boxes [M, 4], gt_labels [M]. Returns soft class targets [N, C], target boxes [N, 4],
    positive mask [N]."""
    n, c = scores.shape
    cls_t = scores.new_zeros(n, c)
    box_t = boxes.new_zeros(n, 4)
    pos = torch.zeros(n, dtype=torch.bool, device=scores.device)
    m = gt_boxes.shape[0]
    if m == 0:
        return cls_t, box_t, pos
    x, y = points[:, 0][None], points[:, 1][None]
    inside = (x > gt_boxes[:, 0:1]) & (x < gt_boxes[:, 2:3]) & (y > gt_boxes[:, 1:2]) & (y < gt_boxes[:, 3:4])
    cx = (gt_boxes[:, 0:1] + gt_boxes[:, 2:3]) * 0.5
    cy = (gt_boxes[:, 1:2] + gt_boxes[:, 3:4]) * 0.5
    half = strides[None] * 0.5
    centre_cell = ((x - cx).abs() <= half) & ((y - cy).abs() <= half)
    candidate = inside | centre_cell  # [M, N]

    iou = box_iou_pairwise(gt_boxes, boxes).clamp(min=0)  # [M, N]
    cls_score = scores[:, gt_labels].T  # [M, N]
    align = cls_score.pow(alpha) * iou.pow(beta)
    align = torch.where(candidate, align + 1e-9, torch.zeros_like(align))  # candidates first
    k = min(topk, n)
    top = align.topk(k, dim=1).indices  # [M, k]
    chosen = torch.zeros_like(candidate)
    chosen.scatter_(1, top, True)
    chosen &= candidate
    # an anchor claimed by several boxes keeps the one it overlaps most
    claims = chosen.sum(0)
    if (claims > 1).any():
        best = torch.where(chosen, iou, torch.full_like(iou, -1.0)).argmax(0)
        multi = claims > 1
        chosen[:, multi] = False
        chosen[best[multi], multi.nonzero().squeeze(1)] = True
    pos = chosen.any(0)
    gt_of = chosen.float().argmax(0)  # [N], valid where pos

    align = align * chosen
    max_align = align.amax(1, keepdim=True).clamp(min=1e-9)
    max_iou = (iou * chosen).amax(1, keepdim=True)
    norm = (align / max_align * max_iou).amax(0)  # [N]
    cls_t[pos, gt_labels[gt_of[pos]]] = norm[pos]
    box_t[pos] = gt_boxes[gt_of[pos]]
    return cls_t, box_t, pos


def detection_loss(logits: torch.Tensor, pred_boxes: torch.Tensor, points: torch.Tensor,
                   strides: torch.Tensor, gt_boxes: list[torch.Tensor], gt_labels: list[torch.Tensor],
                   cls_weight: float = 1.0, box_weight: float = 2.5, topk: int = 10
                   ) -> tuple[torch.Tensor, dict[str, float]]:
    """logits [B, N, C], pred_boxes [B, N, 4] (x1 y1 x2 y2); gt lists of [M_b, 4] and [M_b]."""
    scores = logits.detach().sigmoid()
    targets, tboxes, positives = [], [], []
    for b in range(logits.shape[0]):
        t, tb, p = assign(scores[b], pred_boxes[b].detach(), points, strides, gt_boxes[b], gt_labels[b], topk)
        targets.append(t)
        tboxes.append(tb)
        positives.append(p)
    target = torch.stack(targets)
    tbox = torch.stack(tboxes)
    pos = torch.stack(positives)
    norm = target.sum().clamp(min=1.0)
    loss_cls = F.binary_cross_entropy_with_logits(logits, target, reduction="sum") / norm
    if pos.any():
        weight = target.sum(-1)[pos]
        loss_box = ((1.0 - giou(pred_boxes[pos], tbox[pos])) * weight).sum() / norm
    else:
        loss_box = pred_boxes.sum() * 0.0
    loss = cls_weight * loss_cls + box_weight * loss_box
    return loss, {"cls": float(loss_cls.detach()), "box": float(loss_box.detach()), "pos": float(pos.sum()) / logits.shape[0]}
