"""The manifest: one :class:`PlantSpec` per plant, from which everything that lists the plants is made.

``import uavgym`` registers each plant's two ids from it (:meth:`PlantSpec.register`); ``baselines.EXPERTS``
(the controllers per env id), ``baselines.reproduction.PAPERS`` (the reproductions), the contract tests'
tables and the benchmarks' lists of ids are read from :data:`PLANTS`. A plant is its own files (plant,
scenarios, env, kernel, controllers, reproduction, tests) plus one entry here.

Every field is data (module paths as strings), so this module imports nothing above :mod:`uavgym`: the
controllers and reproductions named here live in ``baselines`` and are imported only by those who run them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from gymnasium.envs.registration import register, registry


@dataclass(frozen=True)
class PlantSpec:
    """One plant: its ids, the paper it reproduces, its env, scenarios, controllers and reproduction.

    :param name: the plant's module name, used in ``uavgym/plants``, ``scenarios``, ``envs``, ``kernels`` and
        ``baselines`` (``quadrotor_attitude``)
    :param env_id: its plain Gymnasium id (``uavgym/QuadrotorAttitude-v0``); the residual id is derived
    :param env: its single env class as ``"module:Class"``
    :param paper: the paper's three-digit number (``"000"``)
    :param title: one line on the plant and the paper, for ``uavgym reproduce`` and ``uavgym list``
    :param experts: controller name -> ``"module:Class"``, the paper's expert first under ``"paper"`` (the
        residual id's expert); the others are its rivals
    :param reproduction: the module of the paper's reproduction (``baselines.reproduction.paper000``)
    :param doc: where the equations and our choices are written down (a heading of docs/MODELS.md)
    """

    name: str
    env_id: str
    env: str
    paper: str
    title: str
    experts: Mapping[str, str]
    reproduction: str
    doc: str

    def __post_init__(self) -> None:
        if not self.env_id.endswith("-v0") or "-Residual-" in self.env_id:
            raise ValueError(f"{self.name}: a plain env id ends in -v0 and is not a residual id, got {self.env_id!r}")
        if next(iter(self.experts), None) != "paper":
            raise ValueError(f"{self.name}: the first controller must be the paper's expert, named 'paper'")
        if not (len(self.paper) == 3 and self.paper.isdigit()):
            raise ValueError(f"{self.name}: paper must be three digits, got {self.paper!r}")

    @property
    def residual_id(self) -> str:
        """The id with the paper's expert in the loop (``...-Residual-v0``)."""
        return self.env_id.removesuffix("-v0") + "-Residual-v0"

    @property
    def scenarios(self) -> str:
        """The module of its scenarios (``SCENARIOS``, ``get_scenario``, ``perturbed``): ``uavgym.scenarios.<name>``."""
        return f"uavgym.scenarios.{self.name}"

    @property
    def vector_entry_point(self) -> str:
        """The plain id's ``vector_entry_point``: the generic vector env of :attr:`env` (:mod:`uavgym.vector.plant`)."""
        return "uavgym.vector.plant:" + self.env.replace(":", ".")

    def register(self) -> None:
        """Register the plain id and the residual id with Gymnasium (ids that exist already are left alone).

        No id gets ``max_episode_steps``: every env truncates itself at its scenario's duration, so a longer
        custom scenario is not cut short.
        """
        if self.env_id not in registry:
            register(id=self.env_id, entry_point=self.env, vector_entry_point=self.vector_entry_point)
        if self.residual_id not in registry:
            register(id=self.residual_id, entry_point="uavgym.wrappers.residual:ResidualEnv",
                     vector_entry_point="uavgym.vector.residual:make_residual_vector_env",
                     kwargs={"env_id": self.env_id, "expert": self.experts["paper"]})


PLANTS: tuple[PlantSpec, ...] = (
    PlantSpec(
        name="quadrotor_attitude", env_id="uavgym/QuadrotorAttitude-v0",
        env="uavgym.envs.quadrotor_attitude:QuadrotorAttitudeEnv", paper="000",
        title="quadrotor attitude: finite-time command-filtered backstepping with virtual-control-law saturation",
        experts={"paper": "baselines.quadrotor_attitude:FiniteTimeBackstepping",
                 "literature": "baselines.quadrotor_attitude:LiteratureBackstepping",
                 "pid": "baselines.quadrotor_attitude:CascadedPID"},
        reproduction="baselines.reproduction.paper000", doc="docs/MODELS.md, Paper 000",
    ),
    PlantSpec(
        name="fixed_wing_attitude", env_id="uavgym/FixedWingAttitude-v0",
        env="uavgym.envs.fixed_wing_attitude:FixedWingAttitudeEnv", paper="001",
        title="fixed-wing attitude under gusts, sensor faults and I/O saturation",
        experts={"paper": "baselines.fixed_wing_attitude:ObserverBackstepping",
                 "paper-k1": "baselines.fixed_wing_attitude:SlowFaultObserverBackstepping",
                 "backstepping": "baselines.fixed_wing_attitude:TraditionalBackstepping",
                 "pid": "baselines.fixed_wing_attitude:CascadedPID"},
        reproduction="baselines.reproduction.paper001", doc="docs/MODELS.md, Paper 001",
    ),
    PlantSpec(
        name="quadrotor_delay", env_id="uavgym/QuadrotorDelay-v0",
        env="uavgym.envs.quadrotor_delay:QuadrotorDelayEnv", paper="002",
        title="quadrotor with input/output delay: predictor + UDE",
        experts={"paper": "baselines.quadrotor_delay:PredictorUDE",
                 "ude": "baselines.quadrotor_delay:OriginalUDE",
                 "pid": "baselines.quadrotor_delay:DelayPID",
                 "satpd": "baselines.quadrotor_delay:SaturatedPD"},
        reproduction="baselines.reproduction.paper002", doc="docs/MODELS.md, Paper 002",
    ),
    PlantSpec(
        name="quadrotor_trajectory", env_id="uavgym/QuadrotorTrajectory-v0",
        env="uavgym.envs.quadrotor_trajectory:QuadrotorTrajectoryEnv", paper="003",
        title="quadrotor 6-DOF trajectory tracking: NPBSSM and four rivals",
        experts={"paper": "baselines.quadrotor_trajectory.npbssm:NPBSSM",
                 "itbssm": "baselines.quadrotor_trajectory.rivals:ITBSSM",
                 "abs": "baselines.quadrotor_trajectory.rivals:ABS",
                 "evbssm": "baselines.quadrotor_trajectory.rivals:EVBSSM",
                 "clbs": "baselines.quadrotor_trajectory.rivals:CLBS"},
        reproduction="baselines.reproduction.paper003", doc="docs/MODELS.md, Paper 003",
    ),
    PlantSpec(
        name="slung_load", env_id="uavgym/SlungLoad-v0",
        env="uavgym.envs.slung_load:SlungLoadEnv", paper="004",
        title="quadrotor slung load: CFO + finite-time energy-based anti-swing control",
        experts={"paper": "baselines.slung_load:CFOAntiSwing",
                 "eso": "baselines.slung_load:ESOAntiSwing",
                 "pid": "baselines.slung_load:SwingPID",
                 "nf": "baselines.slung_load:NFAntiSwing",
                 "wa": "baselines.slung_load:WAAntiSwing",
                 "wdo": "baselines.slung_load:WDOAntiSwing"},
        reproduction="baselines.reproduction.paper004", doc="docs/MODELS.md, Paper 004",
    ),
)
"""Every plant, in paper order."""


def plant(env_id: str) -> PlantSpec:
    """The plant of a plain or residual id.

    :raises KeyError: an id that is not a uavgym plant's, naming the ones that are
    """
    for spec in PLANTS:
        if env_id in (spec.env_id, spec.residual_id):
            return spec
    raise KeyError(f"no uavgym plant has the id {env_id!r}; the plants: {', '.join(p.env_id for p in PLANTS)}")
