"""Feature extractors for the Dict observation: the scan through a circular 1D CNN."""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from lim2n.config import ConfigError


class ScanCNN(BaseFeaturesExtractor):
    """A 1D CNN over the (merged) scan, concatenated with the other observation parts.

    The scan is a ring (beam 0 and the last beam are neighbours), so the convolutions pad
    circularly; the other parts (goal, velocity, ...) pass through flattened.
    """

    def __init__(self, observation_space: spaces.Dict, scan_features: int = 128) -> None:
        if not isinstance(observation_space, spaces.Dict) or "scan" not in observation_space.spaces:
            raise ConfigError(
                "ScanCNN needs a Dict observation with a 'scan' part; set "
                "observation.flatten: false and include the scan type"
            )
        others = {k: s for k, s in observation_space.spaces.items() if k != "scan"}
        other_dim = sum(int(s.shape[0]) if s.shape else 1 for s in others.values())
        super().__init__(observation_space, features_dim=scan_features + other_dim)
        scan_shape = observation_space.spaces["scan"].shape
        assert scan_shape is not None  # a Box always has a shape
        n = int(scan_shape[0])
        self.conv = nn.Sequential(
            nn.Conv1d(1, 16, kernel_size=5, stride=2, padding=2, padding_mode="circular"),
            nn.ReLU(),
            nn.Conv1d(16, 32, kernel_size=3, stride=2, padding=1, padding_mode="circular"),
            nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            flat = self.conv(torch.zeros(1, 1, n)).shape[1]
        self.head = nn.Sequential(nn.Linear(flat, scan_features), nn.ReLU())
        self.other_keys = sorted(others)

    def forward(self, observations: dict[str, Any]) -> torch.Tensor:
        scan = observations["scan"].unsqueeze(1)
        parts = [self.head(self.conv(scan))]
        parts += [observations[k].flatten(1) for k in self.other_keys]
        return torch.cat(parts, dim=1)


EXTRACTORS: dict[str, type[BaseFeaturesExtractor] | None] = {"mlp": None, "cnn1d": ScanCNN}
