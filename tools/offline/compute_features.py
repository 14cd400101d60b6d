#!/usr/bin/python3
"""Fill in the network features of a `datnav export-offline` folder that datnav
cannot compute itself (it ships no ResNet18 or DETR weights), from each
scene's images.hdf5 and the user's own weights. Runs with Debian's
python3-torch and python3-h5py (torchvision is used when installed, else the
ResNet18 below, whose parameter names match torchvision's state dicts).

  compute_features.py resnet18 EXPORT_DIR --weights resnet18.pth
      writes FloorPlanN/resnet18_featuremap.hdf5: per state key a float32
      [1, 512, 7, 7] map (the ResNet18 trunk without pooling and fc, with the
      batch axis the original files and the DAT code's reader have) of the
      image resized to 224 x 224 and normalised with the ImageNet mean and std.

  compute_features.py detr EXPORT_DIR --model box_features.pt
      fills columns 0..255 of FloorPlanN/detr_features_22cls.hdf5 (datnav
      writes them as zeros; scores, labels and boxes are datnav's detector's)
      with a TorchScript module the user brings: forward(image, boxes) with
      image float [1, 3, H, W] (RGB in [0, 1], ImageNet-normalised, the
      images.hdf5 size) and boxes float [K, 4] (x0, y0, x1, y1 pixels) returns
      float [K, 256], e.g. a DETR decoder's query features matched to the boxes.

Options: --device cpu|cuda, --scenes FloorPlan1,FloorPlan2 (default: all),
--max-states N (only the first N states of each scene, for a quick check).
"""
import argparse
import os
import sys

import h5py
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

MEAN = torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1)
STD = torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)


class BasicBlock(nn.Module):
    def __init__(self, inputs, outputs, stride):
        super().__init__()
        self.conv1 = nn.Conv2d(inputs, outputs, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(outputs)
        self.conv2 = nn.Conv2d(outputs, outputs, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(outputs)
        self.downsample = None
        if stride != 1 or inputs != outputs:
            self.downsample = nn.Sequential(nn.Conv2d(inputs, outputs, 1, stride, bias=False),
                                            nn.BatchNorm2d(outputs))

    def forward(self, x):
        shortcut = x if self.downsample is None else self.downsample(x)
        y = F.relu(self.bn1(self.conv1(x)))
        return F.relu(self.bn2(self.conv2(y)) + shortcut)


class ResNet18Trunk(nn.Module):
    """ResNet18 up to layer4 (what resnet18_featuremap.hdf5 holds)."""

    def __init__(self):
        super().__init__()
        self.conv1 = nn.Conv2d(3, 64, 7, 2, 3, bias=False)
        self.bn1 = nn.BatchNorm2d(64)
        widths = [(64, 64, 1), (64, 128, 2), (128, 256, 2), (256, 512, 2)]
        for i, (a, b, stride) in enumerate(widths, 1):
            setattr(self, "layer%d" % i, nn.Sequential(BasicBlock(a, b, stride), BasicBlock(b, b, 1)))

    def forward(self, x):
        x = F.max_pool2d(F.relu(self.bn1(self.conv1(x))), 3, 2, 1)
        return self.layer4(self.layer3(self.layer2(self.layer1(x))))


def load_resnet18(weights):
    state = torch.load(weights, map_location="cpu")
    if isinstance(state, dict) and "state_dict" in state:
        state = state["state_dict"]
    model = ResNet18Trunk()
    state = {k: v for k, v in state.items() if not k.startswith("fc.")}
    missing, unexpected = model.load_state_dict(state, strict=False)
    if missing:
        sys.exit("%s: not ResNet18 weights (missing %s ...)" % (weights, ", ".join(missing[:3])))
    return model.eval()


def prepare(image, device, size=None):
    x = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1)[None].float() / 255.0
    if size is not None:
        x = F.interpolate(x, size=(size, size), mode="bilinear", align_corners=False)
    return ((x - MEAN) / STD).to(device)


def scenes_of(root, only):
    names = sorted(d for d in os.listdir(root) if os.path.isfile(os.path.join(root, d, "images.hdf5")))
    if only:
        wanted = only.split(",")
        missing = [w for w in wanted if w not in names]
        if missing:
            sys.exit("%s: no scene %s with images.hdf5" % (root, ", ".join(missing)))
        names = wanted
    if not names:
        sys.exit("%s: no scene folder with images.hdf5 (export a cache built with images)" % root)
    return names


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("kind", choices=["resnet18", "detr"])
    parser.add_argument("export_dir")
    parser.add_argument("--weights", help="ResNet18 state dict (.pth), for resnet18")
    parser.add_argument("--model", help="TorchScript box-feature module (.pt), for detr")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--scenes", default="")
    parser.add_argument("--max-states", type=int, default=0)
    args = parser.parse_args()
    if args.kind == "resnet18" and not args.weights:
        parser.error("resnet18 needs --weights")
    if args.kind == "detr" and not args.model:
        parser.error("detr needs --model")
    model = load_resnet18(args.weights) if args.kind == "resnet18" else torch.jit.load(args.model)
    model = model.to(args.device)
    for scene in scenes_of(args.export_dir, args.scenes):
        folder = os.path.join(args.export_dir, scene)
        with h5py.File(os.path.join(folder, "images.hdf5"), "r") as images, torch.no_grad():
            keys = sorted(images.keys())
            if args.max_states > 0:
                keys = keys[:args.max_states]
            if args.kind == "resnet18":
                out_path = os.path.join(folder, "resnet18_featuremap.hdf5")
                with h5py.File(out_path + ".partial", "w") as out:
                    for key in keys:
                        # [1, 512, 7, 7]: the original rows keep the batch axis.
                        feature = model(prepare(images[key][()], args.device, 224))
                        out.create_dataset(key, data=feature.cpu().numpy().astype(np.float32))
                os.replace(out_path + ".partial", out_path)
            else:
                with h5py.File(os.path.join(folder, "detr_features_22cls.hdf5"), "r+") as det:
                    for key in keys:
                        rows = det[key][()]
                        if rows.shape[0] == 0:
                            continue
                        boxes = torch.from_numpy(rows[:, 260:264]).float().to(args.device)
                        feature = model(prepare(images[key][()], args.device), boxes)
                        if tuple(feature.shape) != (rows.shape[0], 256):
                            sys.exit("%s: the model returned %s for %d boxes, expected [%d, 256]"
                                     % (args.model, tuple(feature.shape), rows.shape[0], rows.shape[0]))
                        rows[:, :256] = feature.cpu().numpy()
                        det[key][...] = rows
        print("%s: %s features written" % (scene, args.kind))


if __name__ == "__main__":
    main()
