"""Baselines to compare DIVA with: SARSA(λ) with tile coding (Sutton & Barto), and a
hand-made discrete steering controller for the bicycle."""

from diva.baselines.sarsa import SarsaConfig, SarsaLambda
from diva.baselines.steering import discrete_steering
from diva.baselines.tiles import TileCoder

__all__ = ["SarsaConfig", "SarsaLambda", "TileCoder", "discrete_steering"]
