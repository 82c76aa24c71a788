"""External disturbances as batch-first effects."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from uavgym.effects.protocol import Effect
from uavgym.validation import require_nonnegative, require_positive, require_scale_range


def draw_amplitudes(amplitude: Sequence[float], scale: tuple[float, float], rng: np.random.Generator,
                    random_sign: bool = False) -> np.ndarray:
    """One copy's amplitudes (m,): the nominal ``amplitude`` times one U(lo, hi) factor per channel (no draw
    when ``scale`` is (1, 1)), then a random sign per channel when ``random_sign``."""
    a = np.asarray(amplitude, dtype=float)
    if tuple(scale) != (1.0, 1.0):
        a = a * rng.uniform(*scale, size=a.shape[0])
    if random_sign:
        a = a * rng.choice([-1.0, 1.0], size=a.shape[0])
    return a


def _fixed_sample(spec: Any) -> np.ndarray | None:
    """``spec.sample(rng)`` if it draws no random number (what every copy's reset gives), else None.

    Found by sampling from a generator and checking that its state did not move, so a spec that starts to draw
    numbers is never taken for a fixed one."""
    rng = np.random.default_rng(0)
    before = rng.bit_generator.state
    value = spec.sample(rng)
    return value if rng.bit_generator.state == before else None


class PerCopyParams:
    """The per-copy half of a random effect: one row ``params[i]`` of drawn parameters per copy, starting at
    ``nominal`` and redrawn by :meth:`reset` from the spec's ``sample(rng)``. Each effect's state subclasses
    it and adds its batch-first ``__call__``.

    :param spec: the frozen spec (has ``sample(rng) -> array shaped like nominal``)
    :param nominal: one copy's parameters before any reset
    :param num_envs: copies
    """

    def __init__(self, spec: Any, nominal: np.ndarray, num_envs: int) -> None:
        self.spec = spec
        nominal = np.asarray(nominal, dtype=float)
        self.params = np.tile(nominal, (num_envs,) + (1,) * nominal.ndim)
        self._fixed = _fixed_sample(spec)

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Redraw the parameters of the copies ``rows``, copy ``rows[j]`` from ``rngs[j]`` (a spec that draws
        nothing sets every row to its one sample, without a loop)."""
        if self._fixed is not None:
            self.params[np.asarray(rows, dtype=int)] = self._fixed
            return
        for rng, row in zip(rngs, rows):
            self.params[row] = self.spec.sample(rng)

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The effect (N, m) at the copies' times ``t`` (N,) (:class:`uavgym.effects.protocol.Effect`; of copies
        ``rows`` only, if given)."""
        raise NotImplementedError

    def rows_params(self, rows: np.ndarray | None) -> np.ndarray:
        """The parameters of copies ``rows`` (all when None)."""
        return self.params if rows is None else self.params[rows]

    def advance(self) -> None:
        """Nothing: a function of time has no state to move on."""

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """:meth:`value`, the call shape the fixed-wing env and the gust and fault states still use (they move to
        :meth:`value` when they are ported to :class:`uavgym.envs.batch.PlantBatch`)."""
        return self.value(t)


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """d_i(t) = A_i sin(w_i t + phi_i), one sinusoid per channel, with optional per-copy randomisation.

    Paper 000 uses d = [0.5 sin t, 0.3 cos 0.5t, 0.4 sin 0.8t] N m, i.e. A = [0.5, 0.3, 0.4],
    w = [1, 0.5, 0.8] rad/s, phi = [0, pi/2, 0] rad.

    :param amplitude: nominal amplitudes A (input units, e.g. N m), one per channel
    :param frequency: nominal angular frequencies w (rad/s)
    :param phase: nominal phases phi (rad)
    :param amplitude_scale: (lo, hi): each copy's A_i is the nominal times U(lo, hi)
    :param frequency_scale: (lo, hi): each copy's w_i is the nominal times U(lo, hi)
    :param random_phase: if True, each copy's phi_i is drawn from U(0, 2 pi) instead of the nominal
    """

    amplitude: tuple[float, ...]
    frequency: tuple[float, ...]
    phase: tuple[float, ...]
    amplitude_scale: tuple[float, float] = (1.0, 1.0)
    frequency_scale: tuple[float, float] = (1.0, 1.0)
    random_phase: bool = False

    def __post_init__(self) -> None:
        m = len(self.amplitude)
        if len(self.frequency) != m or len(self.phase) != m:
            raise ValueError("amplitude, frequency and phase must have one entry per channel")
        for name in ("amplitude_scale", "frequency_scale"):
            require_scale_range(name, getattr(self, name))

    @property
    def channels(self) -> int:
        return len(self.amplitude)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's parameters, shape (3, m): rows amplitude, frequency, phase."""
        a = draw_amplitudes(self.amplitude, self.amplitude_scale, rng)
        w = np.asarray(self.frequency, dtype=float)
        ph = np.asarray(self.phase, dtype=float)
        m = self.channels
        if self.frequency_scale != (1.0, 1.0):
            w = w * rng.uniform(*self.frequency_scale, size=m)
        if self.random_phase:
            ph = rng.uniform(0.0, 2.0 * np.pi, size=m)
        return np.stack([a, w, ph])


def sinusoid(amplitude, frequency, phase, t):
    """One sinusoid of :class:`SinusoidalDisturbance` at time t (s), elementwise (floats or arrays):
    a sin(w t + phi), amplitude a, angular frequency w (rad/s), phase phi (rad)."""
    return amplitude * np.sin(frequency * t + phase)


class SinusoidalDisturbanceState(PerCopyParams):
    """Per-copy parameters (3, m) of a :class:`SinusoidalDisturbance` for N copies, evaluated batch-first."""

    def __init__(self, spec: SinusoidalDisturbance, num_envs: int) -> None:
        super().__init__(spec, np.zeros((3, spec.channels)), num_envs)

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """d(t) of shape (N, m) for the copies' times ``t`` of shape (N,) (of copies ``rows`` only, if given)."""
        p = self.rows_params(rows)
        return sinusoid(p[:, 0], p[:, 1], p[:, 2], t[:, None])


@dataclass(frozen=True)
class PowerSinusoidSum:
    """d_c(t) = g_c [sum_j a_j sin^(p_j)(s_c w_j t + phi_j + delta_c) + b exp(-t / tau)], the same sum on
    every channel c, with optional per-copy gains g_c, frequency factors s_c and phase shifts delta_c.

    Paper 003's lumped disturbance D = 0.5 sin t + 0.5 sin^3 t + 0.5 cos^3 t + 0.001 e^-t, "added to every
    channel": terms a = (0.5, 0.5, 0.5), w = (1, 1, 1) rad/s, phi = (0, 0, pi/2) (cos = sin shifted by pi/2),
    p = (1, 3, 3), b = 0.001, tau = 1 s, and g_c = 1 on each of the channels.

    :param amplitude: a_j of each term (input units per unit gain)
    :param frequency: w_j (rad/s)
    :param phase: phi_j (rad)
    :param power: p_j, positive odd integers (so the sign of the sine survives)
    :param channels: number of channels the sum is applied to
    :param gain: nominal g_c per channel (defaults to 1 on each)
    :param decay_amplitude: b
    :param decay_time: tau (s), > 0
    :param gain_scale: (lo, hi): each copy's g_c is the nominal times U(lo, hi), per channel
    :param frequency_scale: (lo, hi): each copy's s_c is U(lo, hi), per channel
    :param random_phase: if True, each copy's delta_c is U(0, 2 pi) per channel (else 0)
    """

    amplitude: tuple[float, ...]
    frequency: tuple[float, ...]
    phase: tuple[float, ...]
    power: tuple[int, ...]
    channels: int
    gain: tuple[float, ...] | None = None
    decay_amplitude: float = 0.0
    decay_time: float = 1.0
    gain_scale: tuple[float, float] = (1.0, 1.0)
    frequency_scale: tuple[float, float] = (1.0, 1.0)
    random_phase: bool = False

    def __post_init__(self) -> None:
        k = len(self.amplitude)
        if len(self.frequency) != k or len(self.phase) != k or len(self.power) != k:
            raise ValueError("amplitude, frequency, phase and power must have one entry per term")
        if any(int(p) != p or p < 1 or p % 2 == 0 for p in self.power):
            raise ValueError(f"power must hold positive odd integers, got {self.power!r}")
        if not (isinstance(self.channels, int) and self.channels >= 1):
            raise ValueError(f"channels must be a positive integer, got {self.channels!r}")
        if self.gain is not None and len(self.gain) != self.channels:
            raise ValueError(f"gain must have {self.channels} entries, got {self.gain!r}")
        require_positive("decay_time", self.decay_time)
        for name in ("gain_scale", "frequency_scale"):
            require_scale_range(name, getattr(self, name))

    def nominal_gain(self) -> np.ndarray:
        return np.ones(self.channels) if self.gain is None else np.asarray(self.gain, dtype=float)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's parameters, shape (3, channels): rows gain, frequency factor, phase shift."""
        c = self.channels
        g = self.nominal_gain()
        s = np.ones(c)
        d = np.zeros(c)
        if self.gain_scale != (1.0, 1.0):
            g = g * rng.uniform(*self.gain_scale, size=c)
        if self.frequency_scale != (1.0, 1.0):
            s = rng.uniform(*self.frequency_scale, size=c)
        if self.random_phase:
            d = rng.uniform(0.0, 2.0 * np.pi, size=c)
        return np.stack([g, s, d])

    def kernel_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, float]:
        """The sum's terms as the compiled kernels take them: a_j, w_j, phi_j (float), p_j (int64), b, tau."""
        return (
            np.asarray(self.amplitude, dtype=float), np.asarray(self.frequency, dtype=float),
            np.asarray(self.phase, dtype=float), np.asarray(self.power, dtype=np.int64),
            float(self.decay_amplitude), float(self.decay_time),
        )

    def evaluate(self, t: np.ndarray, params: np.ndarray) -> np.ndarray:
        """d(t) of shape (N, channels) for times (N,) and per-copy parameters (N, 3, channels)."""
        g, s, d = params[:, 0], params[:, 1], params[:, 2]
        total = self.decay_amplitude * np.exp(-t / self.decay_time)[:, None] * np.ones_like(g)
        for a, w, ph, p in zip(self.amplitude, self.frequency, self.phase, self.power):
            total = total + a * np.sin(s * w * t[:, None] + ph + d) ** int(p)
        return g * total


class PowerSinusoidSumState(PerCopyParams):
    """Per-copy parameters (3, m) of a :class:`PowerSinusoidSum` for N copies, evaluated batch-first."""

    def __init__(self, spec: PowerSinusoidSum, num_envs: int) -> None:
        nominal = np.zeros((3, spec.channels))
        nominal[0], nominal[1] = spec.nominal_gain(), 1.0
        super().__init__(spec, nominal, num_envs)

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """d(t) of shape (N, channels) for the copies' times ``t`` of shape (N,) (of ``rows`` only, if given)."""
        return self.spec.evaluate(t, self.rows_params(rows))


@dataclass(frozen=True)
class StepDisturbance:
    """d_i(t) = A_i for t >= t_i, else 0: input load disturbances (paper 002, Fig. 3 and Sec. IV-C).

    :param amplitude: step heights A_i (input units), one per channel
    :param time: step instants t_i (s), one per channel or one for all
    :param amplitude_scale: (lo, hi): each copy's A_i is the nominal times U(lo, hi) (one factor per channel)
    """

    amplitude: tuple[float, ...]
    time: float | tuple[float, ...] = 0.0
    amplitude_scale: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        t = np.asarray(self.time, dtype=float)
        if t.ndim > 0 and t.shape != (len(self.amplitude),):
            raise ValueError("time must be one instant or one per channel")
        require_scale_range("amplitude_scale", self.amplitude_scale)

    @property
    def channels(self) -> int:
        return len(self.amplitude)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One copy's step heights, shape (m,)."""
        return draw_amplitudes(self.amplitude, self.amplitude_scale, rng)


def step_value(height, time, t):
    """The step of :class:`StepDisturbance` at time t (s), elementwise (floats or arrays): the height A from its
    instant t_s on, within 1e-12 s (so a step at a period's start is on in that period), else 0:
    (t >= t_s - 1e-12) A. A step at t_s = inf of height 0 is no step: what a kernel reads for a scenario
    without one."""
    return (t >= time - 1e-12) * height


class StepDisturbanceState(PerCopyParams):
    """Per-copy step heights (m,) of a :class:`StepDisturbance` for N copies, evaluated batch-first."""

    def __init__(self, spec: StepDisturbance, num_envs: int) -> None:
        super().__init__(spec, np.asarray(spec.amplitude, dtype=float), num_envs)
        self.time = np.broadcast_to(np.asarray(spec.time, dtype=float), (spec.channels,))

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """d(t) of shape (N, m) for times ``t`` of shape (N,) (of copies ``rows`` only, if given)."""
        return step_value(self.rows_params(rows), self.time[None, :], t[:, None])


def step_kernel_args(steps: StepDisturbanceState | None, num_envs: int) -> tuple[np.ndarray, np.ndarray]:
    """What a compiled kernel reads of a step disturbance of 3 channels: the per-copy heights (N, 3), updated in
    place by its resets, and the instants (3,) (s); without a step (``steps`` None), heights 0 at t = inf."""
    if steps is None:
        return np.zeros((num_envs, 3)), np.full(3, np.inf)
    return steps.params, steps.time.astype(float)


@dataclass(frozen=True)
class FilteredWhiteNoise:
    """Wind gusts as low-pass filtered white noise (paper 002, Sec. IV-B: "a white noise signal through a
    low-pass filter"), one independent channel per input.

    The filter is 1/(tau s + 1) driven by white noise, sampled exactly at the control period Ts (an
    Ornstein-Uhlenbeck process): g_{k+1} = a g_k + sigma sqrt(1 - a^2) n_k, a = exp(-Ts / tau),
    n_k ~ N(0, 1), so sigma is the stationary standard deviation. The gust is held over each period. The
    filter starts at g_0 = 0 at reset and runs from t = 0; its output is applied only inside
    [t_on, t_off).

    The paper gives neither the filter nor the intensity. **Our choice** (docs/MODELS.md, paper 002):
    tau = 0.2 s and a stationary standard deviation of 1 rad/s^2 of angular acceleration, i.e. about
    +-2 rad/s^2 (two sigma); scenarios convert it to their input units.

    :param sigma: stationary standard deviation per channel (input units)
    :param time_constant: tau (s), > 0
    :param t_on: gusts start (s)
    :param t_off: gusts end (s); None = never
    :param sigma_scale: (lo, hi): each copy's sigma is the nominal times U(lo, hi) (one factor per copy)
    """

    sigma: tuple[float, ...]
    time_constant: float = 0.2
    t_on: float = 0.0
    t_off: float | None = None
    sigma_scale: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        require_positive("time_constant (s)", self.time_constant)
        require_nonnegative("sigma", self.sigma)
        require_scale_range("sigma_scale", self.sigma_scale)

    @property
    def channels(self) -> int:
        return len(self.sigma)


class FilteredWhiteNoiseState:
    """Per-copy gust filters of a :class:`FilteredWhiteNoise` for N copies.

    Each copy owns a generator seeded at reset from that copy's generator (one draw), so copy i of a vector
    env and a single env seeded alike see the same gusts. Noise is drawn in blocks of :attr:`BLOCK` periods
    per copy, so the per-step cost does not grow with a Python loop over the copies.

    :param spec: the gust spec
    :param num_envs: copies N
    :param period: control period Ts (s)
    """

    BLOCK = 256

    def __init__(self, spec: FilteredWhiteNoise, num_envs: int, period: float) -> None:
        self.spec, self.period = spec, period
        m = spec.channels
        self.a = float(np.exp(-period / spec.time_constant))
        self.gain = float(np.sqrt(1.0 - self.a**2))
        self.sigma = np.tile(np.asarray(spec.sigma, dtype=float), (num_envs, 1))
        self.state = np.zeros((num_envs, m))
        self.noise = np.zeros((num_envs, self.BLOCK, m))
        self.index = np.zeros(num_envs, dtype=np.int64)
        self.rngs: list[np.random.Generator | None] = [None] * num_envs
        self._rows = np.arange(num_envs)

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Restart the filters of copies ``rows`` at zero, with fresh noise from ``rngs[j]``."""
        for rng, row in zip(rngs, rows):
            scale = rng.uniform(*self.spec.sigma_scale) if self.spec.sigma_scale != (1.0, 1.0) else 1.0
            self.sigma[row] = np.asarray(self.spec.sigma, dtype=float) * scale
            child = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
            self.rngs[row] = child
            self.noise[row] = child.standard_normal((self.BLOCK, self.spec.channels))
            self.index[row] = 0
            self.state[row] = 0.0

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The gust (N, m) held over the period that starts at times ``t`` (N,) (zero outside the window; of
        copies ``rows`` only, if given)."""
        on = t >= self.spec.t_on - 1e-12
        if self.spec.t_off is not None:
            on &= t < self.spec.t_off - 1e-12
        gust = self.sigma * self.state
        return np.where(on[:, None], gust if rows is None else gust[rows], 0.0)

    def advance(self) -> None:
        """Move every filter one control period on (call once per step, after :meth:`value`)."""
        n = self.noise[self._rows, self.index]
        self.state = self.a * self.state + self.gain * n
        self.index += 1
        for row in np.nonzero(self.index >= self.BLOCK)[0]:
            self.noise[row] = self.rngs[row].standard_normal((self.BLOCK, self.spec.channels))
            self.index[row] = 0


class SummedDisturbanceState:
    """The sum d(t) = sum_k d_k(t) of effects on the same channels (a scenario's disturbance plus a held-out
    step, say); itself an :class:`~uavgym.effects.protocol.Effect`. ``reset`` resets the parts in order, so
    each part draws what it draws alone.

    :param parts: the effects, each with ``reset(rngs, rows)``, ``value(t) -> (N, m)`` and ``advance()``
    """

    def __init__(self, parts: Sequence[Effect]) -> None:
        self.parts = list(parts)

    def reset(self, rngs: Sequence[np.random.Generator], rows: Sequence[int]) -> None:
        """Redraw every part's parameters of the copies ``rows``, part by part."""
        for part in self.parts:
            part.reset(rngs, rows)

    def value(self, t: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """d(t) of shape (N, m) for the copies' times ``t`` of shape (N,) (of copies ``rows`` only, if given)."""
        total = self.parts[0].value(t, rows)
        for part in self.parts[1:]:
            total = total + part.value(t, rows)
        return total

    def advance(self) -> None:
        """Every part one control period on."""
        for part in self.parts:
            part.advance()


def with_step(state: Effect | None, step: StepDisturbance | None, num_envs: int) -> Effect | None:
    """``state`` with the step disturbance ``step`` added (a :class:`SummedDisturbanceState`), the step alone
    when ``state`` is None, or ``state`` itself when ``step`` is None."""
    if step is None:
        return state
    steps = StepDisturbanceState(step, num_envs)
    return steps if state is None else SummedDisturbanceState([state, steps])
