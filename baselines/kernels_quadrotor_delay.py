"""Paper 002's expert's ``act``, written once: :meth:`baselines.quadrotor_delay.PredictorUDE.act` (and
:class:`~baselines.quadrotor_delay.OriginalUDE`, the same law without the predictor) runs :func:`predictor_ude_act`,
compiled with numba or, with kernels off (:func:`uavgym.kernels.enabled`) or ``use_kernel = False``, as this
Python source (:func:`uavgym.kernels.python_of`).

One copy at a time, channel by channel: the predictor's input history and prediction
(:class:`~baselines.quadrotor_delay.DiscretePredictor`, which holds the history and the matrices), the UDE's
filter state and the delayed histories r(t - h), u_w(t - h) (the arrays of two
:class:`uavgym.effects.delay.DelayLine` s, fed, read and advanced here with that class's arithmetic), the law (8) and the
physical input (the equations: the class docstring of :class:`~baselines.quadrotor_delay.PredictorUDE`).
``tests/test_expert_kernels.py`` checks it against a numpy writing of the same equations (to 1e-12: numpy's
``einsum`` sums and SIMD ``cos`` against left-to-right sums and the C library's).
"""

from __future__ import annotations

from uavgym.kernels import libm, njit

NO_THRUST = -1
"""``thrust`` when no channel is the thrust of (33)."""


@njit
def delay_feed_value(buffer, head, steps, i, c, x):
    """:meth:`~uavgym.effects.delay.DelayLine.feed` then :meth:`~uavgym.effects.delay.DelayLine.value` of one
    copy and channel: write ``x`` at the copy's head and return the value fed ``steps[i, c]`` periods ago (the
    caller advances the head, once per copy: :meth:`~uavgym.effects.delay.DelayLine.advance`)."""
    length = buffer.shape[1]
    buffer[i, head[i], c] = x
    return buffer[i, (head[i] - steps[i, c]) % length, c]


@njit
def predictor_ude_act(
    y, ref, last_input, first, fresh, pos_idx, rate_idx, b, trim, thrust, min_tilt, omega_c, Tf, a, F, M,
    Phi, Gamma, history_length, history, chi, u_w, tilt, prediction,
    r_buffer, r_head, r_steps, w_buffer, w_head, w_steps, u,
):
    """One ``act`` of every copy: predictor, UDE, law (8) and the physical input.

    :param y: delayed measurements (N, n_y)
    :param ref: reference (N, 3, m): value and two derivatives per channel
    :param last_input: physical input applied over the last period (N, m)
    :param first: copies whose episode starts now (N,) bool
    :param fresh: copies reset since the last call (N,) bool; cleared here
    :param pos_idx, rate_idx: each channel's position and rate in ``y`` (m,) int
    :param b, trim: nominal input gain and trim input per channel (m,)
    :param thrust: the thrust channel of (33), or :data:`NO_THRUST`
    :param min_tilt: the lower clip of cos(phi) cos(theta)
    :param omega_c, Tf, a: reference-model bandwidth, UDE filter time and exp(-Ts / T_f) per channel (m,)
    :param F, M: the gains of (9), (m, 2) and (m,)
    :param Phi, Gamma: the predictor's A_k^d (m, 2, 2) and input weights (m, L, 2)
    :param history_length: how many past inputs the predictor keeps (0: none)
    :param history: the predictor's input history (N, L, m), slot l = u_{k-1-l}; updated in place
    :param chi: the UDE filter state (N, m); u_w: -Delta_hat (N, m); tilt: the last cos(phi) cos(theta) (N,);
        prediction: x_hat_{k+d1} (N, m, 2): all updated in place
    :param r_buffer, r_head, r_steps, w_buffer, w_head, w_steps: the two DelayLines' buffers, heads and delays
    :param u: (N, m) output, the physical input
    """
    m = b.shape[0]
    for i in range(y.shape[0]):
        start = fresh[i] or first[i]
        fresh[i] = False
        # the predictor records u_{k-1}, as the linear input it gave (the thrust with the stored tilt)
        if history_length > 0:
            for s in range(history.shape[1] - 1, 0, -1):
                for c in range(m):
                    history[i, s, c] = history[i, s - 1, c]
            for c in range(m):
                if c == thrust:
                    history[i, 0, c] = last_input[i, c] * tilt[i] - trim[c]
                else:
                    history[i, 0, c] = last_input[i, c] - trim[c]
        if start:
            for s in range(history.shape[1]):
                for c in range(m):
                    history[i, s, c] = 0.0
            for c in range(m):
                chi[i, c] = y[i, rate_idx[c]] / b[c]
                for s in range(r_buffer.shape[1]):
                    r_buffer[i, s, c] = y[i, pos_idx[c]]
                    w_buffer[i, s, c] = 0.0
            r_head[i] = 0
            w_head[i] = 0
        if thrust != NO_THRUST:
            cos_tilt = libm.cos(y[i, 0]) * libm.cos(y[i, 1])
            tilt[i] = min_tilt if cos_tilt < min_tilt else cos_tilt  # np.maximum: a NaN stays NaN
        for c in range(m):
            pos, vel = y[i, pos_idx[c]], y[i, rate_idx[c]]
            for row in range(2):
                x = Phi[c, row, 0] * pos + Phi[c, row, 1] * vel
                if history_length > 0:
                    forced = 0.0
                    for s in range(Gamma.shape[1]):
                        forced = forced + Gamma[c, s, row] * history[i, s, c]
                    x = x + forced
                prediction[i, c, row] = x
            r = ref[i, 0, c]
            q = vel / b[c]
            u_w[i, c] = -((q - chi[i, c]) / Tf[c])
            r_old = delay_feed_value(r_buffer, r_head, r_steps, i, c, r)
            uw_old = delay_feed_value(w_buffer, w_head, w_steps, i, c, u_w[i, c])
            wc = omega_c[c]
            p = ((wc**2 * pos + 2.0 * wc * vel) - wc**2 * r_old) / b[c] - uw_old
            chi[i, c] = a[c] * chi[i, c] + (1.0 - a[c]) * (q - Tf[c] * p)
            v = (-(F[c, 0] * prediction[i, c, 0] + F[c, 1] * prediction[i, c, 1]) + M[c] * r) + u_w[i, c]
            u[i, c] = (v + trim[c]) / tilt[i] if c == thrust else v + trim[c]
        r_head[i] = (r_head[i] + 1) % r_buffer.shape[1]
        w_head[i] = (w_head[i] + 1) % w_buffer.shape[1]
