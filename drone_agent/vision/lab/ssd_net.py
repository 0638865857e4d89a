"""SSDLite with a MobileNetV2 backbone, one class, in plain PyTorch (training only).

MobileNetV2 inverted residual blocks (expansion 6, ReLU6, linear bottleneck)
at a width multiplier, heads on the stride-8, stride-16 and stride-32 maps
plus three extra layers (5, 3 and 2 at a 300 input), SSDLite's depthwise-
separable prediction heads. Outputs, concatenated over all anchors in the
order of :func:`drone_agent.vision.anchors.make_anchors`: ``scores`` (B, N)
as a logit of "H pad" and ``deltas`` (B, N, 6). Exported to ONNX by
``train.py``; the runtime runs the ONNX file with onnxruntime.
"""

from __future__ import annotations

import torch
from torch import nn

from drone_agent.vision.anchors import AnchorSpec


def _make_divisible(v: float, divisor: int = 8) -> int:
    return max(divisor, int(v + divisor / 2) // divisor * divisor)


def _conv_bn(
    cin: int, cout: int, k: int, stride: int = 1, groups: int = 1, act: bool = True
) -> nn.Sequential:
    layers: list[nn.Module] = [
        nn.Conv2d(cin, cout, k, stride, k // 2, groups=groups, bias=False),
        nn.BatchNorm2d(cout),
    ]
    if act:
        layers.append(nn.ReLU6(inplace=True))
    return nn.Sequential(*layers)


class InvertedResidual(nn.Module):
    def __init__(self, cin: int, cout: int, stride: int, expand: int) -> None:
        super().__init__()
        hidden = cin * expand
        layers: list[nn.Module] = []
        if expand != 1:
            layers.append(_conv_bn(cin, hidden, 1))
        layers += [
            _conv_bn(hidden, hidden, 3, stride, groups=hidden),
            _conv_bn(hidden, cout, 1, act=False),
        ]
        self.block = nn.Sequential(*layers)
        self.residual = stride == 1 and cin == cout

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.block(x)
        return x + y if self.residual else y


def _extra(cin: int, cout: int) -> nn.Sequential:
    """SSDLite extra layer: 1x1 reduce, depthwise 3x3 stride 2, 1x1 expand."""
    mid = cout // 2
    return nn.Sequential(
        _conv_bn(cin, mid, 1), _conv_bn(mid, mid, 3, 2, groups=mid), _conv_bn(mid, cout, 1)
    )


def _head(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(_conv_bn(cin, cin, 3, groups=cin), nn.Conv2d(cin, cout, 1))


class SSDLite(nn.Module):
    # (expansion, channels, repeats, stride) of MobileNetV2 after the stem
    SETTINGS = (
        (6, 24, 2, 1),
        (6, 32, 2, 2),
        (6, 64, 3, 2),
        (6, 96, 2, 1),
        (6, 160, 2, 2),
        (6, 320, 1, 1),
    )

    def __init__(self, width: float = 0.5, spec: AnchorSpec | None = None) -> None:
        super().__init__()
        self.spec = spec = spec or AnchorSpec()
        c = _make_divisible(32 * width)
        # A fast-downsampling stem (conv s2, then depthwise-separable s2) instead of MobileNetV2's
        # stride-2 stage at half resolution: the same stride-8/16/32 maps for ~40 % less training
        # time on a CPU, where the 150 x 150 activations dominate.
        stages: list[nn.Module] = [
            _conv_bn(3, c, 3, 2),
            nn.Sequential(
                _conv_bn(c, c, 3, 2, groups=c),
                _conv_bn(c, _make_divisible(16 * width), 1, act=False),
            ),
        ]
        c = _make_divisible(16 * width)
        self._taps: list[int] = []  # indices of the stages whose output feeds a head
        tap_channels: list[int] = []
        for t, ch, n, s in self.SETTINGS:
            cout = _make_divisible(ch * width)
            for i in range(n):
                stages.append(InvertedResidual(c, cout, s if i == 0 else 1, t))
                c = cout
            if ch in (32, 96):  # stride 8 and stride 16
                self._taps.append(len(stages) - 1)
                tap_channels.append(c)
        last = _make_divisible(1280 * width)
        stages.append(_conv_bn(c, last, 1))
        self._taps.append(len(stages) - 1)
        tap_channels.append(last)
        self.backbone = nn.ModuleList(stages)
        extra_channels = [_make_divisible(v * width) for v in (512, 256, 256)]
        self.extras = nn.ModuleList()
        cin = last
        for cout in extra_channels:
            self.extras.append(_extra(cin, cout))
            cin = cout
        k = spec.per_location
        self.cls_heads = nn.ModuleList(_head(ch, k) for ch in tap_channels + extra_channels)
        self.reg_heads = nn.ModuleList(_head(ch, k * 6) for ch in tap_channels + extra_channels)
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out")
                if m.bias is not None:
                    nn.init.zeros_(m.bias)
        for head in [
            *self.cls_heads,
            *self.reg_heads,
        ]:  # small outputs at the start (RetinaNet's init)
            nn.init.normal_(head[-1].weight, std=0.01)
        for head in self.cls_heads:  # and call everything background: the focal-loss prior
            nn.init.constant_(head[-1].bias, -4.6)  # type: ignore[index]

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        feats = []
        for i, stage in enumerate(self.backbone):
            x = stage(x)
            if i in self._taps:
                feats.append(x)
        for extra in self.extras:
            x = extra(x)
            feats.append(x)
        scores, deltas = [], []
        for f, ch, rh in zip(feats, self.cls_heads, self.reg_heads, strict=True):
            b = f.shape[0]
            scores.append(ch(f).permute(0, 2, 3, 1).reshape(b, -1))
            deltas.append(rh(f).permute(0, 2, 3, 1).reshape(b, -1, 6))
        return torch.cat(scores, 1), torch.cat(deltas, 1)
