"""Baselines to compare DIVA with: SARSA(λ) with tile coding (Sutton & Barto)."""

from diva.baselines.sarsa import SarsaConfig, SarsaLambda
from diva.baselines.tiles import TileCoder

__all__ = ["SarsaConfig", "SarsaLambda", "TileCoder"]
