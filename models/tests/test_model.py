import numpy as np
import pytest
import torch
import torchvision

from causeway_train.hires import make_model_for, model_config
from causeway_train.model import Backbone, DrivingModel, ModelConfig, load_torchvision_resnet, logits_of, make_model
from causeway_train.intervention import box_pixels, erase_box
from causeway_train.variants import VARIANTS

TINY = dict(input_width=64, input_height=32, width=8, blocks=(1, 1, 1), hidden=12, roi_size=4, roi_channels=5,
            fc=(16, 8, 4))


def tiny_model(name: str, **over) -> DrivingModel:
    torch.manual_seed(0)
    return make_model_for(model_config({**TINY, **VARIANTS[name].model, **over}))


def inputs(b: int, n: int, seed: int = 0, t: int = 3, h: int = 32, w: int = 64):
    g = torch.Generator().manual_seed(seed)
    xy = torch.rand(b, t, n, 2, generator=g) * torch.tensor([w * 0.6, h * 0.6])
    boxes = torch.cat([xy, xy + torch.tensor([w * 0.3, h * 0.3])], dim=3)
    masks = torch.ones(b, t, 1, h, w)
    masks[:, :, :, 4:12, 10:30] = 0
    return torch.randn(b, t, 3, h, w, generator=g), masks, boxes, torch.ones(b, n)


# Every variant as the paper has it, with the object branch on a finer stage (pixel attention has
# no object branch, and pools the last stage; the feature operator edits the last stage's map,
# which the ego feature averages), and (for the
# variants that have an object branch, which box geometry belongs to) with box geometry. The
# box-only model has neither a feature map nor a geometry embedding (it reads the geometry itself).
IMAGE_VARIANTS = sorted(name for name in VARIANTS if VARIANTS[name].model.get("backbone") != "none")
SHAPES = [(name, 0, 0) for name in sorted(VARIANTS)] + [
    (name, 1, 0) for name in IMAGE_VARIANTS
    if VARIANTS[name].model.get("aggregation") != "pixel" and VARIANTS[name].model.get("mask_mode") != "feature"] + [
    (name, 0, 6) for name in IMAGE_VARIANTS if VARIANTS[name].model.get("use_objects", True)]


@pytest.mark.parametrize("name,roi_stage,geometry", SHAPES)
@pytest.mark.parametrize("n", [0, 1, 7])
def test_every_variant_runs_forward_and_backward_and_every_parameter_gets_a_gradient(name, n, roi_stage, geometry):
    model = tiny_model(name, dropout=0.0, roi_stage=roi_stage, geometry=geometry).train()
    out = model(*inputs(3, n))
    logits = logits_of(out)
    assert logits.shape == (3, 2) and torch.isfinite(logits).all()
    if isinstance(out, tuple) and model.cfg.aggregation == "pixel":
        fh, fw = 32 // model.cfg.feature_stride, 64 // model.cfg.feature_stride
        assert out[1].shape == (3, 3, fh, fw)
    elif isinstance(out, tuple):
        assert out[1].shape == (3, n)
    (logits[:, 0].sum() - logits[:, 1].sum()).backward()
    for pname, p in model.named_parameters():
        assert p.grad is not None, f"{pname} got no gradient"
        assert torch.isfinite(p.grad).all(), f"{pname} has a non-finite gradient"
        # With objects present every weight takes part; with none, the object branch may not,
        # and a box-only model has no input at all: its classifier sees zeros (only biases learn).
        no_input = n == 0 and model.cfg.backbone == "none" and pname == "classifier.0.weight"
        if not no_input and (n >= 2 or not (
                pname.startswith("decoder.obj") or pname.startswith("decoder.roi")
                or pname.startswith("decoder.att") or pname.startswith("decoder.geometry")
                or pname.startswith("object_mlp") or pname.startswith("encoder.stem"))):
            assert p.grad.abs().sum() > 0, f"{pname} has an all-zero gradient"


@pytest.mark.parametrize("box", [(10.3, 5.2, 29.7, 14.1), (-6.0, 20.5, 17.0, 40.0), (47.9, 0.0, 64.0, 0.4)])
def test_a_feature_model_given_a_pixel_mask_zeroes_exactly_the_cells_the_engine_zeroes(box):
    # Training feeds the feature operator the same erased pixel mask as conv-mask; inference
    # (evaluate.py and the Rust engine) zeroes the cells floor(x1/s) .. ceil(x2/s) - 1 of the
    # whole frame's map. Both must be one removal, or training teaches another operator.
    model = tiny_model("partial_cnn_object_feature").eval()
    s = model.cfg.feature_stride
    frame = torch.randn(1, 3, 32, 64, generator=torch.Generator().manual_seed(3))
    mask = np.ones((1, 1, 32, 64), dtype=np.float32)
    erase_box(mask[0], box)
    with torch.no_grad():
        edited, ego = model.encoder(frame, torch.from_numpy(mask))
        whole, _ = model.encoder(frame, torch.ones(1, 1, 32, 64))
    r0, r1, c0, c1 = box_pixels(np.array(box) / s, 64 // s, 32 // s)
    expected = whole.clone()
    expected[..., r0:r1, c0:c1] = 0
    assert 0 < (r1 - r0) * (c1 - c0) < expected[0, 0].numel()
    torch.testing.assert_close(edited, expected, rtol=0, atol=0)
    torch.testing.assert_close(ego, expected.mean(dim=(2, 3)), rtol=0, atol=1e-6)


def test_the_feature_variant_trains_differently_from_the_reference_and_conv_and_rgb_rows_alike():
    assert VARIANTS["partial_cnn_object_feature"].trains_like != VARIANTS["partial_cnn_object"].trains_like
    assert VARIANTS["partial_cnn_rgb_twi"].trains_like == VARIANTS["partial_cnn_conv_twi"].trains_like


@pytest.mark.parametrize("name", ["partial_cnn_object", "partial_cnn_object_attention"])
def test_appending_invalid_objects_changes_nothing(name):
    model = tiny_model(name).eval()
    frames, masks, boxes, valid = inputs(2, 3)
    junk = torch.tensor([1.0, 2.0, 50.0, 30.0]).expand(2, 3, 4, 4)
    with torch.no_grad():
        a = model(frames, masks, boxes, valid)
        b = model(frames, masks, torch.cat([boxes, junk], 2), torch.cat([valid, torch.zeros(2, 4)], 1))
    torch.testing.assert_close(logits_of(a), logits_of(b), rtol=0, atol=1e-5)
    if isinstance(a, tuple):
        torch.testing.assert_close(a[1], b[1][:, :3], rtol=0, atol=1e-6)
        assert torch.all(b[1][:, 3:] == 0)


def test_no_objects_and_only_invalid_objects_give_the_same_answer():
    model = tiny_model("partial_cnn_object").eval()
    frames, masks, boxes, _ = inputs(2, 2)
    with torch.no_grad():
        none = model(frames, masks, boxes[:, :, :0], torch.zeros(2, 0))
        invalid = model(frames, masks, boxes, torch.zeros(2, 2))
    torch.testing.assert_close(none, invalid, rtol=0, atol=1e-6)


def test_attention_weights_sum_to_one_over_the_valid_objects():
    model = tiny_model("partial_cnn_object_attention").eval()
    frames, masks, boxes, valid = inputs(2, 5)
    valid[0, 1] = 0
    with torch.no_grad():
        _, att = model(frames, masks, boxes, valid)
        _, att_none = model(frames, masks, boxes, torch.zeros(2, 5))
    torch.testing.assert_close(att.sum(1), torch.ones(2))
    assert att[0, 1] == 0 and (att >= 0).all()
    assert torch.all(att_none == 0)


def test_pixel_attention_weighs_each_frames_cells_to_one_and_ignores_the_object_list():
    model = tiny_model("pixel_attention").eval()
    frames, masks, boxes, valid = inputs(2, 3)
    with torch.no_grad():
        logits, att = model(frames, masks, boxes, valid)
        logits_none, att_none = model(frames, masks, boxes[:, :, :0], valid[:, :0])
    torch.testing.assert_close(att.sum(dim=(2, 3)), torch.ones(2, 3))
    assert (att >= 0).all()
    # The baseline sees pixels only: which boxes are listed changes nothing.
    torch.testing.assert_close(logits, logits_none, rtol=0, atol=0)
    torch.testing.assert_close(att, att_none, rtol=0, atol=0)
    # Its removal is in the pixels: masking a region changes the answer.
    with torch.no_grad():
        masked, _ = model(frames, masks * 0 + 1 - (torch.arange(64) < 32).float().view(1, 1, 1, 1, 64), boxes, valid)
    assert not torch.allclose(masked, logits)


def test_the_causality_test_puts_only_attended_objects_to_the_test():
    from causeway_train.evaluate import attended

    attention = np.full((2, 4), 0.001, dtype=np.float32)  # h=2, w=4 cells of stride 16
    attention[1, 3] = 0.5
    boxes = np.array([[0, 0, 10, 10],       # cell (0, 0) only: 0.001 < 0.002
                      [40, 20, 60, 30],     # cells (1, 2..3): reaches 0.5
                      [100, 40, 120, 60],   # outside the map: overlaps no cell
                      [30, 0, 50, 10]])     # cells (0, 1..3): 0.001
    assert attended(attention, boxes, 16).tolist() == [False, True, False, False]
    assert attended(attention, boxes, 16, threshold=0.001).tolist() == [True, True, False, True]


def test_pixel_attention_needs_no_object_branch_and_the_last_stage():
    with pytest.raises(ValueError, match="no object branch"):
        ModelConfig(**{**TINY, "aggregation": "pixel", "use_objects": True})
    with pytest.raises(ValueError, match="pools the last stage"):
        ModelConfig(**{**TINY, **VARIANTS["pixel_attention"].model, "roi_stage": 1})


def test_the_object_branch_makes_the_answer_depend_on_the_object_list():
    model = tiny_model("partial_cnn_object").eval()
    frames, masks, boxes, valid = inputs(1, 3)
    with torch.no_grad():
        a = model(frames, masks, boxes, valid)
        b = model(frames, masks, boxes[:, :, 1:], valid[:, 1:])
    assert not torch.allclose(a, b)


def test_imagenet_resnet_weights_from_a_local_file_load_into_the_partial_backbone(tmp_path):
    torch.manual_seed(1)
    resnet = torchvision.models.resnet18(weights=None).eval()
    for m in resnet.modules():  # non-trivial batch-norm statistics, as trained weights have
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.uniform_(-0.5, 0.5)
            m.running_var.uniform_(0.5, 2.0)
    path = tmp_path / "resnet18.pth"
    torch.save(resnet.state_dict(), path)

    cfg = ModelConfig(width=64, blocks=(2, 2, 2), input_width=96, input_height=64)
    state = torch.load(path, map_location="cpu", weights_only=True)
    partial = Backbone(cfg).eval()
    skipped = load_torchvision_resnet(partial, state)
    assert any(k.startswith("layer4.") for k in skipped) and "fc.weight" in skipped
    for k, v in partial.state_dict().items():
        assert torch.equal(v, state[k]), k

    # The same weights in the vanilla layout reproduce torchvision's own forward exactly:
    # the keys map to the right layers.
    vanilla = Backbone(ModelConfig(**{**cfg.to_dict(), "backbone": "vanilla", "mask_mode": "rgb"})).eval()
    load_torchvision_resnet(vanilla, state)
    x = torch.randn(2, 3, 64, 96)
    with torch.no_grad():
        ref = resnet.layer3(resnet.layer2(resnet.layer1(resnet.maxpool(resnet.relu(resnet.bn1(resnet.conv1(x)))))))
        got, _ = vanilla(x, torch.ones(2, 1, 64, 96))
        got_partial, _ = partial(x, torch.ones(2, 1, 64, 96))
    torch.testing.assert_close(got, ref, rtol=1e-4, atol=1e-4)
    assert got_partial.shape == ref.shape


def test_resnet_weights_of_another_layout_are_refused_with_the_key_named():
    state = torchvision.models.resnet18(weights=None).state_dict()
    with pytest.raises(ValueError, match=r"conv1\.weight.*shape"):
        load_torchvision_resnet(Backbone(ModelConfig(width=32)), state)
    with pytest.raises(ValueError, match="not a torchvision ResNet"):
        load_torchvision_resnet(Backbone(ModelConfig()), {"weight": torch.zeros(1)})


def test_invalid_configs_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="multiple of the backbone.s stride"):
        ModelConfig(input_width=100, input_height=96)
    with pytest.raises(ValueError, match="vanilla CNN has no mask"):
        ModelConfig(backbone="vanilla", mask_mode="conv")


def test_the_feature_operator_removes_on_the_feature_map_as_the_contract_says(tiny_dataset):
    """Nothing removed: the feature path equals the ordinary forward pass. An object removed:
    its feature cells are zeroed (with or without dropping it), which changes the answer."""
    from causeway_train.batches import WindowSet, cache_frames
    from causeway_train.dataset import read_dataset
    from causeway_train.evaluate import intervene

    torch.manual_seed(0)
    model = tiny_model("partial_cnn_object").eval()
    ds = read_dataset(tiny_dataset, splits=("train",))
    clips = ds.clips["train"]
    ws = WindowSet(clips, cache_frames(clips, 64, 32, ds.manifest, "decode"), ds.manifest, 3, 64, 32)
    i = next(j for j, w in enumerate(ws.windows) if len(w.track_ids) >= 2)
    model.encoder.mask_mode = "conv"
    conv = intervene(model, ws, i, "cpu", [([], []), ([], [0])], [])
    model.encoder.mask_mode = "feature"
    feat = intervene(model, ws, i, "cpu", [([], []), ([], [0]), ([0], [0]), ([0], [])], [])
    assert np.allclose(feat[:2], conv, atol=1e-5)  # no hole: identical; list-only: identical
    assert abs(feat[3] - feat[0]) > 1e-6  # zeroing the object's cells changes P(go)
    assert abs(feat[2] - feat[1]) > 1e-6


def test_an_object_branch_on_an_earlier_stage_pools_a_finer_map_and_ships_monolithic_only(tmp_path):
    model = tiny_model("partial_cnn_object", roi_stage=1).eval()
    cfg = model.cfg
    assert (cfg.feature_stride, cfg.feature_channels, cfg.ego_channels) == (4, 8, 32)
    frames, masks, boxes, valid = inputs(2, 3)
    with torch.no_grad():
        fmap, ego = model.encoder(frames.flatten(0, 1), masks.flatten(0, 1))
    assert fmap.shape[-2:] == (32 // 4, 64 // 4) and ego.shape == (6, 32)
    # Its encoder output is not what the split pair's contract needs (ego = mean of the map).
    from causeway_train.export import export_graphs
    with pytest.raises(ValueError, match="monolithic only"):
        export_graphs(model, tmp_path, "fine", split=True)
    with pytest.raises(ValueError, match="roi_stage"):
        ModelConfig(**{**TINY, "roi_stage": 4})


CONV_VARIANTS = sorted(name for name in IMAGE_VARIANTS
                       if VARIANTS[name].model.get("mask_mode") == "conv" and VARIANTS[name].model.get("backbone") != "vanilla")


@pytest.mark.parametrize("name", CONV_VARIANTS)
def test_a_removed_objects_pixels_never_reach_the_answer(name):
    """Removal with the convolution mask means what is under the hole cannot matter: any
    pixels there give the same logits. For the high-resolution object branch this covers both
    paths (the pooled scene path, where a cell with one masked pixel is masked, and the stem,
    which sees the masked frame)."""
    model = tiny_model(name, input_width=64, input_height=32).eval()
    frames, masks, boxes, valid = inputs(2, 3)
    other = frames.clone()
    hole = masks == 0  # [B, T, 1, H, W]
    other[hole.expand_as(other)] = torch.randn(int(hole.expand_as(other).sum()))
    with torch.no_grad():
        a, b = logits_of(model(frames, masks, boxes, valid)), logits_of(model(other, masks, boxes, valid))
    assert torch.equal(a, b)
    with torch.no_grad():  # and the test can fail: outside the hole, pixels do matter
        other[~hole.expand_as(other)] += 1.0
        assert not torch.equal(a, logits_of(model(other, masks, boxes, valid)))



def test_the_high_resolution_branch_reads_pixels_the_pooled_scene_path_averages_away():
    """A pattern that averages to the same 2x2 means (a checkerboard against flat grey) inside
    an object's box: the pooled scene path sees no difference, the object stem does."""
    model = tiny_model("partial_cnn_object_hires", input_width=64, input_height=32).eval()
    frames, masks, boxes, valid = inputs(1, 1)
    masks = torch.ones_like(masks)
    boxes[:] = torch.tensor([16.0, 8.0, 40.0, 24.0])
    flat, checker = frames.clone(), frames.clone()
    flat[..., 8:24, 16:40] = 0.0
    yy, xx = torch.meshgrid(torch.arange(8, 24), torch.arange(16, 40), indexing="ij")
    checker[..., 8:24, 16:40] = ((yy + xx) % 2 * 2 - 1).to(frames.dtype)
    pool = torch.nn.functional.avg_pool2d
    assert torch.equal(pool(flat.flatten(0, 1), 2), pool(checker.flatten(0, 1), 2))
    with torch.no_grad():
        a = logits_of(model(flat, masks, boxes, valid))
        b = logits_of(model(checker, masks, boxes, valid))
    assert not torch.allclose(a, b)


def test_a_high_resolution_config_round_trips_and_bad_ones_are_refused():
    cfg = model_config({**TINY, **VARIANTS["partial_cnn_object_hires"].model})
    assert cfg.feature_stride == 32 and model_config(cfg.to_dict()) == cfg
    assert "scene_pool" not in ModelConfig(**TINY).to_dict()  # plain cards read as they did
    with pytest.raises(ValueError, match="multiple of the pooled backbone's stride 32"):
        model_config({**VARIANTS["partial_cnn_object_hires"].model, "input_width": 336})
    with pytest.raises(ValueError, match="mean aggregation"):
        model_config({**VARIANTS["partial_cnn_object_hires"].model, "aggregation": "attention"})
