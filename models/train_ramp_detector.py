#!/usr/bin/python3
"""Trains the camera's ramp detector and exports it to ONNX for OpenCV's dnn module.

    /usr/bin/python3 models/train_ramp_detector.py --train DIR --val DIR --out models/

DIR holds what mlm_ramp_dataset writes (images.u8, labels.jsonl, meta.json). Writes
    ramp_detector.onnx        the network (opset 11), input "image" 1x3x120x160 RGB in [0, 1],
                              output "raw" 1x5x15x20 (see leader/ramp_detector.hpp)
    ramp_detector_check.ppm   one validation input and
    ramp_detector_check.txt   PyTorch's output for it, which tests/ramp_detector_test.cpp
                              compares with OpenCV's
    ramp_detector_training.json  the settings, per-epoch losses and validation AP@0.5
The architecture and the loss are documented in models/ramp_detector.md. Uses PyTorch from
Debian (python3-torch), downloads nothing and starts from random weights (seeded).
"""

import argparse
import json
import math
import os
import sys
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

INPUT_W, INPUT_H, STRIDE = 160, 120, 8
GRID_W, GRID_H = INPUT_W // STRIDE, INPUT_H // STRIDE
IMAGE_SCALE = 2.0  # 320 x 240 camera pixels per input pixel


def conv_bn(cin, cout, stride=1, dilation=1):
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride, padding=dilation, dilation=dilation, bias=False),
        nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class RampNet(nn.Module):
    """Plain 3x3 convolutions down to stride 8, then dilated ones for a receptive field of the
    whole image, and a head of one centre score and four edge distances per cell."""

    def __init__(self, width=48):
        super().__init__()
        self.body = nn.Sequential(
            conv_bn(3, 16, 2),            # 80 x 60
            conv_bn(16, 24, 2),           # 40 x 30
            conv_bn(24, 24),
            conv_bn(24, width, 2),        # 20 x 15
            conv_bn(width, width),
            conv_bn(width, width, dilation=2),
            conv_bn(width, width, dilation=4),
            conv_bn(width, width, dilation=8),
            conv_bn(width, width))
        self.head = nn.Conv2d(width, 5, 1)
        nn.init.constant_(self.head.bias, 0.0)
        with torch.no_grad():
            self.head.bias[0] = -2.19  # a centre score of 0.1 at the start (CenterNet)

    def forward(self, x):
        return self.head(self.body(x))


def load_split(directory):
    meta = json.load(open(os.path.join(directory, 'meta.json')))
    if (meta['input_width'], meta['input_height']) != (INPUT_W, INPUT_H):
        sys.exit(f"{directory}: images are {meta['input_width']}x{meta['input_height']}, "
                 f"the network takes {INPUT_W}x{INPUT_H}")
    images = np.fromfile(os.path.join(directory, 'images.u8'), dtype=np.uint8)
    images = images.reshape(meta['frames'], INPUT_H, INPUT_W, 3)
    labels = [json.loads(line) for line in open(os.path.join(directory, 'labels.jsonl'))]
    # Boxes as continuous input-pixel rectangles [x0, y0, x1, y1) and their scored flag.
    boxes = [np.array([[b[0] / IMAGE_SCALE, b[1] / IMAGE_SCALE, (b[2] + 1) / IMAGE_SCALE,
                        (b[3] + 1) / IMAGE_SCALE, b[5]] for b in label['boxes']],
                      dtype=np.float32).reshape(-1, 5) for label in labels]
    return images, boxes


def targets(boxes):
    """Heatmap, regression targets and weights of one image (TTFNet-style): an elliptical
    gaussian per box (sigma = 0.54 * size / 6) peaking at 1 in the cell holding the centre;
    every cell inside the central 0.54 of a box regresses that box, weighted by the gaussian."""
    heat = np.zeros((GRID_H, GRID_W), np.float32)
    box_target = np.zeros((4, GRID_H, GRID_W), np.float32)
    weight = np.zeros((GRID_H, GRID_W), np.float32)
    gy, gx = np.mgrid[0:GRID_H, 0:GRID_W].astype(np.float32)
    centres_x, centres_y = (gx + 0.5) * STRIDE, (gy + 0.5) * STRIDE
    for x0, y0, x1, y1, _ in sorted(boxes.tolist(), key=lambda b: -(b[2] - b[0]) * (b[3] - b[1])):
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        w, h = (x1 - x0) / STRIDE, (y1 - y0) / STRIDE
        sx, sy = max(0.54 * w / 6, 0.3), max(0.54 * h / 6, 0.3)
        ix, iy = min(int(cx // STRIDE), GRID_W - 1), min(int(cy // STRIDE), GRID_H - 1)
        g = np.exp(-((gx - ix) ** 2) / (2 * sx * sx) - ((gy - iy) ** 2) / (2 * sy * sy))
        heat = np.maximum(heat, g)
        heat[iy, ix] = 1.0
        inside = ((np.abs(centres_x - cx) <= 0.27 * (x1 - x0) + STRIDE / 2) &
                  (np.abs(centres_y - cy) <= 0.27 * (y1 - y0) + STRIDE / 2))
        inside[iy, ix] = True
        # Smaller boxes (drawn later) win the cells they share with larger ones.
        box_target[:, inside] = np.array([x0, y0, x1, y1], np.float32)[:, None]
        weight[inside] = np.maximum(g[inside], 0.1)
    return heat, box_target, weight


def augmented_batch(images, boxes, idx, rng):
    """Images and targets of one batch, each image varied: mirrored with probability 0.5, with
    probability 0.5 zoomed into a random window 1-1.35x smaller (boxes clipped to it; a box
    left with under 40 % of its area is dropped), and brightness 0.7-1.3, contrast 0.7-1.3,
    channel gains 0.85-1.15 and gaussian noise of sigma 0-0.03."""
    n = len(idx)
    x = to_tensor(images[idx])
    batch_boxes = [boxes[i].copy() for i in idx]
    theta = torch.zeros(n, 2, 3)
    for k in range(n):
        b = batch_boxes[k]
        sx = 1.0
        if rng.random() < 0.5:
            sx = rng.uniform(1.0, 1.35)
        w, h = INPUT_W / sx, INPUT_H / sx
        x0, y0 = rng.uniform(0, INPUT_W - w), rng.uniform(0, INPUT_H - h)
        flip = rng.random() < 0.5
        # Output pixel u maps to input x0 + u / s (mirrored: x0 + (W - u) / s).
        theta[k, 0, 0] = (-1 if flip else 1) * w / INPUT_W
        theta[k, 0, 2] = (2 * x0 + w) / INPUT_W - 1
        theta[k, 1, 1] = h / INPUT_H
        theta[k, 1, 2] = (2 * y0 + h) / INPUT_H - 1
        if len(b):
            area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1]) * sx * sx
            nb = b.copy()
            nb[:, [0, 2]] = np.clip((b[:, [0, 2]] - x0) * sx, 0, INPUT_W)
            nb[:, [1, 3]] = np.clip((b[:, [1, 3]] - y0) * sx, 0, INPUT_H)
            if flip:
                nb[:, 0], nb[:, 2] = INPUT_W - nb[:, 2], INPUT_W - nb[:, 0]
            kept = (nb[:, 2] - nb[:, 0]) * (nb[:, 3] - nb[:, 1]) >= 0.4 * area
            batch_boxes[k] = nb[kept]
    grid = F.affine_grid(theta, (n, 3, INPUT_H, INPUT_W), align_corners=False)
    x = F.grid_sample(x, grid, mode='bilinear', padding_mode='border', align_corners=False)
    brightness = torch.from_numpy(rng.uniform(0.7, 1.3, (n, 1, 1, 1))).float()
    contrast = torch.from_numpy(rng.uniform(0.7, 1.3, (n, 1, 1, 1))).float()
    gains = torch.from_numpy(rng.uniform(0.85, 1.15, (n, 3, 1, 1))).float()
    sigma = torch.from_numpy(rng.uniform(0.0, 0.03, (n, 1, 1, 1))).float()
    mean = x.mean(dim=(1, 2, 3), keepdim=True)
    x = ((x - mean) * contrast + mean) * brightness * gains + torch.randn_like(x) * sigma
    t = [targets(b) for b in batch_boxes]
    return (x.clamp_(0, 1), torch.from_numpy(np.stack([a[0] for a in t])),
            torch.from_numpy(np.stack([a[1] for a in t])), torch.from_numpy(np.stack([a[2] for a in t])))


def decode_boxes(raw):
    """Predicted boxes [N, 4, H, W] from raw outputs, as leader/src/ramp_detector.cpp does."""
    gy, gx = torch.meshgrid(torch.arange(GRID_H), torch.arange(GRID_W), indexing='ij')
    cx, cy = (gx.float() + 0.5) * STRIDE, (gy.float() + 0.5) * STRIDE
    d = torch.exp(raw[:, 1:5].clamp(-6, 6)) * STRIDE
    return torch.stack([cx - d[:, 0], cy - d[:, 1], cx + d[:, 2], cy + d[:, 3]], 1)


def giou_loss(pred, target):
    """1 - GIoU of boxes [M, 4]."""
    ix0, iy0 = torch.max(pred[:, 0], target[:, 0]), torch.max(pred[:, 1], target[:, 1])
    ix1, iy1 = torch.min(pred[:, 2], target[:, 2]), torch.min(pred[:, 3], target[:, 3])
    inter = (ix1 - ix0).clamp(min=0) * (iy1 - iy0).clamp(min=0)
    area_p = (pred[:, 2] - pred[:, 0]) * (pred[:, 3] - pred[:, 1])
    area_t = (target[:, 2] - target[:, 0]) * (target[:, 3] - target[:, 1])
    union = area_p + area_t - inter
    ex0, ey0 = torch.min(pred[:, 0], target[:, 0]), torch.min(pred[:, 1], target[:, 1])
    ex1, ey1 = torch.max(pred[:, 2], target[:, 2]), torch.max(pred[:, 3], target[:, 3])
    enclosing = (ex1 - ex0) * (ey1 - ey0)
    iou = inter / union.clamp(min=1e-6)
    return 1 - (iou - (enclosing - union) / enclosing.clamp(min=1e-6))


def loss_of(raw, heat, box_target, weight):
    p = torch.sigmoid(raw[:, 0]).clamp(1e-4, 1 - 1e-4)
    pos = heat.eq(1).float()
    # CenterNet's penalty-reduced focal loss.
    focal = -(pos * (1 - p) ** 2 * torch.log(p) +
              (1 - pos) * (1 - heat) ** 4 * p ** 2 * torch.log(1 - p)).sum()
    focal = focal / pos.sum().clamp(min=1)
    mask = weight > 0
    if mask.any():
        pred = decode_boxes(raw).permute(0, 2, 3, 1)[mask]
        target = box_target.permute(0, 2, 3, 1)[mask]
        w = weight[mask]
        box = (giou_loss(pred, target) * w).sum() / w.sum()
    else:
        box = raw.sum() * 0
    return focal, box


def detections(raw, threshold=0.05, nms_iou=0.45, max_detections=20):
    """Per image: [K, 5] boxes (input pixels) and scores, as decodeDetections in C++."""
    score = torch.sigmoid(raw[:, 0])
    peak = score >= F.max_pool2d(score[:, None], 3, 1, 1)[:, 0]
    boxes = decode_boxes(raw)
    boxes[:, 0::2] = boxes[:, 0::2].clamp(0, INPUT_W)
    boxes[:, 1::2] = boxes[:, 1::2].clamp(0, INPUT_H)
    out = []
    for n in range(raw.shape[0]):
        keep = peak[n] & (score[n] >= threshold)
        b = boxes[n].permute(1, 2, 0)[keep]
        s = score[n][keep]
        order = torch.argsort(s, descending=True)
        kept = []
        for i in order.tolist():
            if len(kept) >= max_detections:
                break
            if all(iou(b[i], b[k]) <= nms_iou for k in kept):
                kept.append(i)
        out.append(torch.cat([b[kept], s[kept, None]], 1).numpy() if kept else np.zeros((0, 5)))
    return out


def iou(a, b):
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    if w <= 0 or h <= 0:
        return 0.0
    inter = float(w * h)
    return inter / (float((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1])) - inter)


def average_precision(all_detections, all_boxes):
    """VOC all-point AP@0.5 over scored boxes; detections on difficult boxes are ignored."""
    scored, positives = [], 0
    for dets, boxes in zip(all_detections, all_boxes):
        positives += int(boxes[:, 4].sum()) if len(boxes) else 0
        taken = [False] * len(boxes)
        for d in dets:
            best, best_iou = -1, 0.5
            for j, b in enumerate(boxes):
                o = iou(d, b)
                if not taken[j] and o >= best_iou:
                    best, best_iou = j, o
            if best < 0:
                scored.append((d[4], 0))
            else:
                taken[best] = True
                scored.append((d[4], 1 if boxes[best][4] else -1))
    scored = sorted((s for s in scored if s[1] >= 0), key=lambda s: -s[0])
    tp = np.cumsum([s[1] for s in scored])
    fp = np.cumsum([1 - s[1] for s in scored])
    if not scored or positives == 0:
        return 0.0
    precision = tp / np.maximum(tp + fp, 1)
    recall = tp / positives
    precision = np.maximum.accumulate(precision[::-1])[::-1]
    return float(np.sum(np.diff(np.concatenate([[0.0], recall])) * precision))


def to_tensor(images):
    return torch.from_numpy(images).permute(0, 3, 1, 2).float().div_(255.0)


def evaluate(model, images, boxes, batch=128):
    model.eval()
    dets = []
    with torch.no_grad():
        for i in range(0, len(images), batch):
            dets += detections(model(to_tensor(images[i:i + batch])))
    return average_precision(dets, boxes)


def write_check(model, image, out_dir):
    """One input as a binary PPM and PyTorch's raw output for it, for the OpenCV test."""
    with open(os.path.join(out_dir, 'ramp_detector_check.ppm'), 'wb') as f:
        f.write(f'P6\n{INPUT_W} {INPUT_H}\n255\n'.encode())
        f.write(np.ascontiguousarray(image).tobytes())
    model.eval()
    with torch.no_grad():
        raw = model(to_tensor(image[None]))[0].numpy()
    np.savetxt(os.path.join(out_dir, 'ramp_detector_check.txt'), raw.reshape(-1), fmt='%.7g')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--train', required=True)
    parser.add_argument('--val', required=True)
    parser.add_argument('--out', required=True)
    parser.add_argument('--epochs', type=int, default=14)
    parser.add_argument('--batch', type=int, default=32)
    parser.add_argument('--lr', type=float, default=3e-3)
    parser.add_argument('--width', type=int, default=64)
    parser.add_argument('--threads', type=int, default=os.cpu_count())
    parser.add_argument('--seed', type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)

    train_images, train_boxes = load_split(args.train)
    val_images, val_boxes = load_split(args.val)
    print(f'train: {len(train_images)} frames, val: {len(val_images)} frames', flush=True)
    model = RampNet(args.width)
    parameters = sum(p.numel() for p in model.parameters())
    optimizer = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    steps = args.epochs * math.ceil(len(train_images) / args.batch)
    scheduler = torch.optim.lr_scheduler.OneCycleLR(optimizer, args.lr, total_steps=steps,
                                                    pct_start=0.1)
    history, best_ap, best_state = [], -1.0, None
    start = time.time()
    for epoch in range(args.epochs):
        model.train()
        order = rng.permutation(len(train_images))
        totals = np.zeros(2)
        for i in range(0, len(order), args.batch):
            idx = order[i:i + args.batch]
            images, heat, box_target, weight = augmented_batch(train_images, train_boxes, idx, rng)
            focal, box = loss_of(model(images), heat, box_target, weight)
            loss = focal + 5.0 * box
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            scheduler.step()
            totals += [focal.item() * len(idx), box.item() * len(idx)]
        totals /= len(order)
        ap = evaluate(model, val_images, val_boxes) if epoch % 3 == 2 or epoch == args.epochs - 1 else None
        if ap is not None and ap > best_ap:
            best_ap, best_state = ap, {k: v.clone() for k, v in model.state_dict().items()}
        history.append({'epoch': epoch + 1, 'focal': round(totals[0], 4), 'giou': round(totals[1], 4),
                        'val_ap50': None if ap is None else round(ap, 4),
                        'elapsed_s': round(time.time() - start, 1)})
        print(json.dumps(history[-1]), flush=True)

    model.load_state_dict(best_state)
    model.eval()
    os.makedirs(args.out, exist_ok=True)
    onnx_path = os.path.join(args.out, 'ramp_detector.onnx')
    torch.onnx.export(model, torch.zeros(1, 3, INPUT_H, INPUT_W), onnx_path, opset_version=11,
                      input_names=['image'], output_names=['raw'], do_constant_folding=True)
    import onnx
    onnx.checker.check_model(onnx.load(onnx_path))
    write_check(model, val_images[0], args.out)
    summary = {
        'train_frames': len(train_images), 'val_frames': len(val_images),
        'architecture': f'RampNet(width={args.width})', 'parameters': parameters,
        'epochs': args.epochs, 'batch': args.batch, 'lr': args.lr, 'optimizer': 'AdamW, one-cycle',
        'threads': args.threads, 'seed': args.seed, 'best_val_ap50': round(best_ap, 4),
        'training_s': round(time.time() - start, 1), 'history': history,
    }
    json.dump(summary, open(os.path.join(args.out, 'ramp_detector_training.json'), 'w'), indent=1)
    print(f'{onnx_path}: {parameters} parameters, {os.path.getsize(onnx_path)} bytes, '
          f'best validation AP@0.5 {best_ap:.4f}', flush=True)


if __name__ == '__main__':
    main()
