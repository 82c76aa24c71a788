"""The controller protocol: what every policy looks like to envs, wrappers and the evaluator.

A controller is built for one env (it reads the env's :class:`ControlSpec`: sample time, input limits and
the *nominal* plant model it may use) and then sees only :class:`Measurement` objects, never the hidden
state. Everything is batch-first: a controller built for ``num_envs = N`` keeps N copies of its internal
state and returns N inputs at once; the single env is the case N = 1.

Experts in ``baselines/`` and trained policies from ``agents/`` both satisfy :class:`Controller`, so the
evaluator runs them alike.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class Measurement:
    """What a real vehicle knows at one control instant, for N copies.

    :param t: time (s), shape (N,)
    :param y: measured outputs, shape (N, n_y) (for the attitude plant: [phi, theta, psi, p, q, r] in rad,
        rad/s)
    :param reference: reference and its derivatives, shape (N, 3, n_r): value, first and second derivative
    :param last_input: the input applied (after saturation) over the previous control period, shape
        (N, n_u), physical units (zeros at the first step)
    :param first: True for copies whose episode starts at this measurement, shape (N,)
    """

    t: np.ndarray
    y: np.ndarray
    reference: np.ndarray
    last_input: np.ndarray
    first: np.ndarray

    @property
    def num_envs(self) -> int:
        return int(self.t.shape[0])

    def check_shapes(self, who: str, num_envs: int, outputs: int | None, channels: int, inputs: int) -> None:
        """Refuse a measurement that is not of ``num_envs`` copies with ``outputs`` measured outputs (None: any),
        a reference of ``channels`` channels and ``inputs`` inputs, in one line naming ``who`` and the shapes.

        :raises ValueError: a shape that does not fit
        """
        n = num_envs
        if ((outputs is not None and self.y.shape != (n, outputs)) or self.y.shape[0] != n
                or self.reference.shape != (n, 3, channels) or self.last_input.shape != (n, inputs) or self.first.shape != (n,)):
            raise ValueError(f"{who} was built for {n} copies; got a measurement with y {self.y.shape}, reference "
                             f"{self.reference.shape}, last_input {self.last_input.shape}, first {self.first.shape}")


@dataclass(frozen=True)
class ControlSpec:
    """What an env tells its controllers: sample time, input limits and the nominal model.

    :param dt: control period (s)
    :param input_low: lower input limit per channel (physical units)
    :param input_high: upper input limit per channel (physical units)
    :param model: the nominal plant parameters a model-based controller may use (a plant's params
        dataclass). In randomised scenarios the plant differs from it; the controller is not told.
    :param input_names: one name per input channel, for tables and plots
    :param observe: the env's observation function, ``observe(measurement) -> (N, n_obs)`` float32, so a
        learned controller can rebuild the observation its policy was trained on from a measurement
    :param observation_size: length of the env's flat observation (what ``observe`` returns per copy)
    """

    dt: float
    input_low: np.ndarray
    input_high: np.ndarray
    model: Any
    input_names: tuple[str, ...]
    observe: Callable[[Measurement], np.ndarray] | None = None
    observation_size: int = 0

    @property
    def num_inputs(self) -> int:
        return int(np.asarray(self.input_high).shape[0])

    def normalize(self, u: np.ndarray) -> np.ndarray:
        """Map physical inputs onto [-1, 1] (affinely, limits onto +-1)."""
        lo, hi = np.asarray(self.input_low), np.asarray(self.input_high)
        return 2.0 * (u - lo) / (hi - lo) - 1.0

    def denormalize(self, a: np.ndarray) -> np.ndarray:
        """Map normalised actions in [-1, 1] onto physical inputs."""
        lo, hi = np.asarray(self.input_low), np.asarray(self.input_high)
        return lo + 0.5 * (a + 1.0) * (hi - lo)


@runtime_checkable
class Controller(Protocol):
    """Every policy: ``reset`` at episode start, then ``act`` once per control period."""

    def reset(self, seed: int | None = None, mask: np.ndarray | None = None) -> None:
        """Clear the internal state of all copies, or only of those where ``mask`` (N,) is True."""

    def act(self, measurement: Measurement) -> np.ndarray:
        """Physical input of shape (N, n_u) for the N copies in ``measurement`` (before saturation)."""


class Restarts:
    """Which copies of a batch-first controller start over at their next measurement: those named by the
    controller's ``reset`` (all copies at construction) and those whose measurement says ``first`` (a vector
    env's autoreset). The one place that rule lives; every controller in ``baselines`` holds one.

    :param num_envs: copies
    """

    def __init__(self, num_envs: int) -> None:
        self.pending = np.ones(num_envs, dtype=bool)
        """Copies reset since the last :meth:`take` (N,); a compiled controller may read and clear it."""

    def request(self, mask: np.ndarray | None = None) -> None:
        """Mark all copies (or those where ``mask`` (N,) is True) to start over at the next measurement."""
        self.pending[:] = True if mask is None else (self.pending | np.asarray(mask, dtype=bool))

    def take(self, first: np.ndarray) -> np.ndarray:
        """The copies that start at this measurement (N,) bool (pending or ``first``); clears the pending ones."""
        start = self.pending | first
        self.pending[:] = False
        return start


ControllerFactory = Callable[[ControlSpec, int], Controller]
"""``factory(spec, num_envs) -> Controller``: how controllers are named and built."""


def import_object(target: str) -> Any:
    """The object ``"package.module:attribute"`` or ``"path/to/file.py:attribute"`` names (the module imported,
    the file loaded once per path); a ValueError names a module, file or attribute that is not there.

    :param target: ``module:attribute`` or ``file.py:attribute``
    """
    if not isinstance(target, str) or ":" not in target:
        raise ValueError(f"expected 'module:attribute' or 'file.py:attribute', got {target!r}")
    where, attr = target.rsplit(":", 1)
    if where.endswith(".py"):
        module = _load_file(Path(where))
    else:
        try:
            module = importlib.import_module(where)
        except ModuleNotFoundError as err:
            raise ValueError(f"cannot import {where!r} (from {target!r}): {err}") from None
    try:
        return getattr(module, attr)
    except AttributeError:
        raise ValueError(f"{where!r} has no attribute {attr!r} (from {target!r})") from None


def _load_file(path: Path) -> ModuleType:
    """A Python file as a module, loaded once per resolved path (kept in ``sys.modules``)."""
    path = path.expanduser().resolve()
    if not path.is_file():
        raise ValueError(f"no file {str(path)!r}")
    name = "uavgym_user_" + hashlib.sha256(str(path).encode()).hexdigest()[:16]
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[name]
            raise
    return sys.modules[name]


def resolve(target: str | ControllerFactory) -> ControllerFactory:
    """Resolve ``"package.module:attribute"`` (or ``"file.py:attribute"``) to the object it names (imported
    lazily), or pass a callable.

    Registered residual envs name their expert this way, so ``import uavgym`` imports no controller
    package while ``gym.make`` still builds one.
    """
    if callable(target):
        return target
    if not isinstance(target, str) or ":" not in target:
        raise ValueError(f"expected a callable or 'module:attribute', got {target!r}")
    return import_object(target)
