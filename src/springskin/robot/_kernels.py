r"""Compiled kinematics kernels: every sensor point and the controlled site in one pass.

The kernels read the world poses that ``mj_kinematics`` leaves in MjData (``xpos``, ``xmat``,
``xanchor``, ``xaxis``, ``site_xpos``, ``site_xmat``) and per-model constants resolved once:

* ``moves``: (nbody, njnt) bool, joint j moves body b (j sits on b or on one of its ancestors);
* ``slide``: (njnt,) bool, joint j is a slide (else a hinge);
* ``dof``: (njnt,) int, the Jacobian column of joint j.

For a point p on body b, the column of a joint j that moves b is

.. math::

    J[:, c_j] = \begin{cases} [a_j;\ 0] & \text{slide} \\
                [a_j \times (p - o_j);\ a_j] & \text{hinge} \end{cases}

with :math:`a_j` the joint's world axis, :math:`o_j` its anchor and :math:`c_j` its column
(the angular rows only for the site's 6 x n Jacobian); every other column is zero.

The kernels write into output arrays that the caller allocates fresh for every call (numba
turns each array it returns into a Python object at about 0.35 µs apiece, twice what
``np.empty`` costs), and overwrite every element of them, so ``np.empty`` is enough.

The numpy reference is :class:`springskin.robot.kinematics.MujocoKinematics` with
``jit=False``; this module imports numba and is only imported when the kernels are on.
"""

from __future__ import annotations

from springskin._jit import njit

__all__ = ["point_jac_kernel", "sensor_kernel", "site_kernel", "tick_kernel"]


@njit
def _point_columns(xanchor, xaxis, moves, slide, dof, b, p0, p1, p2, jac, angular):
    """Columns of the Jacobian (3 or 6, nv) of the point p fixed to body b, into jac."""
    jac[:] = 0.0
    for j in range(dof.shape[0]):
        if not moves[b, j]:
            continue
        c = dof[j]
        a0, a1, a2 = xaxis[j, 0], xaxis[j, 1], xaxis[j, 2]
        if slide[j]:
            jac[0, c] = a0
            jac[1, c] = a1
            jac[2, c] = a2
        else:
            r0 = p0 - xanchor[j, 0]
            r1 = p1 - xanchor[j, 1]
            r2 = p2 - xanchor[j, 2]
            jac[0, c] = a1 * r2 - a2 * r1
            jac[1, c] = a2 * r0 - a0 * r2
            jac[2, c] = a0 * r1 - a1 * r0
            if angular:
                jac[3, c] = a0
                jac[4, c] = a1
                jac[5, c] = a2


@njit
def sensor_kernel(
    xpos, xmat, xanchor, xaxis, moves, slide, dof, body, offset, normal, pos, nrm, jac
):
    """Sensor positions, normals and position Jacobians, written into pos, nrm and jac.

    Args:
        xpos: (nbody, 3) body positions [m] (MjData).
        xmat: (nbody, 9) body orientations, row-major (MjData).
        xanchor: (njnt, 3) joint anchors [m] (MjData).
        xaxis: (njnt, 3) joint world axes (MjData).
        moves: (nbody, njnt) bool, joint j moves body b.
        slide: (njnt,) bool, joint j is a slide.
        dof: (njnt,) int, the Jacobian column of joint j.
        body: (N,) int, each sensor's body.
        offset: (N, 3) each sensor's position in its body frame [m].
        normal: (N, 3) each sensor's normal in its body frame.
        pos: (N, 3) output, world positions [m].
        nrm: (N, 3) output, world normals.
        jac: (N, 3, nv) output, position Jacobians.
    """
    for k in range(body.shape[0]):
        b = body[k]
        d0, d1, d2 = offset[k, 0], offset[k, 1], offset[k, 2]
        m0, m1, m2 = normal[k, 0], normal[k, 1], normal[k, 2]
        for i in range(3):
            r0, r1, r2 = xmat[b, 3 * i], xmat[b, 3 * i + 1], xmat[b, 3 * i + 2]
            pos[k, i] = xpos[b, i] + (r0 * d0 + r1 * d1 + r2 * d2)
            nrm[k, i] = r0 * m0 + r1 * m1 + r2 * m2
        _point_columns(
            xanchor, xaxis, moves, slide, dof, b, pos[k, 0], pos[k, 1], pos[k, 2], jac[k], False
        )


@njit
def site_kernel(
    site_xpos, site_xmat, xanchor, xaxis, moves, slide, dof, site, site_body, pos, rot, jac
):
    """Position, orientation and geometric Jacobian of one site, written into pos, rot, jac.

    Args:
        site_xpos: (nsite, 3) site positions [m] (MjData).
        site_xmat: (nsite, 9) site orientations, row-major (MjData).
        xanchor: (njnt, 3) joint anchors [m] (MjData).
        xaxis: (njnt, 3) joint world axes (MjData).
        moves: (nbody, njnt) bool, joint j moves body b.
        slide: (njnt,) bool, joint j is a slide.
        dof: (njnt,) int, the Jacobian column of joint j.
        site: the site's id.
        site_body: the body the site is fixed to.
        pos: (3,) output, position [m].
        rot: (3, 3) output, orientation.
        jac: (6, nv) output, geometric Jacobian, rows [linear; angular].
    """
    for i in range(3):
        pos[i] = site_xpos[site, i]
        for j in range(3):
            rot[i, j] = site_xmat[site, 3 * i + j]
    _point_columns(xanchor, xaxis, moves, slide, dof, site_body, pos[0], pos[1], pos[2], jac, True)


@njit
def tick_kernel(
    xpos,
    xmat,
    xanchor,
    xaxis,
    site_xpos,
    site_xmat,
    moves,
    slide,
    dof,
    body,
    offset,
    normal,
    site,
    site_body,
    pos,
    nrm,
    jac,
    site_pos,
    site_rot,
    site_jac,
):
    """:func:`sensor_kernel` and :func:`site_kernel` in one call, on the same poses.

    The arguments are theirs, each once: the MjData arrays, the joint constants, the sensors,
    the site, then the six outputs (N, 3), (N, 3), (N, 3, nv), (3,), (3, 3), (6, nv). The
    caller packs the first fourteen once per skin and frame; they stay separate arguments
    because numba unboxes a tuple of arrays slower than the arrays themselves: the same kernel
    taking five tuples is 13 to 19 % slower (``python benchmarks/kernel_arguments.py``).
    """
    sensor_kernel(
        xpos, xmat, xanchor, xaxis, moves, slide, dof, body, offset, normal, pos, nrm, jac
    )
    site_kernel(
        site_xpos,
        site_xmat,
        xanchor,
        xaxis,
        moves,
        slide,
        dof,
        site,
        site_body,
        site_pos,
        site_rot,
        site_jac,
    )


@njit
def point_jac_kernel(xanchor, xaxis, moves, slide, dof, bodies, points, jac):
    """Translational Jacobians (K, 3, nv) of K world points, each fixed to its body, into jac."""
    for k in range(bodies.shape[0]):
        _point_columns(
            xanchor, xaxis, moves, slide, dof, bodies[k], points[k, 0], points[k, 1],
            points[k, 2], jac[k], False,
        )  # fmt: skip
