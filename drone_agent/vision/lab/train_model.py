"""What the SSD's training does to the network: its loss, the hard frames, the ONNX start.

The focal loss on the class, the epoch order that draws hard frames more often, and
continuing from an exported ONNX model (its batch norms folded into the convolutions,
then out of the graph while training and back for the export).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F  # noqa: N812


def focal_loss(
    logits: torch.Tensor,
    labels: torch.Tensor,
    alpha: float = 0.25,
    gamma: float = 2.0,
    per_frame: bool = False,
) -> torch.Tensor:
    valid = labels >= 0
    y = (labels == 1).float()
    p = torch.sigmoid(logits)
    ce = F.binary_cross_entropy_with_logits(logits, y, reduction="none")
    pt = p * y + (1 - p) * (1 - y)
    w = (alpha * y + (1 - alpha) * (1 - y)) * (1 - pt).pow(gamma)
    loss = w * ce * valid.float()
    return loss.sum(-1) if per_frame else loss.sum()


def hard_frame_order(
    frame_loss: torch.Tensor, cap: float, generator: torch.Generator
) -> torch.Tensor:
    """An epoch's frames, drawn with replacement in proportion to their last loss.

    The weight is the loss over the mean, between a quarter and ``cap``: an easy frame is
    still seen now and then, and a frame whose pad cannot be learnt (a sliver at the rim)
    cannot take the epoch over.
    """
    weights = (frame_loss / frame_loss.mean()).clamp(0.25, cap)
    return torch.multinomial(weights, len(frame_loss), replacement=True, generator=generator)


def load_onnx_weights(model: torch.nn.Module, path: str, example: torch.Tensor) -> None:
    """Start from an exported model: its convolutions carry the batch norms folded in.

    Convolutions and linear layers are matched in execution order on ``example``; each batch
    norm becomes the identity plus the folded bias (``fold_frozen_norms`` then moves it into
    the convolution).
    """
    import onnx
    from onnx import numpy_helper

    graph = onnx.load(path).graph
    weights = {i.name: numpy_helper.to_array(i) for i in graph.initializer}
    nodes = [n for n in graph.node if n.op_type in ("Conv", "Gemm")]
    order: list[torch.nn.Conv2d | torch.nn.Linear] = []
    hooks = [
        m.register_forward_hook(lambda mod, _i, _o: order.append(mod))
        for m in model.modules()
        if isinstance(m, torch.nn.Conv2d | torch.nn.Linear)
    ]
    model.eval()
    with torch.no_grad():
        model(example)
    for h in hooks:
        h.remove()
    kinds = [isinstance(m, torch.nn.Linear) for m in order]
    if kinds != [n.op_type == "Gemm" for n in nodes]:
        raise ValueError(
            f"{path} does not match this architecture ({len(nodes)} vs {len(order)} layers)"
        )
    norm_after = {}
    for seq in model.modules():
        if isinstance(seq, torch.nn.Sequential):
            mods = list(seq)
            for a, b in zip(mods, mods[1:], strict=False):
                if isinstance(a, torch.nn.Conv2d) and isinstance(b, torch.nn.BatchNorm2d):
                    norm_after[a] = b
    with torch.no_grad():
        for conv, node in zip(order, nodes, strict=True):
            conv.weight.copy_(torch.tensor(weights[node.input[1]]))  # Gemm: transB=1, as torch
            bias = torch.tensor(weights[node.input[2]])
            if conv.bias is not None:
                conv.bias.copy_(bias)
            else:
                bn = norm_after[conv]
                assert bn.running_mean is not None and bn.running_var is not None
                bn.weight.fill_(1.0)
                bn.bias.copy_(bias)
                bn.running_mean.zero_()
                bn.running_var.fill_(1.0 - bn.eps)


FoldedNorm = tuple[torch.nn.Sequential, int]


def fold_frozen_norms(model: torch.nn.Module) -> list[FoldedNorm]:
    """Give each convolution its batch norm's bias and take the norm out of the graph.

    After ``load_onnx_weights`` a norm is the identity plus a bias, frozen; even so it cost a
    memory pass forward and backward, a quarter of a training step on a CPU. Returns where the
    norms were, for ``restore_norms``.
    """
    folded: list[FoldedNorm] = []
    for seq in model.modules():
        if not isinstance(seq, torch.nn.Sequential):
            continue
        for i in range(len(seq) - 1):
            conv, bn = seq[i], seq[i + 1]
            if isinstance(conv, torch.nn.Conv2d) and isinstance(bn, torch.nn.BatchNorm2d):
                assert bn.running_mean is not None and bn.running_var is not None
                scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                with torch.no_grad():
                    conv.weight.mul_(scale.view(-1, 1, 1, 1))
                    bias = bn.bias - bn.running_mean * scale
                conv.bias = torch.nn.Parameter(bias.detach().clone())
                seq[i + 1] = torch.nn.Identity()
                folded.append((seq, i))
    return folded


def restore_norms(folded: list[FoldedNorm]) -> None:
    """Put the folded norms back as the identity plus the convolution's bias: the checkpoint
    and the export keep the architecture's layout (``--init`` of a ``.pt`` loads it)."""
    for seq, i in folded:
        conv = seq[i]
        assert isinstance(conv, torch.nn.Conv2d) and conv.bias is not None
        bn = torch.nn.BatchNorm2d(conv.out_channels).to(conv.weight.device)
        assert bn.running_var is not None
        with torch.no_grad():
            bn.bias.copy_(conv.bias)
            bn.running_var.fill_(1.0 - bn.eps)
        bn.eval()
        conv.bias = None
        seq[i + 1] = bn
