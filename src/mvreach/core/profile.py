"""The dimensionless gain and motion profile of one joint (docs/method.md), compiled with numba.

For joint i with variance scale s = sigma_i, position weight a = d_i and velocity weight b = d_{n+i}, write
reverse dimensionless time tau = (t_f - t) / s and P0 = s^2 a / b. Eqs. 45-49 reduce to the parameter-free
system

    R'  = 2 Pn - R^2 / 2,          R(0) = 0,
    Pn' = Pn (1 - 2 R),            Pn(0) = P0,

with R = s k_i5 / k_i2 and Pn = s^2 (k_i1 k_i2 - k_i5^2 / 4) / k_i2^2. The remaining quantities are ratios
that never underflow:

    L' = R - 1,                    L(0) = 0,       k_i2 = b exp(L), integrated as L + tau/2
    M' = W - M R,                  M(0) = -2,      goal-velocity part of k_i4 / k_i2
    W' = W (1 - R) - M R / 2,      W(0) = 0,       goal-velocity part of s k_i3 / k_i2

and joint i's share of k0 (eq. 50) is C = a qbar^2 + b vbar^2 - (b/4) integral of exp(L) m^2 dtau, with
m = k_i4 / k_i2 = -R qbar / s + M vbar (:mod:`mvreach.core.universal` integrates these states and the three integrals
of exp(L) R R, R M, M M; :mod:`mvreach.core.gain_tables` turns them into the gains). With zero goal velocity the
law (44) is

    u = -R / (2 s^2) (q - qbar) - qd / s,

so in forward dimensionless time the error e = q - qbar obeys e'' = -(R / 2) e - e', one universal profile
per (t_f / s, P0) scaled by the amplitude.

All integrations take the one classical fourth-order Runge-Kutta step of :mod:`mvreach.core.rk4` on a node
grid chosen by the caller (:func:`tau_step`; a motion's :func:`motion_tau_step_of`), with the right-hand sides
of :mod:`mvreach.core.riccati`; the forward motion takes R at interval midpoints from the cubic Hermite
interpolant of R and dR/dtau (:mod:`mvreach.core.hermite`), which keeps the fourth order, and its samples
between nodes from quintic Hermite interpolants of the nodes' derivatives (:func:`unit_motions`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from mvreach._checks import FloatArray
from mvreach.core.hermite import cubic_hermite_kernel, quintic_hermite_weights_kernel
from mvreach.core.riccati import (
    LAG_STATES,
    lag_breaks_down,
    lag_log_det0,
    lag_motion_rhs,
    lag_projected,
    lag_rhs,
    lag_terminal,
    motion_rhs,
    riccati_rhs,
)
from mvreach.core.rk4 import rk4_step

#: Largest Runge-Kutta step in dimensionless time for P0 <= 1/4. Global errors are below 1e-9 of the
#: amplitude (see tests/core/test_profile.py); larger P0 shortens the step, see :func:`tau_step`.
MAX_TAU_STEP = 0.01


@nb.vectorize(["float64(float64)"], cache=True)  # type: ignore[no-untyped-call]
def tau_step_of(p0):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`tau_step` as a numpy ufunc, also callable on a float inside compiled kernels."""
    return MAX_TAU_STEP / max(1.0, 2.0 * math.sqrt(p0))


#: The Runge-Kutta step of a motion of the paper's law over :func:`tau_step` (the universal curves of the gains keep
#: tau_step itself). A motion's global error grows like the step's fourth power: twice the step keeps it below
#: 2e-10 of the amplitude (tests/core/test_profile.py), a fifth of the 1e-9 promised, and halves the steps of a
#: motion; its samples between nodes come from the nodes' quintic Hermite interpolants (:func:`unit_motions`).
MOTION_STEP_FACTOR = 2.0


@nb.vectorize(["float64(float64)"], cache=True)  # type: ignore[no-untyped-call]
def motion_tau_step_of(p0):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The step of a motion of the paper's law in dimensionless time, :data:`MOTION_STEP_FACTOR` x
    :func:`tau_step`, as a ufunc also callable on a float inside compiled kernels."""
    return MOTION_STEP_FACTOR * tau_step_of(p0)


def tau_step(p0: FloatArray | float) -> FloatArray:
    """Largest accurate Runge-Kutta step in dimensionless time for ``P0 = s^2 a / b``.

    The Riccati system is stiff near the end of the motion when P0 is large: R rises to about
    2 sqrt(P0) and its Jacobian has eigenvalues near -R and -2R, so the step shrinks like 1/sqrt(P0).
    """
    step: FloatArray = np.asarray(tau_step_of(np.asarray(p0, dtype=float)))
    return step


#: Largest accepted P0 = sigma^2 a / b (see :func:`check_p0`).
MAX_P0 = 1e4


def check_p0(p0: FloatArray, sigma: FloatArray, weights: FloatArray) -> None:
    """Refuse dimensionless weights with P0 above :data:`MAX_P0` (or not positive), naming ``weights`` and the
    joint.

    Above it the law is stiff: its position gain rises to about 2 sqrt(P0) / sigma^2 at the end, so the
    accurate step (:func:`tau_step`) shrinks and the cost grows like sqrt(P0). A tiny P0 is fine: the gains
    grow from it exponentially in tau and settle within about ln(1 / P0) + 150. ``p0`` and ``sigma`` are
    (..., n), ``weights`` (..., 2n or 3n).
    """
    values = p0.ravel().tolist() if p0.size <= 64 else (p0.min(), p0.max())  # a motion's few joints: in floats
    if all(0.0 < value <= MAX_P0 for value in values):  # NaN fails too
        return
    bad = ~((p0 > 0.0) & (p0 <= MAX_P0))
    if bad.any():
        where = tuple(int(i[0]) for i in np.nonzero(bad))
        n = p0.shape[-1]
        a, b = weights[where[:-1] + (where[-1],)], weights[where[:-1] + (where[-1] + n,)]
        raise ValueError(
            f"weights: joint {where[-1]} has position weight a = {a:g} and velocity weight b = {b:g}, so "
            f"P0 = sigma^2 a / b = {p0[where]:g} (sigma = {sigma[where]:g}); accepted 0 < P0 <= {MAX_P0:g}: "
            "above it the law is too stiff to integrate at bounded cost (its gain grows like sqrt(P0)); "
            "raise the velocity weight or lower the position weight"
        )


@nb.njit(cache=True, inline="always")
def _derivatives(e, ed, r, p):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """The second to fifth derivatives of e in forward dimensionless time T at a node, from e, de/dT and the Riccati
    states (R, Pn) there: e'' = -(R/2) e - e' differentiated, e^(n+2) = -(1/2) sum_k C(n, k) R^(k) e^(n-k) -
    e^(n+1), with R' and Pn' in forward time (:func:`riccati_rhs` reversed). The acceleration and jerk that
    :func:`unit_motions` writes at its nodes are these e'' and e''' (inlined there, e^(4) and e^(5) go unused)."""
    reverse_r, reverse_p = riccati_rhs((r, p), 0.0, 0.0)
    r1, p1 = -reverse_r, -reverse_p
    r2 = -2.0 * p1 + r * r1
    r3 = -2.0 * (-p1 * (1.0 - 2.0 * r) + 2.0 * p * r1) + r1 * r1 + r * r2
    e2 = -0.5 * r * e - ed
    e3 = (p - 0.25 * r * r) * e - 0.5 * r * ed - e2  # -(R'/2) e - (R/2) e' - e'' with R' = -(2 Pn - R^2/2)
    e4 = -0.5 * (r2 * e + 2.0 * r1 * ed + r * e2) - e3
    e5 = -0.5 * (r3 * e + 3.0 * r2 * ed + 3.0 * r1 * e2 + r * e3) - e4
    return e2, e3, e4, e5


@nb.njit(cache=True)
def unit_motions(node_t, s, p0, joints, state, r_buf, p_buf, profiles, outputs, columns, dt):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover - numba
    """Noise-free motions of e = q - qbar of the joints ``joints`` on shared nodes, the law aimed at 0.

    ``node_t`` holds ascending nodes [s] ending at ``node_t[-1] = t_f``; ``s`` and ``p0`` (n,) are every
    joint's sigma and P0, ``joints`` (k,) the indices integrated here, ``state`` (n, >= 2) every joint's e and
    de/dT (T = t / sigma) at ``node_t[0]`` (1 and 0 for the unit profile from rest at t = 0). Writes position,
    velocity [1/s], acceleration [1/s^2] and jerk [1/s^3] of joint j at node ``outputs[o]`` into ``profiles[j,
    0:4, columns[o]]`` (``profiles`` (n, 4, M), ``columns`` ascending). The columns strictly between two
    consecutive outputs' are samples at the times ``column dt`` [s] between their nodes (:func:`_fill_between`:
    quintic Hermite interpolants, an O(h^6) error far below the steps' own), so that the nodes need not pass
    through every sample of a high rate. The jerk at t = 0 is the right-sided one: the acceleration steps from 0
    to ``profiles[j, 2, 0]`` there. ``r_buf``, ``p_buf`` are (len(node_t), k) scratch. The joints are integrated
    side by side (independent dependency chains in one loop), which is what makes a many-joint motion cheap.
    """
    n_nodes, k, n_out = node_t.shape[0], joints.shape[0], outputs.shape[0]
    inv_s, e, ed = np.empty(k), np.empty(k), np.empty(k)  # ed is de/dtau in forward dimensionless time
    for jj in range(k):
        inv_s[jj] = 1.0 / s[joints[jj]]
        e[jj], ed[jj] = state[joints[jj], 0], state[joints[jj], 1]
        r_buf[n_nodes - 1, jj] = 0.0
        p_buf[n_nodes - 1, jj] = p0[joints[jj]]
    for i in range(n_nodes - 2, -1, -1):  # backward in t = forward in tau
        step = node_t[i + 1] - node_t[i]
        for jj in range(k):
            r, p = rk4_step(riccati_rhs, (r_buf[i + 1, jj], p_buf[i + 1, jj]), step * inv_s[jj], 0.0, 0.0, 0.0, 0.0)
            r_buf[i, jj] = r
            p_buf[i, jj] = p
    between = columns[n_out - 1] - columns[0] + 1 > n_out  # samples between outputs
    # e, de/dT, R and Pn at every output node, for those samples: side by side per joint, so that the derivatives
    # at the nodes are one pass without a carried dependence (R and Pn read through outputs were not vectorized)
    states = np.empty((k, 4, n_out if between else 0))
    out = 0
    for i in range(n_nodes):
        while out < n_out and outputs[out] == i:  # several outputs may share a node
            column = columns[out]
            for jj in range(k):
                j, w = joints[jj], inv_s[jj]
                edd, jerk, _, _ = _derivatives(e[jj], ed[jj], r_buf[i, jj], p_buf[i, jj])
                profiles[j, 0, column] = e[jj]
                profiles[j, 1, column] = ed[jj] * w
                profiles[j, 2, column] = edd * w * w
                profiles[j, 3, column] = jerk * w * w * w
            if between:
                for jj in range(k):
                    states[jj, 0, out], states[jj, 1, out] = e[jj], ed[jj]
                    states[jj, 2, out], states[jj, 3, out] = r_buf[i, jj], p_buf[i, jj]
            out += 1
        if i == n_nodes - 1:
            break
        step = node_t[i + 1] - node_t[i]
        for jj in range(k):
            h, r0, r1 = step * inv_s[jj], r_buf[i, jj], r_buf[i + 1, jj]
            # R at the midpoint from its cubic Hermite interpolant (slopes: dR/dT = -(2 Pn - R^2/2) forward)
            rd0 = -riccati_rhs((r0, p_buf[i, jj]), 0.0, 0.0)[0]
            rd1 = -riccati_rhs((r1, p_buf[i + 1, jj]), 0.0, 0.0)[0]
            rm = cubic_hermite_kernel(r0, rd0, r1, rd1, h, 0.5)
            e[jj], ed[jj] = rk4_step(motion_rhs, (e[jj], ed[jj]), h, r0, rm, r1, 0.0)
    if between:
        _fill_between(states, node_t, outputs, columns, dt, inv_s, joints, profiles)
    return out


@nb.njit(cache=True)
def _fill_between(states, node_t, outputs, columns, dt, inv_s, joints, profiles):  # type: ignore[no-untyped-def]  # noqa: E501  # pragma: no cover - numba
    """The samples between the outputs of :func:`unit_motions`: column c strictly between ``columns[o - 1]`` and
    ``columns[o]``, at c dt [s] between their nodes. Quantity q (e and its first three derivatives) of joint
    ``joints[jj]`` is the quintic Hermite interpolant of e^(q), e^(q+1), e^(q+2) at both nodes (from the output
    nodes' ``states`` (k, 4, outputs): e, de/dT, R and Pn; :func:`_derivatives`), scaled to seconds. The output
    nodes before the last are at their columns' times (column dt): intervals of the first one's width (all but
    the last where the nodes pass through every stride-th sample, :func:`mvreach.core.sampling._movement_nodes`)
    share its weights; the last one, which ends at t_f, and any other take their own."""
    n_out, k = outputs.shape[0], joints.shape[0]
    derivatives = np.empty((6, n_out))  # of one joint's e in T at the output nodes
    width = columns[1] - columns[0]
    weights = np.empty((6, width))
    for jj in range(k):
        j, rate = joints[jj], inv_s[jj]
        for o in range(n_out):  # no carried dependence
            e, ed = states[jj, 0, o], states[jj, 1, o]
            derivatives[0, o], derivatives[1, o] = e, ed
            derivatives[2, o], derivatives[3, o], derivatives[4, o], derivatives[5, o] = _derivatives(
                e, ed, states[jj, 2, o], states[jj, 3, o]
            )
        for m in range(1, width):  # at the fractions m / width, with this joint's powers of the length in T
            w = quintic_hermite_weights_kernel(width * dt * rate, m / width)
            for c in range(6):
                weights[c, m] = w[c]
        for o in range(1, n_out - 1):  # the intervals of the first one's width: its weights
            if columns[o] - columns[o - 1] == width:
                a, b = _at_node(derivatives, o - 1), _at_node(derivatives, o)
                for m in range(1, width):
                    w = (weights[0, m], weights[1, m], weights[2, m], weights[3, m], weights[4, m], weights[5, m])
                    _store_sample(profiles, j, columns[o - 1] + m, _hermite_samples(w, a, b), rate)
        for o in range(1, n_out):  # the last interval, ending at t_f, and any other: their own weights
            c0, gap = columns[o - 1], columns[o] - columns[o - 1]
            if gap <= 1 or gap == width and o < n_out - 1:
                continue
            t0 = node_t[outputs[o - 1]]
            length = node_t[outputs[o]] - t0
            a, b = _at_node(derivatives, o - 1), _at_node(derivatives, o)
            for m in range(1, gap):
                w = quintic_hermite_weights_kernel(length * rate, ((c0 + m) * dt - t0) / length)
                _store_sample(profiles, j, c0 + m, _hermite_samples(w, a, b), rate)


@nb.njit(cache=True, inline="always")
def _at_node(derivatives, o):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Column o of ``derivatives`` (6, outputs) as a tuple (held in registers by :func:`_hermite_samples`)."""
    return (derivatives[0, o], derivatives[1, o], derivatives[2, o], derivatives[3, o], derivatives[4, o],
            derivatives[5, o])  # fmt: skip


@nb.njit(cache=True, inline="always")
def _store_sample(profiles, j, c, values, rate):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """e and its first three derivatives in T, ``values``, into column c of joint j's profile, in seconds (``rate``
    = 1 / sigma)."""
    profiles[j, 0, c] = values[0]
    profiles[j, 1, c] = values[1] * rate
    profiles[j, 2, c] = values[2] * (rate * rate)
    profiles[j, 3, c] = values[3] * (rate * rate * rate)


@nb.njit(cache=True, inline="always")
def _hermite_samples(w, a, b):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """e and its first three derivatives (in T) at one sample from the quintic Hermite weights ``w`` (6,) and the
    derivatives ``a``, ``b`` (6,) of e at the two nodes (tuples: held in registers)."""
    return (
        w[0] * a[0] + w[1] * a[1] + w[2] * a[2] + w[3] * b[0] + w[4] * b[1] + w[5] * b[2],
        w[0] * a[1] + w[1] * a[2] + w[2] * a[3] + w[3] * b[1] + w[4] * b[2] + w[5] * b[3],
        w[0] * a[2] + w[1] * a[3] + w[2] * a[4] + w[3] * b[2] + w[4] * b[3] + w[5] * b[4],
        w[0] * a[3] + w[1] * a[4] + w[2] * a[5] + w[3] * b[3] + w[4] * b[4] + w[5] * b[5],
    )


# ---------------------------------------------------------------------------------------------------------
# The smooth-onset (lagged) law, docs/lag_law.md: its Riccati system (eq. L10) and closed loop are written in
# mvreach.core.riccati.
# ---------------------------------------------------------------------------------------------------------


#: The lag law's step over :func:`tau_step` (before the lag's own shrinking, :func:`lag_tau_step`). Its
#: gains are smooth (the lag filters the command), so twice the paper's step keeps them within 1e-8 of a
#: tight solve (tests/core/test_lag_long.py) at half the cost of every curve built and walked.
LAG_STEP_FACTOR = 2.0


@nb.vectorize(["float64(float64, float64)"], cache=True)  # type: ignore[no-untyped-call]
def lag_tau_step_of(p0, lag_ratio):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """:func:`lag_tau_step` as a numpy ufunc, also callable on floats inside compiled kernels (the one rule)."""
    return LAG_STEP_FACTOR * tau_step_of(p0) * min(1.0, lag_ratio / (1.0 + lag_ratio))


def lag_tau_step(p0: FloatArray | float, lag_ratio: FloatArray | float) -> FloatArray:
    """Largest accurate Runge-Kutta step in dimensionless time for the lag law (``lag_ratio = lag / s``).

    The lagged acceleration relaxes at rate ``1 + s / lag``, so the step of :func:`tau_step` shrinks with
    ``lag / s`` once that is below one.
    """
    step: FloatArray = np.asarray(lag_tau_step_of(np.asarray(p0, dtype=float), np.asarray(lag_ratio, dtype=float)))
    return step


#: Status of a lag-law integration whose normalised Riccati states stopped being finite and positive (see
#: :func:`mvreach.core.riccati.lag_breaks_down`, a safeguard that no known case reaches).
BROKE_DOWN = 2


def lag_breakdown_message(sigma: float, lag: float, duration: float, tau: float | None = None) -> str:
    """The ValueError text for a lag motion longer than its Riccati states hold
    (:func:`mvreach.core.riccati.lag_breaks_down`); ``tau`` is the dimensionless time t / sigma where they
    break, when known."""
    where = "before t = 0" if tau is None else f"at t = {tau * sigma:.3g} s"
    return (
        f"lag = {lag:g} s is long against sigma = {sigma:g} (lag / sigma = {lag / sigma:g}) for duration = "
        f"{duration:g} s: the lag law's normalised Riccati states lose positive definiteness (a numerical "
        f"instability) {where}, so its gains are not reliable there; use a shorter duration, a larger sigma "
        "or a shorter lag"
    )


@nb.njit(cache=True)
def lag_riccati(node_t, s, p0, c0, inv_lag, buf):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
    """Integrate the normalised lag Riccati system backward over ascending nodes ``node_t`` [s].

    ``s`` is sigma, ``p0 = s^2 a / b``, ``c0 = c / (a s^4) >= 0`` and ``inv_lag = s / lag``; ``buf`` (N, 6)
    receives (Q11, Q12, Q13, Q22, Q23, log P33) at every node, from P(t_f) of eq. L11
    (:func:`mvreach.core.riccati.lag_terminal`), each step put back on the invariant of eq. L12
    (:func:`mvreach.core.riccati.lag_on_invariant`). Returns the largest node index where the states broke down
    (:func:`mvreach.core.riccati.lag_breaks_down`), or -1.
    """
    n_nodes = node_t.shape[0]
    y, log_det0 = lag_terminal(p0, c0, inv_lag), lag_log_det0(p0, c0)
    for c in range(LAG_STATES):
        buf[n_nodes - 1, c] = y[c]
    broken = -1
    for i in range(n_nodes - 2, -1, -1):
        y = rk4_step(lag_rhs, y, (node_t[i + 1] - node_t[i]) / s, 0.0, 0.0, 0.0, inv_lag)
        y = lag_projected(y, (node_t[n_nodes - 1] - node_t[i]) / s, log_det0, inv_lag)
        for c in range(LAG_STATES):
            buf[i, c] = y[c]
        if broken < 0 and lag_breaks_down(y):
            broken = i
    return broken


@nb.njit(cache=True)
def unit_motion_lag(node_t, s, p0, c0, inv_lag, state, buf, profile, outputs, first):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Noise-free motion of the lag law from ``state`` (3,) = (e, de/dT, d2e/dT2) at ``node_t[0]`` (1, 0, 0:
    at rest with zero acceleration at t = 0), on the nodes as :func:`unit_motions` takes them.

    Writes position, velocity [1/s], acceleration [1/s^2] and jerk [1/s^3] at node ``outputs[o]`` into
    ``profile[0:4, first + o]``; ``buf`` is (len(node_t), 6) scratch for :func:`lag_riccati`. Where the
    Riccati states break down (:func:`mvreach.core.riccati.lag_breaks_down`) the profile is NaN.
    """
    n_nodes = node_t.shape[0]
    if lag_riccati(node_t, s, p0, c0, inv_lag, buf) >= 0:
        profile[:, first:] = np.nan  # refused by the caller (sampling._finish)
        return
    relax = 1.0 + inv_lag
    y = (state[0], state[1], state[2])  # dimensionless: e, de/dT, d2e/dT2 with T = t / s
    out = 0
    slope_0 = lag_rhs(buf[0], 0.0, inv_lag)  # reverse-time slopes at nodes i (and i + 1 below)
    for i in range(n_nodes):
        q13_0, q23_0 = buf[i, 2], buf[i, 4]
        while out < outputs.shape[0] and outputs[out] == i:  # several outputs may share a node
            profile[0, first + out] = y[0]
            profile[1, first + out] = y[1] / s
            profile[2, first + out] = y[2] / (s * s)
            profile[3, first + out] = lag_motion_rhs(y, (q13_0, q23_0), relax)[2] / (s * s * s)
            out += 1
        if i == n_nodes - 1:
            break
        h = (node_t[i + 1] - node_t[i]) / s
        q13_1, q23_1 = buf[i + 1, 2], buf[i + 1, 4]
        # Q13, Q23 at the midpoint from their cubic Hermite interpolants (forward slopes: minus the reverse ones)
        slope_1 = lag_rhs(buf[i + 1], 0.0, inv_lag)
        q13_m = cubic_hermite_kernel(q13_0, -slope_0[2], q13_1, -slope_1[2], h, 0.5)
        q23_m = cubic_hermite_kernel(q23_0, -slope_0[4], q23_1, -slope_1[4], h, 0.5)
        slope_0 = slope_1
        y = rk4_step(lag_motion_rhs, y, h, (q13_0, q23_0), (q13_m, q23_m), (q13_1, q23_1), relax)
    return out
