"""The reward every tracking env computes: bounded per step, so that no episode pays for ending early.

    q    = mean_i (e_i / s_i)^2                                    (errors e, per-axis scales s)
    b(q) = q / (1 + q)            ("rational", the default)   or   1 - exp(-q)   ("exponential")
    c(e) = [ b(q) + b(q / k^2) ] / 2                               (fine scale s, coarse scale k s)
    r    = 1 - [ c(e) + effort * E + saturation * S ] / (1 + effort + saturation)   while flying
    r    = -termination_penalty                                                    on the step that ends it

``E`` is the mean squared normalised applied input (clipped to [0, 1]) and ``S`` the fraction of input
channels at their limit. Every step alive earns ``r`` in [0, 1] and the terminating step earns
``-termination_penalty <= 0``, so from any state, flying on is worth at least as much as ending the
episode: a learner is never paid to crash (the rule of the issue "rewards that cannot pay for crashing";
the bonus form is the one of e.g. Hwangbo et al., "Control of a Quadrotor with Reinforcement Learning",
RA-L 2017, who also keep every step's reward positive for this reason).

The error scale ``s`` of each env is the paper's expert's own steady-state RMS error per axis on the env's
``randomized`` scenario (``python benchmarks/error_scales.py`` measures it; each env states its numbers),
so the fine term is 0.5 where the expert sits after its transient, and errors much smaller than the
expert's, the ones a residual must remove, still change the reward. The coarse term (``k = 100`` times the
scale, our choice) keeps a slope where the fine term is flat: without it, a policy that drifts a few
centimetres from a millimetre-accurate expert would see the same reward wherever it goes.
"""

from __future__ import annotations

from dataclasses import dataclass
import numpy as np

from uavgym.validation import require_nonnegative, require_positive

ERROR_SHAPES = ("rational", "exponential")


@dataclass(frozen=True)
class TrackingReward:
    """Weights of the bounded tracking reward (see the module docstring for the formula).

    :param error_scale: error that gives ``b = 0.5`` (rational) per axis, in the error's units (m, rad);
        one number for every axis or one per axis
    :param coarse_factor: ``k``, the coarse term's scale as a multiple of ``error_scale``
    :param effort: weight of the mean squared normalised input ``E``
    :param saturation: weight of the fraction of saturated channels ``S``
    :param termination_penalty: the (non-negative) cost of the step that ends an episode early
    :param error_shape: ``"rational"`` (q / (1 + q)) or ``"exponential"`` (1 - exp(-q))
    """

    error_scale: float | tuple[float, ...] = 0.05
    coarse_factor: float = 100.0
    effort: float = 0.01
    saturation: float = 0.1
    termination_penalty: float = 1.0
    error_shape: str = "rational"

    def __post_init__(self) -> None:
        try:
            scales = np.atleast_1d(np.asarray(self.error_scale, dtype=float))
        except (TypeError, ValueError):
            raise ValueError(f"error_scale must be a number or a sequence of numbers, got {self.error_scale!r}") from None
        if scales.ndim != 1 or scales.size == 0:
            raise ValueError(f"error_scale must be a number or a non-empty sequence of numbers, got {self.error_scale!r}")
        for s in scales:
            require_positive("error_scale", float(s))
        if isinstance(self.error_scale, (list, np.ndarray)):
            object.__setattr__(self, "error_scale", tuple(float(s) for s in scales))
        object.__setattr__(self, "_scales", scales)
        if self.error_shape not in ERROR_SHAPES:
            raise ValueError(f"error_shape must be one of {ERROR_SHAPES}, got {self.error_shape!r}")
        require_positive("coarse_factor", self.coarse_factor)
        for name in ("effort", "saturation", "termination_penalty"):
            require_nonnegative(name, getattr(self, name))

    @property
    def scales(self) -> np.ndarray:
        """The error scale as an array: shape (1,) for one number, (k,) per axis."""
        return self._scales

    def error_cost(self, error: np.ndarray) -> np.ndarray:
        """c(e) in [0, 1) per copy for errors of shape (N, k); non-finite errors cost 1."""
        scales = self._checked_scales(error)
        with np.errstate(all="ignore"):
            q = np.mean((error / scales) ** 2, axis=1)
        q = np.where(np.isfinite(q), q, np.inf)
        return 0.5 * (self._bounded(q) + self._bounded(q / self.coarse_factor**2))

    def _bounded(self, q: np.ndarray) -> np.ndarray:
        return 1.0 - 1.0 / (1.0 + q) if self.error_shape == "rational" else -np.expm1(-q)

    def __call__(
        self, error: np.ndarray, effort: np.ndarray, saturated: np.ndarray, code: np.ndarray
    ) -> np.ndarray:
        """The reward of one control period per copy.

        :param error: tracking errors after the step (N, k)
        :param effort: mean squared normalised applied input (N,) (clipped to [0, 1] here)
        :param saturated: which input channels were at their limit (N, m) bool
        :param code: termination code (N,): 0 while flying, > 0 on the step that ends the episode

        Runs the compiled twin (:mod:`uavgym.kernels.reward`) when kernels are on, :meth:`numpy_reward` else.
        """
        from uavgym import kernels

        if not kernels.enabled():
            return self.numpy_reward(error, effort, saturated, code)
        from uavgym.kernels.reward import tracking_reward

        out = np.empty(error.shape[0])
        tracking_reward(
            error, self._checked_scales(error), effort, saturated, code, self.coarse_factor, self.error_shape == "rational", self.effort,
            self.saturation, self.termination_penalty, out,
        )
        return out

    def of_inputs(
        self, error: np.ndarray, applied: np.ndarray, trim: np.ndarray, half: np.ndarray, saturated: np.ndarray,
        code: np.ndarray,
    ) -> np.ndarray:
        """:meth:`__call__` with the effort of the applied inputs: E = mean_j (((u_j - trim_j) / half_j)^2).

        :param applied: the inputs held over the period (N, m); ``trim`` and ``half`` (m,): the input that
            costs nothing and the half-width of the input range
        """
        from uavgym import kernels

        if not kernels.enabled():
            normalized = (applied - trim) / half
            return self.numpy_reward(error, (normalized * normalized).sum(axis=1) / normalized.shape[1], saturated, code)
        from uavgym.kernels.reward import tracking_reward_of_inputs

        out = np.empty(error.shape[0])
        tracking_reward_of_inputs(
            error, self._checked_scales(error), applied, trim, half, saturated, code, self.coarse_factor,
            self.error_shape == "rational", self.effort, self.saturation, self.termination_penalty, out,
        )
        return out

    def _checked_scales(self, error: np.ndarray) -> np.ndarray:
        scales = self._scales
        if scales.size not in (1, error.shape[1]):
            raise ValueError(f"error_scale has {scales.size} entries for an error of {error.shape[1]} axes")
        return scales

    def numpy_reward(
        self, error: np.ndarray, effort: np.ndarray, saturated: np.ndarray, code: np.ndarray
    ) -> np.ndarray:
        """:meth:`__call__` in numpy (the specification of :func:`uavgym.kernels.reward.tracking_reward`)."""
        cost = (
            self.error_cost(error)
            + self.effort * np.clip(np.nan_to_num(effort, nan=1.0), 0.0, 1.0)
            + self.saturation * (saturated.sum(axis=1) / saturated.shape[1])
        )
        alive = 1.0 - cost / ((1.0 + self.effort) + self.saturation)
        return np.where(code > 0, -self.termination_penalty, alive)
