"""A policy that sees a crowd as a set: attention (or a mean) over the observation's obstacle slots.

SafeWalk's observation holds K obstacle slots (static discs, walls' nearest points and, on the crowd
levels, the sensed people), each (x, y, radius, relative velocity x, y, present), ordered by clearance.
An MLP over the flat vector learns each slot position separately; :class:`SetExtractor` embeds every
slot with one shared network, together with the robot's own state (as SARL pairs the robot with each
human), pools the embeddings of the present slots by attention weights (or their mean: deep sets), and
returns the robot's features beside the pooled ones. The features do not depend on the order of the
slots, and an absent slot counts for nothing (``tests/test_sets.py``).

In a config (``policy_kwargs``)::

    features_extractor_class: sets
    features_extractor_kwargs: {pooling: attention, hidden: 64, features_dim: 128}
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from .config import SET_POOLINGS

__all__ = ["SetExtractor", "EXTRACTORS", "POOLINGS", "split_layout"]

#: entries per obstacle slot (wpg_gym.envs.observation)
SLOT = 6
#: the entries before the slots (goal, CoM, swing foot, support, standing) and after (correction, intervened)
EGO_BEFORE, EGO_AFTER = 14, 3
POOLINGS = SET_POOLINGS


def split_layout(dim: int) -> int:
    """The number of obstacle slots K of an observation of ``dim`` entries (ValueError when none fits)."""
    k, rest = divmod(dim - EGO_BEFORE - EGO_AFTER, SLOT)
    if rest or k < 1:
        raise ValueError(f"SetExtractor: an observation of {dim} entries is not 17 + 6·K with K ≥ 1 obstacle slots")
    return k


class SetExtractor(BaseFeaturesExtractor):
    """Features of the robot's state and of the set of its obstacle slots (see the module docstring)."""

    def __init__(
        self, observation_space: gym.spaces.Box, pooling: str = "attention", hidden: int = 64, features_dim: int = 128
    ) -> None:
        if pooling not in POOLINGS:
            raise ValueError(f"features_extractor_kwargs.pooling: one of {list(POOLINGS)}, got {pooling!r}")
        for name, v in (("hidden", hidden), ("features_dim", features_dim)):
            if not isinstance(v, int) or isinstance(v, bool) or not 4 <= v <= 4096:
                raise ValueError(f"features_extractor_kwargs.{name}: an integer in [4, 4096], got {v!r}")
        super().__init__(observation_space, features_dim)
        self.k = split_layout(int(observation_space.shape[0]))
        self.pooling = pooling
        ego = EGO_BEFORE + EGO_AFTER
        self.ego = nn.Sequential(nn.Linear(ego, hidden), nn.ReLU())
        self.slot = nn.Sequential(nn.Linear(SLOT - 1 + hidden, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU())
        self.score = nn.Linear(hidden, 1)
        self.out = nn.Sequential(nn.Linear(2 * hidden, features_dim), nn.ReLU())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        B = obs.shape[0]
        a, b = EGO_BEFORE, EGO_BEFORE + SLOT * self.k
        ego = self.ego(torch.cat([obs[:, :a], obs[:, b:]], dim=1))  # (B, h)
        slots = obs[:, a:b].reshape(B, self.k, SLOT)
        present = slots[..., SLOT - 1] > 0.5  # (B, K)
        pair = torch.cat([slots[..., : SLOT - 1], ego[:, None, :].expand(B, self.k, ego.shape[1])], dim=2)
        e = self.slot(pair)  # (B, K, h)
        if self.pooling == "attention":
            s = self.score(e).squeeze(-1).masked_fill(~present, -1e9)
            # the absent slots' weights zeroed after the softmax (none present: every weight 0, never NaN)
            w = torch.softmax(s, dim=1) * present.float()
            w = w / w.sum(dim=1, keepdim=True).clamp(min=1e-12)
        else:
            w = present.float() / present.float().sum(dim=1, keepdim=True).clamp(min=1.0)
        pooled = (w.unsqueeze(-1) * e).sum(dim=1)
        return self.out(torch.cat([ego, pooled], dim=1))


#: policy_kwargs.features_extractor_class names a config may use
EXTRACTORS = {"sets": SetExtractor}
