"""
The regime map: planar, erratic and rotary
==========================================

Where planar motion is stable, where only the rotary (swirling) motion is, where
both are and where neither is (erratic), over forcing amplitude and frequency
ratio, from continued branches of exact periodic orbits and their Floquet
multipliers (``sloshsim.regime_map``).  ``RegimeMap.plot()`` returns a
matplotlib Figure of its own (no pyplot); here it draws into pyplot's axes
(``ax=``), which the gallery shows.
"""

import matplotlib.pyplot as plt
import numpy as np

import sloshsim
from sloshsim import figures

model = figures.paper_model()
rmap = sloshsim.regime_map(model, np.linspace(0.002, 0.02, 6), np.linspace(0.85, 1.15, 31), workers=1)
fig, ax = plt.subplots(1, 2, figsize=(11, 4.5), layout="constrained")
rmap.plot(ax=ax)
