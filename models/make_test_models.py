#!/usr/bin/python3
"""Writes tests/data/ramp_detector_1ch.onnx: a network of the detector's output shape that
takes a one-channel image, for the test that a model of the wrong input shape is rejected."""
import os
import torch

path = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tests', 'data',
                    'ramp_detector_1ch.onnx')
torch.manual_seed(0)
net = torch.nn.Sequential(torch.nn.Conv2d(1, 5, 3, 8, 1))
torch.onnx.export(net.eval(), torch.zeros(1, 1, 120, 160), path, opset_version=11,
                  input_names=['image'], output_names=['raw'])
print(path, os.path.getsize(path), 'bytes')
