"""The Gymnasium environments (registered on ``import wpg_gym``)."""

from .safe_walk import SafeWalkEnv

__all__ = ["SafeWalkEnv"]
