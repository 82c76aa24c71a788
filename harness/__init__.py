"""The top of the stack: the ``uavgym`` command line and what turns its words into controllers.

Dependencies run one way, ``harness -> agents -> baselines -> uavgym``; nothing below imports this
package.

- :mod:`harness.cli`: the ``uavgym`` command (``list``, ``evaluate``, ``train``, ``sweep``, ``reproduce``,
  ``--version``); ``python -m harness`` runs it too.
- :mod:`harness.controllers`: controller names of a command line (experts of :data:`baselines.EXPERTS`,
  training run directories, custom ``module:Class`` targets) resolved to factories, with their labels.
- :mod:`harness.evaluate`: ``uavgym evaluate``'s options and its run, around
  :func:`uavgym.evaluation.evaluate`.
"""
