#!/usr/bin/python3
"""Test fixtures for tools/offline/compute_features.py: random ResNet18 weights
(torchvision parameter names) and a TorchScript box-feature module whose
output is known (feature j of a box = x0 + y0 + x1 + y1 + j).

usage: offline_feature_fixtures.py TOOLS_OFFLINE_DIR WEIGHTS.pth MODEL.pt
"""
import sys

import torch

sys.path.insert(0, sys.argv[1])
import compute_features  # noqa: E402


class BoxFeatures(torch.nn.Module):
    def forward(self, image: torch.Tensor, boxes: torch.Tensor) -> torch.Tensor:
        index = torch.arange(256, dtype=torch.float32)
        return boxes.sum(1, keepdim=True) + index[None, :] + 0.0 * image.mean()


torch.manual_seed(0)
torch.save(compute_features.ResNet18Trunk().state_dict(), sys.argv[2])
torch.jit.script(BoxFeatures()).save(sys.argv[3])
