"""Controllers for ``uavgym/QuadrotorTrajectory-v0`` (paper 003): the NPBSSM expert and the four rivals of
its Table 1 (ITBSSM, ABS, EVBSSM, CLBS), one module per part of their structure:

- :mod:`~baselines.quadrotor_trajectory.dual_loop`: the dual-loop structure all five share, written once in
  :class:`~baselines.quadrotor_trajectory.dual_loop.DualLoopController` (position loop, decoupling,
  attitude-command filter, attitude loop, mixer with attitude priority), with the interface of the
  per-axis *channel law*, the part that differs between the five;
- :mod:`~baselines.quadrotor_trajectory.npbssm`: the paper's expert, NPBSSM's channel law and its predefined-time
  disturbance observer;
- :mod:`~baselines.quadrotor_trajectory.rivals`: the four rivals' channel laws on shared linear backstepping gains.

Every channel law acts on a double integrator e_ddot = v + d - r_ddot (e the channel's error, v the
commanded acceleration, r the channel's reference), batch-first on arrays (N, 3). Only NPBSSM has a
disturbance observer (the paper's design); the rivals rely on their own robust terms, as their standard
forms do.

Tuning (the same effort for each, our procedure, one hand-set pass and no search on the test scenario):
the four rivals share the linear backstepping gains c1, c2 of each loop
(:data:`~baselines.quadrotor_trajectory.rivals.POSITION_BACKSTEPPING`,
:data:`~baselines.quadrotor_trajectory.rivals.ATTITUDE_BACKSTEPPING`: position 2 and 4 1/s, attitude 12 and 24
1/s, the attitude loop six times faster and well inside the 200 Hz control rate), and each rival's robust term is sized by the same rule,
to cover the bound of the paper's disturbance (|D| <= 1.06 m/s^2): switching gains k >= 1 m/s^2 with a
0.1 boundary layer (ITBSSM, EVBSSM), an adaptation rate that follows a 1 rad/s disturbance (ABS), a funnel
that starts around the initial error and settles at 0.1 (CLBS). NPBSSM's position-loop gains are the
paper's; its other parameters (lambda, v, the attitude loop's T_c, the observer) got one hand-set pass
too. The funnels of CLBS were widened once after the first try left the funnel and diverged (recorded in
:meth:`~baselines.quadrotor_trajectory.rivals.CLBS.default_gains`).
"""

from baselines.quadrotor_trajectory.npbssm import NPBSSM, NPBSSMGains, ObserverGains
from baselines.quadrotor_trajectory.rivals import ABS, CLBS, EVBSSM, ITBSSM, BacksteppingGains6

__all__ = ["NPBSSM", "NPBSSMGains", "ObserverGains", "ITBSSM", "ABS", "EVBSSM", "CLBS", "BacksteppingGains6"]
