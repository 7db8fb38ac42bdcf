import torch
import torch.nn.functional as F

from causeway_train.model import Encoder, ModelConfig, PartialConv2d


def _pair(k=3, stride=1, padding=1, bias=True):
    torch.manual_seed(0)
    pconv = PartialConv2d(4, 6, k, stride, padding, bias=bias)
    conv = torch.nn.Conv2d(4, 6, k, stride, padding, bias=bias)
    conv.load_state_dict(pconv.state_dict())
    return pconv, conv


def test_partial_conv_equals_plain_conv_under_an_all_ones_mask_away_from_the_border():
    pconv, conv = _pair()
    x = torch.randn(2, 4, 12, 15)
    out, mask = pconv(x, torch.ones(2, 1, 12, 15))
    ref = conv(x)
    torch.testing.assert_close(out[..., 1:-1, 1:-1], ref[..., 1:-1, 1:-1], rtol=0, atol=1e-6)
    assert torch.equal(mask, torch.ones(2, 1, 12, 15))


def test_partial_conv_renormalises_zero_padding_at_the_border_by_window_over_count():
    pconv, conv = _pair(bias=False)
    x = torch.randn(1, 4, 8, 8)
    out, _ = pconv(x, torch.ones(1, 1, 8, 8))
    ref = conv(x)
    # A corner output sees 4 of 9 pixels, an edge output 6 of 9.
    torch.testing.assert_close(out[..., 0, 0], ref[..., 0, 0] * 9 / 4, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(out[..., 0, 3], ref[..., 0, 3] * 9 / 6, rtol=1e-5, atol=1e-6)


def test_partial_conv_without_padding_equals_plain_conv_everywhere():
    pconv, conv = _pair(padding=0, stride=2)
    x = torch.randn(2, 4, 11, 9)
    out, _ = pconv(x, torch.ones(2, 1, 11, 9))
    torch.testing.assert_close(out, conv(x), rtol=0, atol=1e-6)


def test_a_window_with_no_valid_pixel_outputs_zero_and_is_marked_invalid():
    pconv, _ = _pair()
    mask = torch.ones(1, 1, 10, 10)
    mask[..., 2:8, 2:8] = 0
    out, new_mask = pconv(torch.randn(1, 4, 10, 10), mask)
    assert torch.all(out[..., 3:7, 3:7] == 0)
    assert torch.all(new_mask[..., 3:7, 3:7] == 0)
    assert torch.all(new_mask[..., 2, 2:8] == 1)  # the hole shrinks by the kernel's reach
    assert torch.isfinite(out).all()


def test_pixels_under_a_zero_mask_do_not_change_the_encoder_output():
    cfg = ModelConfig(width=8, blocks=(1, 2, 1), input_width=64, input_height=48, hidden=8)
    enc = Encoder(cfg).eval()
    frame = torch.randn(2, 3, 48, 64)
    mask = torch.ones(2, 1, 48, 64)
    mask[:, :, 10:30, 5:40] = 0
    other = frame.clone()
    other[:, :, 10:30, 5:40] = torch.randn(2, 3, 20, 35) * 100
    with torch.no_grad():
        a = enc(frame, mask)
        b = enc(other, mask)
        c = enc(other, torch.ones_like(mask))
    assert torch.equal(a[0], b[0]) and torch.equal(a[1], b[1])
    assert not torch.allclose(a[0], c[0])  # the same pixels do matter when they are unmasked


def test_the_rgb_removal_operator_sees_the_masked_pixels_as_the_mean_colour():
    cfg = ModelConfig(width=8, blocks=(1, 1, 1), input_width=64, input_height=48, hidden=8, mask_mode="rgb")
    enc = Encoder(cfg).eval()
    frame = torch.randn(1, 3, 48, 64)
    mask = torch.ones(1, 1, 48, 64)
    mask[..., 8:24, 8:40] = 0
    zeroed = frame * mask
    with torch.no_grad():
        torch.testing.assert_close(enc(frame, mask)[0], enc(zeroed, torch.ones_like(mask))[0])
    assert F.mse_loss(frame, zeroed) > 0
