"""``uavgym train`` (and ``python train.py``): residual RL on a uavgym env, then the comparison table.

    uavgym train                          # residual PPO on uavgym/QuadrotorAttitude-v0 (randomized), then the table
    uavgym train --env uavgym/QuadrotorTrajectory-v0 --expert itbssm --hyperparams learning_rate=1e-4
    uavgym train --algo sac --n-envs 64 --timesteps 200000
    uavgym train --pure                   # pure RL from scratch, for contrast
    uavgym train --resume runs/NAME       # continue an interrupted run from its last checkpoint
    uavgym train --resume runs/NAME --timesteps 400000   # ... and train it for longer

Every hyperparameter is in agents/hyperparams/<algo>.yml (one entry per env id; --hyperparams key=value
overrides it); the run's configuration, with the hyperparameters it used, is saved as runs/NAME/config.json
beside the model, so agents.load(runs/NAME, spec) rebuilds the same controller. A resumed run keeps that
configuration: --resume takes only --timesteps (a longer budget) and --no-progress beside it.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from agents.config import RunConfig

RESUME_TAKES = ("resume", "timesteps", "no_progress")
"""The options a resumed run honours (its other settings are in its config.json)."""

_UNSET = object()


def add_run_arguments(p: argparse.ArgumentParser, defaults: bool = True) -> None:
    """The options that set a :class:`RunConfig` field (all but the seed and the hyperparameters), shared by
    ``uavgym train`` and ``uavgym sweep``.

    :param p: the parser to add them to
    :param defaults: give each option RunConfig's default; False leaves an option that is not on the command
        line out of the namespace (``uavgym sweep`` fixes only the fields that are given)
    """
    import gymnasium as gym

    from agents.hyperparameters import ALGORITHM_NAMES

    d = RunConfig()
    ids = sorted(k for k in gym.registry if k.startswith("uavgym/") and "-Residual-" not in k)

    def default(value: Any) -> Any:
        return value if defaults else argparse.SUPPRESS

    p.add_argument("--env", default=default(d.env_id), metavar="ID", help=f"plain env id, one of {', '.join(ids)} (default: {d.env_id})")
    p.add_argument("--algo", default=default(d.algo), help=f"algorithm: {', '.join(ALGORITHM_NAMES)} (default: {d.algo})")
    p.add_argument("--pure", action="store_true", default=default(False), help="pure RL on the plain env (no expert)")
    p.add_argument("--expert", default=default(d.expert), help=f"controller the residual corrects, any of the env's (default: {d.expert})")
    p.add_argument("--beta", type=float, default=default(None), help="residual authority, fraction of the input limit (default: beta of the hyperparameter file)")
    p.add_argument("--action-repeat", type=int, default=default(d.action_repeat), help=f"control periods per agent step (default: {d.action_repeat})")
    p.add_argument("--timesteps", type=int, default=default(None),
                   help="agent steps (default: n_timesteps of the hyperparameter file; with --resume: the new total)")
    p.add_argument("--n-envs", type=int, default=default(None), help="parallel training copies (default: n_envs of the hyperparameter file)")
    p.add_argument("--train-scenario", default=default(d.train_scenario), help=f"(default: {d.train_scenario})")
    p.add_argument("--eval-scenario", default=default(d.eval_scenario), help=f"(default: {d.eval_scenario})")
    p.add_argument("--eval-seeds", type=int, default=default(d.eval_seeds), help=f"held-out evaluation seeds (default: {d.eval_seeds})")
    p.add_argument("--eval-seed-start", type=int, default=default(d.eval_seed_start), help=f"first evaluation seed (default: {d.eval_seed_start})")
    p.add_argument("--error-scale", type=float, nargs="+", default=default(None), help="reward's error scale, one or one per axis (default: the env's)")
    p.add_argument("--error-shape", default=default(d.error_shape), help="reward's error cost: rational or exponential (default: the env's)")
    p.add_argument("--checkpoint-every", type=int, default=default(d.checkpoint_every), help=f"agent steps (default: {d.checkpoint_every})")
    p.add_argument("--monitor-every", type=int, default=default(d.monitor_every),
                   help=f"agent steps between held-out evaluations logged to TensorBoard, 0 for none (default: {d.monitor_every})")


RUN_OPTION_FIELDS = {"env": "env_id", "pure": "residual"}
"""Options of :func:`add_run_arguments` whose RunConfig field has another name (``--pure`` is ``residual=False``)."""


def run_fields(args: argparse.Namespace) -> dict[str, Any]:
    """The RunConfig fields that the options of :func:`add_run_arguments` in ``args`` set.

    :param args: a parsed command line (options left out of it are left out of the result)
    """
    import dataclasses

    names = {f.name for f in dataclasses.fields(RunConfig)}
    fields: dict[str, Any] = {}
    for key, value in vars(args).items():
        field = RUN_OPTION_FIELDS.get(key, key)
        if field not in names or field in ("seed", "hyperparams"):
            continue
        if key == "pure":
            value = not value
        elif key == "error_scale" and value is not None and len(value) == 1:
            value = value[0]
        fields[field] = value
    return fields


def build_parser(prog: str = "uavgym train") -> argparse.ArgumentParser:
    """The training command's options, with their choices and defaults in ``--help``.

    :param prog: the command's name in usage and error lines
    """
    from agents.hyperparameters import HYPERPARAMS_DIR
    from baselines import EXPERTS

    d = RunConfig()
    experts = "; ".join(f"{i.split('/')[1]}: {', '.join(names)}" for i, names in EXPERTS.items())
    p = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0], formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=f"experts per env: {experts}\nscenarios: see `uavgym list`")
    add_run_arguments(p)
    p.add_argument("--hyperparams", nargs="+", default=[], metavar="KEY=VALUE",
                   help=f"override entries of {HYPERPARAMS_DIR}/<algo>.yml, e.g. learning_rate=1e-3 policy_kwargs.net_arch=[128,128]")
    p.add_argument("--seed", type=int, default=d.seed, help="training seed; copy i is seeded seed + i (default: %(default)s)")
    p.add_argument("--out", default="runs", help="parent directory of runs (default: %(default)s)")
    p.add_argument("--name", default=None, help="run name (default: <algo>-<residual|pure>-<seed>-<time>)")
    p.add_argument("--resume", metavar="DIR", default=None,
                   help="continue the run in DIR with its own settings (only --timesteps may extend it)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def parse_args(argv: Sequence[str] | None = None, prog: str = "uavgym train") -> argparse.Namespace:
    """The parsed command line; ``given`` holds the options set on it (not left to their defaults).

    :param argv: the arguments (default: ``sys.argv[1:]``)
    :param prog: the command's name in usage and error lines
    """
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    # parse again onto a namespace of markers: argparse leaves an attribute that is already set alone unless
    # the command line sets it, so what is not a marker afterwards was given (abbreviated, --opt=value, ...)
    probe = parser.parse_args(argv, namespace=argparse.Namespace(**{k: _UNSET for k in vars(args)}))
    args.given = sorted(k for k, v in vars(probe).items() if v is not _UNSET)
    return args


def config_from_args(args: argparse.Namespace) -> RunConfig:
    """The run configuration of the command line (a ValueError for a malformed ``--hyperparams``)."""
    from agents.hyperparameters import parse_overrides

    return RunConfig(**run_fields(args), seed=args.seed, hyperparams=parse_overrides(args.hyperparams))


def compare(config: RunConfig, run_dir: Path) -> str:
    """Evaluate the experts and the trained policy on the evaluation scenario; the Markdown table."""
    from agents.controller import controller_factory
    from baselines import EXPERTS
    from uavgym.control import resolve
    from uavgym.evaluation import evaluate

    controllers = {name: resolve(target) for name, target in EXPERTS[config.env_id].items()}
    if config.residual and config.expert not in controllers:  # a custom expert: compared with the residual too
        controllers[config.expert] = resolve(config.expert_target)
    controllers[config.label] = controller_factory(run_dir)
    reference = config.expert if config.residual else "paper"
    result = evaluate(config.env_id, controllers, scenario=config.eval_scenario, seeds=config.eval_seed_range,
                      reference=reference)
    result.write(run_dir)
    return result.to_markdown()


def _resumed_config(args: argparse.Namespace) -> RunConfig:
    """The config.json of ``--resume DIR``, with ``--timesteps`` if given; a ValueError names a flag the
    resume cannot honour or the damaged file."""
    refused = [name for name in args.given if name not in RESUME_TAKES]
    if refused:
        flag = "--" + refused[0].replace("_", "-")
        raise ValueError(f"{flag} cannot change a resumed run (its settings are in {Path(args.resume) / 'config.json'}); "
                         "--resume takes only --timesteps (a new total) and --no-progress")
    try:
        config = RunConfig.load(args.resume)
    except TypeError as err:  # a field of the wrong JSON type that the checks do not reach
        raise ValueError(f"{Path(args.resume) / 'config.json'} is malformed ({err}); the run directory is damaged") from None
    if "timesteps" in args.given:
        config.timesteps = args.timesteps
    return config


def main(argv: Sequence[str] | None = None, prog: str = "uavgym train") -> int:
    """Train (or resume) a run, then print the comparison table; bad arguments and damaged run directories
    give one line on stderr and exit status 2.

    :param argv: the arguments (default: ``sys.argv[1:]``)
    :param prog: the command's name in usage and error lines
    """
    args = parse_args(argv, prog)

    def error(message: str) -> int:
        print(f"{prog}: error: {message}", file=sys.stderr)
        return 2

    if args.resume:
        run_dir = Path(args.resume)
        try:
            config = _resumed_config(args)
        except (FileNotFoundError, ValueError) as err:
            return error(f"cannot resume: {err}")
    else:
        try:
            config = config_from_args(args)
        except ValueError as err:
            return error(str(err))
        name = args.name or f"{config.algo}-{'residual' if config.residual else 'pure'}-s{config.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
        run_dir = Path(args.out) / name
    try:
        config.validate()
    except ValueError as err:
        return error(str(err))
    if not args.resume and run_dir.exists():
        return error(f"{run_dir} exists; choose another --name or --resume it")

    from uavgym.extras import MissingExtra, require

    try:
        require("rl", ("tensorboard", "tqdm", "rich"), "training")
    except MissingExtra as err:
        return error(str(err))
    from agents.checkpoints import CheckpointError
    from agents.training import checkpoint_to_resume, train

    if args.resume:
        try:
            checkpoint_to_resume(run_dir, config.algo)  # hashes checked before anything is unpickled
        except (FileNotFoundError, CheckpointError) as err:
            return error(f"cannot resume: {err}")

    print(f"training {config.algo} ({'residual on ' + config.expert if config.residual else 'pure RL'}) on "
          f"{config.env_id} / {config.train_scenario} for {config.timesteps} steps -> {run_dir}")
    print(f"TensorBoard: tensorboard --logdir {run_dir / 'tb'}")
    start = time.time()
    try:
        model_path = train(config, run_dir, resume=bool(args.resume), progress_bar=not args.no_progress)
    except KeyboardInterrupt:
        return 130
    except CheckpointError as err:
        return error(f"cannot resume: {err}")
    print(f"trained in {time.time() - start:.0f} s; saved {model_path}")
    print()
    print(compare(config, run_dir))
    print(f"tables written to {run_dir}/evaluation.md, .csv, .json")
    return 0
