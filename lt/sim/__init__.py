"""Closed-loop simulation (the paper's Fig. 8) and the experiment runner."""

from lt.sim.simulate import SimResult, SimSettings, simulate

__all__ = ["SimResult", "SimSettings", "simulate"]
