"""The CNN's convolution, computed as products of runs of three inputs, is the 3×1 Conv2d of
Fig. 5.4 on the (B, 1, 16, 1) input, flattened filter by filter."""

import torch

from marsecli.wrist.cnn import WristCnn


def test_the_forward_is_the_conv2d_of_fig_5_4():
    torch.manual_seed(3)
    model = WristCnn()
    model.mean.copy_(torch.randn(16))
    model.std.copy_(torch.rand(16) + 0.5)
    x = torch.randn(64, 16)
    z = ((x - model.mean) / model.std).reshape(-1, 1, 16, 1)
    expected = model.fc(torch.relu(model.conv(z)).flatten(1))
    torch.testing.assert_close(model(x), expected)
    assert model.parameters_count() == 313
