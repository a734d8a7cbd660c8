"""How :func:`armkit.simulate` runs, one concern per module (the names that cross into the
compiled integrators, armkit._kernels.integrate, are armkit._simlayout's):

- :mod:`.inputs`: the arguments of one call, checked (:class:`~.inputs.Plan`).
- :mod:`.sources`: the plant and the torque source a call's kernels take
  (:class:`~.sources.System`), and the Python callables among them.
- :mod:`.events`: what a run meets on its way (joint limits located and handled, impacts,
  blow-ups, budgets) and the words for each.
- :mod:`.runners`: the compiled runs (the fixed-step loop, the compiled RK45) driven in
  segments; :mod:`.scipy_run`: scipy's solvers stepped as solve_ivp steps them;
  :mod:`.progress`: the progress bar.
- :mod:`.result`: the samples made into a :class:`~armkit.trajectory.Trajectory`.
"""
