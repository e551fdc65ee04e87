"""Draws docs/_static/front.png, the figure of README.md and of the docs' front page: fine disks
poured onto gravel (granpack.deposit onto=), coloured by size. Run: python docs/front_figure.py"""
from pathlib import Path

import numpy as np

import granpack
from granpack import plot

gravel = granpack.pack(400, "G", r_max=0.03, theta=0.4, seed=1)
r = np.full(2000, 0.006)
x = r + np.random.default_rng(2).random(r.size) * (1 - 2 * r)
layered = granpack.deposit(r, x, theta=0.0, onto=gravel)  # frictionless sand fills the voids
fig = plot.packing_figure(layered, color_by="size", width_in=6.5,
                          title="frictionless sand poured onto frictional gravel (theta = 0.4 rad)")
plot.save(fig, Path(__file__).resolve().parent / "_static" / "front.png", dpi=72)
