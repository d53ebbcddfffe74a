"""The kinetic theory granular-edmd compares its runs with: Babic's steady Couette theory,
Jenkins & Richman's dilute shear temperature, Haff's cooling rate."""

from __future__ import annotations

import json
from typing import Any, Dict

from . import _core

__all__ = ["babic", "jenkins_richman_temperature", "haff_rate"]


def babic(scene: "_core.Scene") -> Dict[str, Any]:
    """Babic's steady solution for a Couette scene, as ``granular-edmd theory --json``
    prints it: the scaled width averages (``w_over_ws``, ``s_yx``, ``s_yy``), the centre and
    wall concentrations, the slip and the profiles."""
    return json.loads(_core.babic(scene))


def jenkins_richman_temperature(
    scene_or_restitution: Any,
    area_fraction: float = None,
    diameter: float = None,
    shear_rate: float = None,
) -> float:
    """Jenkins & Richman's temperature of dilute simple shear (Grad closure),
    ``T = (σγ)² π(3+e) / [4ν²(1−e)(1+e)²(7−3e)²]``, for a sheared periodic scene, or for a
    restitution ``e``, area fraction ``ν``, diameter ``σ`` and shear rate ``γ``."""
    if isinstance(scene_or_restitution, _core.Scene):
        args = _core.shear_state(scene_or_restitution)
    else:
        args = (scene_or_restitution, area_fraction, diameter, shear_rate)
        if any(a is None for a in args):
            raise TypeError("give a Scene, or restitution, area_fraction, diameter and shear_rate")
    return _core.jenkins_richman_temperature(*map(float, args))


def haff_rate(restitution: float) -> float:
    """Haff's cooling rate per collision of a free inelastic gas,
    ``d ln T / d(C/N) = −(1−e²)(1 + 3a₂/16)/(1 − a₂/16)`` (2D, with the Sonine correction
    ``a₂``), independent of density."""
    return _core.haff_rate(float(restitution))


def moment_source(dim, restitution, density, diameter, M, mass=1.0, g0=1.0):
    """The method of moments' collisional source χ(m C_i C_j) (Strumendo & Canu, Phys. Rev. E
    66, 041304 (2002), Eq. 19) of a homogeneous state, as a ``dim × dim`` numpy array.

    ``dim`` is 2 (disks) or 3 (spheres); ``density`` the number density n (per unit area in
    2D, per unit volume in 3D); ``M`` the ``dim × dim`` array of second moments ⟨C_i C_j⟩ of
    the fluctuation velocity (symmetric, positive definite); ``g0`` the pair correlation at
    contact, a factor. The result is the collisional rate of change of ρ⟨C_i C_j⟩ per unit
    volume (area): mass × velocity² / (volume × time), in the units of the arguments. The
    distribution is the second-order Hermite series about the Maxwellian with these moments,
    with the terms quadratic in b kept (the paper's choice).
    """
    import numpy as np

    m = np.ascontiguousarray(M, dtype=np.float64)
    return _core.moment_source(
        int(dim), float(restitution), float(density), float(diameter), m, float(mass), float(g0)
    )


def chute_moments(experiment=None, dim=3, **kwargs):
    """Strumendo & Canu's method of moments for the steady, fully developed dilute chute
    (Phys. Rev. E 66, 041304 (2002), Eqs. 34–39), integrated upward from a boundary height
    ``y_b``: a dict of numpy arrays (one entry per Runge–Kutta step) and the scalars of the
    solution.

    Units: the grain diameter D, gravity g and the grain mass; heights ``y`` from ``y_b``.
    ``experiment`` ("azanza" or "drake") takes the boundary values, slope and restitution of
    the paper's Tables I–II (and adds ``diameter_m``, ``gravity`` and ``base_height`` = y_b/D
    to turn them into SI); keyword arguments override them or, without an experiment, give
    them all: ``angle`` (rad), ``restitution``, ``solid_fraction`` (volume fraction in 3D,
    area fraction in 2D), ``temperature`` (gD), ``velocity`` (√(gD)), ``b_xx``, ``b_yy``
    (``b_xx = −b_yy`` in 2D), ``b_xy`` (or ``zero_load=True``: ``−tan θ (1 + 2 b_yy)``, no load
    on the top). Options: ``height`` (30 D), ``step`` (0.02 D), ``k_bar`` (1), ``interval``
    ("truncated", "maxwellian" or "enskog"), ``gradients``, ``own_centre`` and ``quadratic``
    (all True, the paper's choices). ``plate_friction`` (2D only, 0 by default): the sidewalls'
    effective friction μ_w′ of a chute run's collision-triggered plate friction; it needs a
    given ``b_xy``.

    Arrays: ``y``, ``solid_fraction``, ``velocity``, ``temperature``, ``m_xx``, ``m_yy``,
    ``m_zz``, ``m_xy``, ``b_xy``, ``b_xy_star`` (Eq. 45), ``anisotropy`` (M_yy/M_xx),
    ``heat_flux``, ``normal_integral`` and ``shear_integral`` (the momentum balances' first
    integrals). Scalars: ``stop`` ("shear_free": b_xy reached 0; "empty"; "height"), ``top``,
    ``base_b_xy``, ``mass`` (grains per unit area above y_b). A profile that leaves the
    realizable states raises ``ValueError`` naming the height and the condition.
    """
    import numpy as np

    raw = json.loads(_core.chute_moments(experiment, int(dim), **kwargs))
    return {k: (np.asarray(v, dtype=np.float64) if isinstance(v, list) else v) for k, v in raw.items()}
