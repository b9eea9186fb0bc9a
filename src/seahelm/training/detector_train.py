"""Training of the boat detector (PyTorch, the optional ``train`` extra) and its ONNX export.

Model: a small single-stage, anchor-free grid detector in the YOLO family. Conv-BN-SiLU stages
down to stride 32, a top-down path (nearest upsampling + lateral 1x1 convs, FPN-lite) back to
stride 8, and one head per stride-8 cell: objectness logit, centre offset (2.5 cells at most,
tanh) and log width/height (in cells). Training input: the whole 640x360 BGR frame
letterboxed to ``INPUT_W x TRAIN_INPUT_H`` (scale 0.75, padding at the bottom), RGB, /255. The
network is fully convolutional: it is exported for the run-time input ``INPUT_W x INPUT_H``,
the frame's searched rows (:func:`~seahelm.perception.detector.searched_rows`), at the same
scale.

Assignment: a cell is positive for a labelled box when its centre lies inside the box and within
2.5 cells of the box centre, or when it is the cell that holds the box centre (tiny boxes); a
cell claimed by several boxes takes the smallest. Cells inside *ignore* boxes are left out of the
objectness loss. Loss: GIoU on the positives (weight 5) + BCE objectness against the IoU of the
predicted box (IoU-aware, YOLOv5 style).

Training: fixed torch/numpy seeds, ``torch.set_num_threads(2)``, deterministic algorithms, AdamW,
cosine schedule with a short warm-up, light augmentation (horizontal flip, scale
jitter with translation, brightness/contrast/colour gains). Varied training (the default;
``varied=False`` is the committed model's recipe) renders its frames under the training
conditions too (:func:`~seahelm.training.detector_conditions.varied_sample`) and jitters half
the frames' light as a whole: brightness 0.3-1.3 (not about the mean), per-channel gains
0.75-1.25 and gamma 0.7-1.5. The export wraps the decoding: the
ONNX graph ``boat_detector`` maps ``images`` (1, 3, INPUT_H, INPUT_W) float32 to ``boxes``
(1, N, 5) = [x1, y1, x2, y2, score] in input pixels, N = the number of grid cells; the run-time
:class:`seahelm.perception.detector.OnnxDetector` un-letterboxes and runs NMS.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
from torch import nn
from torch.nn import functional as F  # noqa: N812

from seahelm.perception.detector import INPUT_H, INPUT_W, letterbox
from seahelm.training.detector_conditions import varied_sample
from seahelm.training.detector_data import make_sample, train_seeds

__all__ = ["TRAIN_INPUT_H", "BoatNet", "export_onnx", "train"]

TRAIN_INPUT_H = 288  # the whole 640x360 frame at the run-time scale 0.75, padded below

STRIDE = 8
_CENTRE_RADIUS = 2.5
_MAX_OFFSET = 2.5


def _cbs(c_in: int, c_out: int, stride: int = 1, k: int = 3) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, k, stride, k // 2, bias=False),
        nn.BatchNorm2d(c_out),
        nn.SiLU(inplace=True),
    )


class BoatNet(nn.Module):
    """Backbone to stride 32, top-down fusion to stride 8, one 5-channel head per cell."""

    def __init__(self, widths: tuple[int, ...] = (16, 24, 48, 64, 96)) -> None:
        super().__init__()
        c1, c2, c3, c4, c5 = widths
        self.s4 = nn.Sequential(_cbs(3, c1, 2), _cbs(c1, c2, 2), _cbs(c2, c2))
        self.s8 = nn.Sequential(_cbs(c2, c3, 2), _cbs(c3, c3))
        self.s16 = nn.Sequential(_cbs(c3, c4, 2), _cbs(c4, c4))
        self.s32 = nn.Sequential(_cbs(c4, c5, 2), _cbs(c5, c5), _cbs(c5, c5))
        self.lat16 = _cbs(c5, c4, k=1)
        self.fuse16 = _cbs(c4, c4)
        self.lat8 = _cbs(c4, c3, k=1)
        self.fuse8 = nn.Sequential(_cbs(c3, c3), _cbs(c3, c3))
        self.head = nn.Conv2d(c3, 5, 1)
        bias = self.head.bias
        assert bias is not None
        with torch.no_grad():
            bias.zero_()
            bias[0] = -4.0  # objectness prior ~1.8 %

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Raw head (B, 5, H/8, W/8): objectness logit, offset x, y (raw), log w, h (raw)."""
        f8 = self.s8(self.s4(x))
        f16 = self.s16(f8)
        f32 = self.s32(f16)
        p16 = self.fuse16(f16 + F.interpolate(self.lat16(f32), scale_factor=2.0, mode="nearest"))
        p8 = self.fuse8(f8 + F.interpolate(self.lat8(p16), scale_factor=2.0, mode="nearest"))
        return self.head(p8)


def _grid(h: int, w: int) -> tuple[torch.Tensor, torch.Tensor]:
    gy, gx = torch.meshgrid(torch.arange(h, dtype=torch.float32),
                            torch.arange(w, dtype=torch.float32), indexing="ij")  # fmt: skip
    return gx, gy


def decode(raw: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Raw head -> (logits (B, H, W), boxes (B, H, W, 4) x1 y1 x2 y2 in input pixels)."""
    _, _, h, w = raw.shape
    gx, gy = _grid(h, w)
    cx = (gx + 0.5 + _MAX_OFFSET * torch.tanh(raw[:, 1])) * STRIDE
    cy = (gy + 0.5 + _MAX_OFFSET * torch.tanh(raw[:, 2])) * STRIDE
    bw = torch.exp(raw[:, 3].clamp(-6.0, 6.0)) * STRIDE
    bh = torch.exp(raw[:, 4].clamp(-6.0, 6.0)) * STRIDE
    boxes = torch.stack([cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2], dim=-1)
    return raw[:, 0], boxes


class _Export(nn.Module):
    def __init__(self, net: BoatNet) -> None:
        super().__init__()
        self.net = net

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        logits, boxes = decode(self.net(x))
        out = torch.cat([boxes, torch.sigmoid(logits)[..., None]], dim=-1)
        return out.reshape(out.shape[0], -1, 5)


def _giou(a: torch.Tensor, b: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """IoU and GIoU of matching rows of xyxy boxes (n, 4)."""
    iw = (torch.minimum(a[:, 2], b[:, 2]) - torch.maximum(a[:, 0], b[:, 0])).clamp(min=0)
    ih = (torch.minimum(a[:, 3], b[:, 3]) - torch.maximum(a[:, 1], b[:, 1])).clamp(min=0)
    inter = iw * ih
    area_a = (a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1])
    area_b = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    union = area_a + area_b - inter + 1e-7
    iou = inter / union
    cw = torch.maximum(a[:, 2], b[:, 2]) - torch.minimum(a[:, 0], b[:, 0])
    ch = torch.maximum(a[:, 3], b[:, 3]) - torch.minimum(a[:, 1], b[:, 1])
    hull = cw * ch + 1e-7
    return iou, iou - (hull - union) / hull


def _targets(
    boxes: list[np.ndarray], ignores: list[np.ndarray], h: int, w: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per cell: assigned box (B, H, W, 4), positive mask (B, H, W), objectness weight."""
    n = len(boxes)
    tbox = np.zeros((n, h, w, 4), np.float32)
    pos = np.zeros((n, h, w), bool)
    weight = np.ones((n, h, w), np.float32)
    xs = (np.arange(w) + 0.5) * STRIDE
    ys = (np.arange(h) + 0.5) * STRIDE
    for b in range(n):
        for ig in ignores[b]:
            half = STRIDE / 2
            in_x = (xs[None, :] >= ig[0] - half) & (xs[None, :] <= ig[2] + half)
            inside = in_x & (ys[:, None] >= ig[1] - half) & (ys[:, None] <= ig[3] + half)
            weight[b][inside] = 0.0
        best = np.full((h, w), np.inf)
        for g in boxes[b]:
            cx, cy = (g[0] + g[2]) / 2, (g[1] + g[3]) / 2
            r = _CENTRE_RADIUS * STRIDE
            m = ((xs[None, :] >= g[0]) & (xs[None, :] <= g[2]) & (ys[:, None] >= g[1])
                 & (ys[:, None] <= g[3]) & (np.abs(xs[None, :] - cx) <= r)
                 & (np.abs(ys[:, None] - cy) <= r))  # fmt: skip
            i = min(max(int(cy // STRIDE), 0), h - 1)
            j = min(max(int(cx // STRIDE), 0), w - 1)
            m[i, j] = True
            area = (g[2] - g[0]) * (g[3] - g[1])
            m &= area < best
            best[m] = area
            tbox[b][m] = g
            pos[b] |= m
        weight[b][pos[b]] = 1.0
    return tbox, pos, weight


def _augment(
    img: np.ndarray, boxes: np.ndarray, ignore: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flip, scale jitter (0.8-1.25) with translation, on the letterboxed input image."""
    h, w = img.shape[:2]
    f = float(np.exp(rng.uniform(math.log(0.8), math.log(1.25))))
    cx, cy = rng.uniform(0, w), rng.uniform(0.3 * h, 0.6 * h)
    # pixel-centre coordinates (box edges at -0.5, w - 0.5): x' = f x + t, the same map as cv2
    a = np.array([[f, 0.0, cx - f * cx], [0.0, f, cy - f * cy]])
    if rng.random() < 0.5:  # horizontal flip: x' = (w - 1) - x
        a[0] = [-f, 0.0, (w - 1) - a[0, 2]]
    out = cv2.warpAffine(img, a, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

    def tf(bx: np.ndarray) -> np.ndarray:
        if len(bx) == 0:
            return bx.reshape(0, 4)
        x = np.sort(a[0, 0] * bx[:, [0, 2]] + a[0, 2], axis=1).clip(-0.5, w - 0.5)
        y = (a[1, 1] * bx[:, [1, 3]] + a[1, 2]).clip(-0.5, h - 0.5)
        return np.stack([x[:, 0], y[:, 0], x[:, 1], y[:, 1]], 1)

    nb, ni = tf(boxes), tf(ignore)
    ok = ((nb[:, 2] - nb[:, 0]) >= 1.0) & ((nb[:, 3] - nb[:, 1]) >= 1.5)
    return out, nb[ok], np.concatenate([ni, nb[~ok]])


def _letterboxed(seed: int, varied: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    smp = varied_sample(seed) if varied else make_sample(seed)
    im, scale = letterbox(smp.image, INPUT_W, TRAIN_INPUT_H)
    b = ((smp.boxes + 0.5) * scale - 0.5).astype(np.float32)
    return im, b, ((smp.ignore + 0.5) * scale - 0.5).astype(np.float32)


def _prepare(
    n_images: int, processes: int = 2, varied: bool = False
) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray]]:
    """Render training seeds 0 .. n-1, letterboxed to the network input (boxes scaled)."""
    from functools import partial

    seeds = list(train_seeds(n_images))
    one = partial(_letterboxed, varied=varied)
    if processes > 1:
        import multiprocessing as mp

        with mp.get_context("fork").Pool(processes) as pool:
            rows = pool.map(one, seeds, chunksize=32)
    else:
        rows = [one(s) for s in seeds]
    imgs = (
        np.stack([r[0] for r in rows])
        if rows
        else np.zeros((0, TRAIN_INPUT_H, INPUT_W, 3), np.uint8)
    )
    return imgs, [r[1] for r in rows], [r[2] for r in rows]


def export_onnx(net: BoatNet, out_path: str | Path) -> int:
    """Export ``net`` with its decoding to ONNX (opset 17, fixed input); return the file size."""
    net.eval()
    dummy = torch.zeros(1, 3, INPUT_H, INPUT_W)
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    torch.onnx.export(
        _Export(net), (dummy,), str(out_path), opset_version=17, input_names=["images"],
        output_names=["boxes"], dynamo=False,
    )  # fmt: skip
    return out_path.stat().st_size


def _lr_at(step: int, lr: float, warm: int, total: int) -> float:
    """The learning rate at ``step``: a linear warm-up over ``warm`` steps, then cosine decay."""
    if step < warm:
        return lr * (step + 1) / warm
    return lr * (0.02 + 0.98 * 0.5 * (1 + math.cos(math.pi * (step - warm) / (total - warm))))


def _batch(
    imgs: np.ndarray,
    boxes: list[np.ndarray],
    ignores: list[np.ndarray],
    idx: np.ndarray,
    rng: np.random.Generator,
    hg: int,
    wg: int,
    varied: bool = False,
) -> tuple[Any, Any, Any, Any]:
    """One augmented batch (images scaled to [0, 1], RGB, NCHW) and its grid targets; with
    ``varied``, half its frames' light jittered as a whole (module docstring)."""
    bi, bb, bg = [], [], []
    for k in idx:
        im, b, g = _augment(imgs[k], boxes[k], ignores[k], rng)
        bi.append(im)
        bb.append(b)
        bg.append(g)
    x = torch.from_numpy(np.stack(bi)[..., ::-1].copy()).permute(0, 3, 1, 2).float()
    gain = torch.from_numpy(rng.uniform(0.65, 1.35, (len(idx), 1, 1, 1))).float()
    col = torch.from_numpy(rng.uniform(0.9, 1.1, (len(idx), 3, 1, 1))).float()
    off = torch.from_numpy(rng.uniform(-25, 25, (len(idx), 1, 1, 1))).float()
    mean = x.mean(dim=(1, 2, 3), keepdim=True)
    x = ((x - mean) * gain * col + mean + off).clamp(0, 255) / 255.0
    if varied:
        n = len(idx)
        whole = torch.from_numpy(rng.random((n, 1, 1, 1)) < 0.5)
        bright = torch.from_numpy(np.exp(rng.uniform(np.log(0.3), np.log(1.3), (n, 1, 1, 1))))
        cast = torch.from_numpy(rng.uniform(0.75, 1.25, (n, 3, 1, 1)))
        gamma = torch.from_numpy(np.exp(rng.uniform(np.log(0.7), np.log(1.5), (n, 1, 1, 1))))
        lit = ((x * bright * cast).clamp(0.0, 1.0) ** gamma).float()
        x = torch.where(whole, lit, x)
    tbox, pos, weight = (torch.from_numpy(a) for a in _targets(bb, bg, hg, wg))
    return x, tbox, pos, weight


def _loss(net: BoatNet, x: Any, tbox: Any, pos: Any, weight: Any) -> tuple[Any, Any, Any]:
    """The training loss (5 GIoU + objectness), the GIoU loss and the IoUs of the positives."""
    raw = net(x)
    logits, pbox = decode(raw)
    npos = max(int(pos.sum()), 1)
    if pos.any():
        iou, giou = _giou(pbox[pos], tbox[pos])
        l_box = (1.0 - giou).sum() / npos
    else:
        iou = torch.zeros(0)
        l_box = raw.sum() * 0.0
    tobj = torch.zeros_like(logits)
    tobj[pos] = iou.detach().clamp(0.0, 1.0)
    l_obj = (F.binary_cross_entropy_with_logits(logits, tobj, reduction="none")
             * weight).sum() / npos  # fmt: skip
    loss = 5.0 * l_box + l_obj
    return loss, l_box, iou


def _step(net: BoatNet, opt: Any, batch: tuple[Any, Any, Any, Any], lr_now: float) -> list[float]:
    """One optimiser step at learning rate ``lr_now``: [loss, GIoU loss, mean IoU] of the batch."""
    for g_ in opt.param_groups:
        g_["lr"] = lr_now
    loss, l_box, iou = _loss(net, *batch)
    opt.zero_grad(set_to_none=True)
    loss.backward()
    nn.utils.clip_grad_norm_(net.parameters(), 10.0)
    opt.step()
    return [loss.item(), l_box.item(), iou.mean().item() if len(iou) else 0.0]


def train(
    out_path: str | Path,
    seed: int = 0,
    train_images: int = 3000,
    epochs: int = 40,
    batch_size: int = 32,
    lr: float = 3e-3,
    weight_decay: float = 5e-4,
    threads: int = 2,
    log: Any = print,
    varied: bool = True,
) -> dict[str, float]:
    """Train BoatNet on training seeds ``0 .. train_images - 1`` and export it to ``out_path``.

    ``seed`` fixes the weight initialisation, the batch order and the augmentation; ``varied``:
    varied training (module docstring), else the committed model's recipe. Returns figures:
    parameter count, file size, final losses, data and training time in seconds."""
    torch.set_num_threads(threads)
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    imgs, boxes, ignores = _prepare(train_images, max(threads, 2), varied)
    t_data = time.perf_counter() - t0
    log(f"rendered {train_images} training images in {t_data:.0f} s")
    net = BoatNet()
    n_params = sum(p.numel() for p in net.parameters())
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=weight_decay)
    steps_per_epoch = train_images // batch_size
    total = steps_per_epoch * epochs
    warm = min(300, total // 10)

    hg, wg = TRAIN_INPUT_H // STRIDE, INPUT_W // STRIDE
    step, t1 = 0, time.perf_counter()
    figures: dict[str, float] = {}
    for epoch in range(epochs):
        net.train()
        order = rng.permutation(train_images)
        sums = np.zeros(3)
        for it in range(steps_per_epoch):
            idx = order[it * batch_size : (it + 1) * batch_size]
            batch = _batch(imgs, boxes, ignores, idx, rng, hg, wg, varied)
            sums += _step(net, opt, batch, _lr_at(step, lr, warm, total))
            step += 1
        sums /= max(steps_per_epoch, 1)
        lr_now = _lr_at(step - 1, lr, warm, total)
        log(
            f"epoch {epoch + 1}/{epochs} loss {sums[0]:.3f} giou-loss {sums[1]:.3f} "
            f"iou {sums[2]:.3f} lr {lr_now:.2e} {time.perf_counter() - t1:.0f} s"
        )
        figures = {"loss": float(sums[0]), "box_loss": float(sums[1]), "train_iou": float(sums[2])}
    t_train = time.perf_counter() - t1
    size = export_onnx(net, out_path)
    figures.update(
        params=float(n_params), file_bytes=float(size), data_s=t_data, train_s=t_train,
        seed=float(seed), train_images=float(train_images), epochs=float(epochs),
        varied=float(varied),
    )  # fmt: skip
    log(f"exported {out_path} ({size / 1e6:.2f} MB, {n_params} parameters)")
    return figures
