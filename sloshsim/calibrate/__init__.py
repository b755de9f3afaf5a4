"""Calibration: identify α_s, C_s, γ_s and ω_s of the model from a test rig's measurements.

Bauer fitted α_s to Hutton's tests; for another tank the semi-empirical
parameters, and above all the damping, must come from test results.  Two kinds
of data are read (file formats in the README and :mod:`sloshsim.calibrate._data`):

* **response points** — steady amplitudes at given excitation amplitude and
  frequency, optionally with the observed regime: :func:`fit_response` fits the
  harmonic-balance curves (milliseconds per evaluation), with the regimes as a
  penalty on the stability-band edges, and checks the optimum by exact periodic
  orbits and the exact regime map;
* **records** — the tank's displacement y_T(t) and a force sensor's F_y(t)
  and/or a wave probe's wall elevation: :func:`fit_record` simulates the whole
  record with the reference engine from rest and fits the window that counts;
  :func:`fit_backbone` reads frequency and damping against amplitude off a free
  decay and fits the model's backbone to it.

Every fit returns a result with ``model``, ``params``, ``intervals`` (95 %, from
the Jacobian at the optimum), ``correlation``, ``residuals``, ``relative_rms``
and ``plot()``.  :func:`synthetic_points` and :func:`synthetic_record` make
measurements from known parameters (exact orbits; the MuJoCo analog) to try a
test plan before building the rig.  The methods are in ``docs/calibration.md``.
"""

from ._backbone import BackboneFit, fit_backbone
from ._data import REGIMES, Points, Record, read_points, read_record
from ._motion import tank_acceleration
from ._record import RecordFit, fit_record
from ._response import FIT_RESPONSE, ExactCheck, ResponseFit, fit_response
from ._synthetic import RIG, ResonantMove, synthetic_points, synthetic_record

__all__ = [
    "BackboneFit",
    "ExactCheck",
    "FIT_RESPONSE",
    "Points",
    "REGIMES",
    "RIG",
    "Record",
    "RecordFit",
    "ResonantMove",
    "ResponseFit",
    "fit_backbone",
    "fit_record",
    "fit_response",
    "read_points",
    "read_record",
    "synthetic_points",
    "synthetic_record",
    "tank_acceleration",
]
