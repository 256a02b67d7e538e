r"""The NSB law's closed forms, written once for both backends.

After the path behaviour :math:`\dot q_g` and the springs (:math:`\sigma`, :math:`J_o`), the
NSB controller (:mod:`springskin.control.nsb`) combines them:

.. math::

    \dot q_o &= \dot q_g + J_{o,W}^+ \left(\gamma_o (0 - \sigma) - J_o \dot q_g\right)
        = \dot q_g + c\, W^{-1} J_o^T, \qquad
        c = \frac{\gamma_o (0 - \sigma) - J_o \dot q_g}{J_o W^{-1} J_o^T} \\
    \dot q &= \lambda \dot q_o + (1 - \lambda) \dot q_g
        = \dot q_g + \lambda (\dot q_o - \dot q_g)

(:math:`W = I` without joint weights). These are plain functions of floats (or of arrays, where
the same expression holds elementwise; :func:`avoidance_correction` loops over the joints):
the numpy step calls them, and the compiled step
(:mod:`springskin.control._kernels`) compiles these very functions with
:func:`springskin._jit.njit_reference`. This module imports nothing, so that the kernels can
depend on it without depending on the controller.
"""

from __future__ import annotations

from typing import Any

__all__ = ["JO_TINY", "avoidance_coefficient", "avoidance_correction", "blend"]

#: Below this squared norm of :math:`J_o` [m⁴] the avoidance task is treated as absent.
JO_TINY = 1e-12


def avoidance_coefficient(gamma_o: float, sigma: float, push: float, norm2: float) -> float:
    r"""The scale c of the avoidance correction: :math:`\dot q_o = \dot q_g + c\, W^{-1} J_o^T`.

    :math:`c = (\gamma_o (0 - \sigma) - J_o \dot q_g) / (J_o W^{-1} J_o^T)`, i.e. the correction
    is :math:`J_{o,W}^+ (\gamma_o (0 - \sigma) - J_o \dot q_g)`. Plain float arithmetic (the
    compiled step compiles it).

    Args:
        gamma_o: :math:`\gamma_o` [1/s].
        sigma: :math:`\sigma` [m²].
        push: :math:`J_o \dot q_g`.
        norm2: :math:`J_o W^{-1} J_o^T` (:math:`\|J_o\|^2` unweighted), >= :data:`JO_TINY`.
    """
    return (-gamma_o * sigma - push) / norm2


def avoidance_correction(
    J_o: Any,
    qdot_g: Any,
    scale: Any,
    weighted: bool,
    gamma_o: float,
    sigma: float,
    norm2: float,
    corr: Any,
) -> None:
    r"""The avoidance correction :math:`\dot q_o - \dot q_g = c\, W^{-1} J_o^T`, into ``corr``.

    :math:`J_o \dot q_g`, :math:`J_o W^{-1} J_o^T` (:math:`W^{-1} = S^2`) and the correction,
    joint by joint, with c of :func:`avoidance_coefficient`. Plain loops: the numpy step calls
    it on lists of floats, the compiled step compiles it.

    Args:
        J_o: (n,) the avoidance Jacobian.
        qdot_g: (n,) the path behaviour's velocity.
        scale: (n,) :math:`S = W^{-1/2}` (read only when ``weighted``).
        weighted: apply the joint weights.
        gamma_o: :math:`\gamma_o` [1/s].
        sigma: :math:`\sigma` [m²].
        norm2: :math:`\|J_o\|^2` (used unweighted), >= :data:`JO_TINY`.
        corr: (n,) receives the correction (an array).
    """
    n = len(corr)
    push = 0.0
    norm2_w = 0.0
    for j in range(n):
        push += J_o[j] * qdot_g[j]
        if weighted:
            norm2_w += J_o[j] * J_o[j] * scale[j] * scale[j]
    coef = avoidance_coefficient(gamma_o, sigma, push, norm2_w if weighted else norm2)
    for j in range(n):
        c = J_o[j] * coef
        if weighted:
            c *= scale[j] * scale[j]
        corr[j] = c


def blend(lam: float, qdot_g: Any, corr: Any) -> Any:
    r""":math:`\lambda \dot q_o + (1 - \lambda) \dot q_g = \dot q_g + \lambda\, \mathrm{corr}`.

    Exact at the ends: :math:`\lambda = 1` gives :math:`\dot q_o = \dot q_g + \mathrm{corr}`,
    :math:`\lambda = 0` gives :math:`\dot q_g`. Plain arithmetic on floats or arrays alike
    (the numpy step calls it on arrays, the compiled step per joint).

    Args:
        lam: :math:`\lambda \in [0, 1]`.
        qdot_g: the path behaviour's velocity (one joint or all).
        corr: :math:`\dot q_o - \dot q_g`, the avoidance correction (the same shape).
    """
    if lam == 1.0:
        return qdot_g + corr
    if lam == 0.0:
        return qdot_g
    return qdot_g + lam * corr
