"""The simulation stage: a scenario built into objects, and run.

- :mod:`.builder`: :func:`build`, a scenario become an :class:`Experiment`;
  :mod:`.laws`: the mode laws a scenario asks for; :mod:`.tuning`: the robot-relative tuning;
- :mod:`.plant`: the true arm (integrators) and ``τ_h = Jᵀ f_h``;
- :mod:`.loop`: the fixed-step loop and its :class:`Result`; :mod:`.logfile`: ``log.npz``;
- :mod:`.warm`: ``python -m ftic.sim.warm`` compiles the kernels ahead of a first run.
"""
