#!/usr/bin/python3
"""Writes the TorchScript fixtures of test_dat_image_encoder and
test_dat_torchscript_agent (run with /usr/bin/python3, which has torch).

usage: make_torchscript_fixtures.py encoder|agent OUTDIR

encoder: encoder.pt (conv 3->4, 3x3 stride 2, ReLU, adaptive average pooling
         to 2 x 2: a "4 x 2 x 2" encoder), wrong_shape.pt (5 channels) and
         expected.txt: the 16 features of the test image below, computed with
         the input contract of image_encoder.h (bilinear resize to 224,
         ImageNet normalisation).
agent:   probe.pt (its 6 "logits" echo its inputs, see below) and
         two_steps.pt (MoveAhead, MoveAhead, then Done; reset() restarts it).
"""
import sys

import torch
import torch.nn.functional as F


def test_image(width, height):
    """uint8 [H, W, 3]: pixel (x, y) channel c = (7x + 13y + 50c) mod 256."""
    x = torch.arange(width).view(1, width, 1)
    y = torch.arange(height).view(height, 1, 1)
    c = torch.arange(3).view(1, 1, 3)
    return ((7 * x + 13 * y + 50 * c) % 256).to(torch.uint8)


class Encoder(torch.nn.Module):
    def __init__(self, channels):
        super().__init__()
        torch.manual_seed(3)
        self.conv = torch.nn.Conv2d(3, channels, 3, stride=2)

    def forward(self, x):
        return F.adaptive_avg_pool2d(F.relu(self.conv(x)), 2)


def write_encoder(out):
    enc = Encoder(4).eval()
    torch.jit.script(enc).save(out + "/encoder.pt")
    torch.jit.script(Encoder(5)).save(out + "/wrong_shape.pt")
    image = test_image(40, 30).permute(2, 0, 1).float().div(255).unsqueeze(0)
    x = F.interpolate(image, size=(224, 224), mode="bilinear", align_corners=False)
    mean = torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1)
    std = torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)
    with torch.no_grad():
        y = enc((x - mean) / std).flatten()
    with open(out + "/expected.txt", "w") as f:
        f.write("\n".join("%.9g" % v for v in y.tolist()) + "\n")


class Probe(torch.nn.Module):
    """logits = [R(row 0, col 1) + 10 B(row H-1, col 0),
                 x0 + 10 y1 + 100 confidence + 1000 present   (of the target's row),
                 pose x + 100 pose z,
                 rotation + 1000 horizon,
                 previous_action + 100 target,
                 steps since reset + 10 H + 10000 W + 1e6 (sum of absent rows != 0)]"""

    def __init__(self):
        super().__init__()
        self.steps = 0

    @torch.jit.export
    def reset(self):
        self.steps = 0

    def forward(self, rgb, detections, target, pose, previous_action):
        self.steps += 1
        t = int(target[0])
        row = detections[t]
        absent = detections[:, 5] == 0
        leak = float(bool(detections[absent].abs().sum() != 0))
        h = rgb.shape[2]
        w = rgb.shape[3]
        return torch.stack([
            rgb[0, 0, 0, 1] + 10 * rgb[0, 2, h - 1, 0],
            row[0] + 10 * row[3] + 100 * row[4] + 1000 * row[5],
            pose[0] + 100 * pose[1],
            pose[2] + 1000 * pose[3],
            (previous_action[0] + 100 * target[0]).float(),
            torch.tensor(float(self.steps + 10 * h + 10000 * w) + 1e6 * leak),
        ])


class TwoSteps(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.steps = 0

    @torch.jit.export
    def reset(self):
        self.steps = 0

    def forward(self, rgb, detections, target, pose, previous_action):
        self.steps += 1
        logits = torch.zeros(1, 6)
        logits[0, 0 if self.steps <= 2 else 5] = 1.0
        return logits


def write_agents(out):
    torch.jit.script(Probe()).save(out + "/probe.pt")
    torch.jit.script(TwoSteps()).save(out + "/two_steps.pt")


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("encoder", "agent"):
        sys.exit(__doc__)
    (write_encoder if sys.argv[1] == "encoder" else write_agents)(sys.argv[2])
