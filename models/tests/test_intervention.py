import numpy as np
import pytest

from causeway_train.batches import WindowSet, cache_frames
from causeway_train.dataset import GO, STOP, read_dataset
from causeway_train.intervention import box_pixels, choose_removal, remove_object


def test_only_go_windows_with_more_than_one_object_are_intervened_on():
    rng = np.random.default_rng(0)
    for n in range(0, 6):
        assert choose_removal(STOP, n, rng) is None
    assert choose_removal(GO, 0, rng) is None
    assert choose_removal(GO, 1, rng) is None
    assert choose_removal(GO, 2, rng) in (0, 1)


def test_the_removed_object_is_uniform_over_the_whole_list_and_never_outside_it():
    rng = np.random.default_rng(1)
    n, draws = 5, 20000
    counts = np.bincount([choose_removal(GO, n, rng) for _ in range(draws)], minlength=n + 1)
    assert counts[n] == 0  # randint(0, N) + 1 would land here
    assert counts[0] > 0  # and would never land here
    expected = draws / n
    chi2 = float(((counts[:n] - expected) ** 2 / expected).sum())
    assert chi2 < 18.5  # p = 0.001 at 4 degrees of freedom


def test_removal_zeroes_the_box_as_x1_y1_x2_y2_not_transposed_in_every_frame():
    t, h, w = 3, 40, 100
    masks = np.ones((t, 1, h, w), dtype=np.float32)
    boxes = np.array([[[5, 2, 15, 8], [60.2, 10.5, 90.0, 20.0], [0, 0, 3, 3]]] * t, dtype=np.float32)
    out, kept = remove_object(masks, boxes, 1)
    for f in range(t):
        hole = out[f, 0] == 0
        rows, cols = np.nonzero(hole)
        assert (rows.min(), rows.max(), cols.min(), cols.max()) == (10, 19, 60, 89)
        assert hole.sum() == 10 * 30
    assert np.array_equal(kept, boxes[:, [0, 2]])
    assert masks.min() == 1  # the input is left alone


def test_box_pixels_cover_every_pixel_the_box_overlaps_and_clip_to_the_image():
    assert box_pixels([0.5, 1.0, 2.0, 3.5], 10, 10) == (1, 4, 0, 2)
    assert box_pixels([-5, -5, 200, 200], 10, 8) == (0, 8, 0, 10)


def test_removing_an_object_that_is_not_there_is_an_error():
    with pytest.raises(IndexError):
        remove_object(np.ones((3, 1, 4, 4)), np.zeros((3, 2, 4)), 2)


def test_training_windows_lose_exactly_one_object_only_when_go_with_several(tiny_dataset):
    ds = read_dataset(tiny_dataset, splits=("train",))
    clips = ds.clips["train"]
    frames = cache_frames(clips, 64, 32, ds.manifest, "decode")
    plain = WindowSet(clips, frames, ds.manifest, 3, 64, 32)
    ws = WindowSet(clips, frames, ds.manifest, 3, 64, 32, intervention=True, seed=3)
    seen_removal = False
    for i, w in enumerate(ws.windows):
        item = ws[i]
        n = len(w.track_ids)
        if w.label == GO and n > 1:
            seen_removal = True
            assert item["removed"] in w.track_ids
            k = w.track_ids.index(item["removed"])
            assert item["boxes"].shape[1] == n - 1
            expected, _ = remove_object(plain[i]["masks"].numpy(), plain.scaled_boxes(w), k)
            assert np.array_equal(item["masks"].numpy(), expected)
            assert 0 < item["masks"].numpy().mean() < 1
        else:
            assert item["removed"] == -1
            assert item["boxes"].shape[1] == n
            assert item["masks"].numpy().min() == 1
    assert seen_removal
    # Seeded: the same epoch draws the same objects, the choice is a function of the seed.
    again = WindowSet(clips, frames, ds.manifest, 3, 64, 32, intervention=True, seed=3)
    assert [ws[i]["removed"] for i in range(len(ws))] == [again[i]["removed"] for i in range(len(ws))]


def test_decoy_holes_cover_background_only_and_move_like_an_object():
    from causeway_train.intervention import decoy_boxes

    rng = np.random.default_rng(4)
    boxes = np.array([[[10, 10, 30, 40], [50, 5, 70, 20]], [[12, 10, 32, 40], [52, 5, 72, 20]],
                      [[14, 10, 34, 40], [54, 5, 74, 20]]], dtype=np.float32)
    for _ in range(50):
        hole = decoy_boxes(boxes, 160, 96, rng)
        assert hole is not None
        for f in range(3):
            for k in range(2):
                b = boxes[f, k]
                assert not (hole[f, 0] < b[2] and b[0] < hole[f, 2] and hole[f, 1] < b[3] and b[1] < hole[f, 3])
        size = hole[:, 2:] - hole[:, :2]
        assert np.allclose(size, boxes[:, 0, 2:] - boxes[:, 0, :2]) or np.allclose(size, boxes[:, 1, 2:] - boxes[:, 1, :2])
    # A window filled by one object has no background to punch.
    assert decoy_boxes(np.array([[[0, 0, 160, 96]]] * 3, np.float32), 160, 96, rng) is None


def test_balanced_holes_come_at_one_rate_for_both_labels_and_only_go_windows_lose_objects(tiny_dataset):
    ds = read_dataset(tiny_dataset, splits=("train",))
    clips = ds.clips["train"]
    frames = cache_frames(clips, 64, 32, ds.manifest, "decode")
    ws = WindowSet(clips, frames, ds.manifest, 3, 64, 32, intervention=True, seed=3, hole_rate=0.5)
    holes, total = {GO: 0, STOP: 0}, {GO: 0, STOP: 0}
    for epoch in range(40):
        ws.set_epoch(epoch)
        for i, w in enumerate(ws.windows):
            item = ws[i]
            total[w.label] += 1
            holes[w.label] += int(item["masks"].numpy().min() == 0)
            if w.label == STOP or len(w.track_ids) < 2:
                assert item["removed"] == -1 and item["boxes"].shape[1] == len(w.track_ids)
            elif item["removed"] != -1:
                assert item["boxes"].shape[1] == len(w.track_ids) - 1
    for label in (GO, STOP):
        assert abs(holes[label] / total[label] - 0.5) < 0.08, (label, holes[label], total[label])
