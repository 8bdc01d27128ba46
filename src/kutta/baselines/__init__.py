"""Stock stable-baselines3 TD3 and SAC as baselines, trained at kutta's batched speed.

* :mod:`kutta.baselines.vec_env`: :class:`~kutta.baselines.vec_env.KuttaVecEnv`, an SB3
  ``VecEnv`` over kutta's batched environments (n sleighs in one compiled call);
* :mod:`kutta.baselines.training`: :func:`~kutta.baselines.training.train_sb3` on the
  surrogate, :func:`~kutta.baselines.training.fine_tune_sb3` on the swimmer;
* :mod:`kutta.baselines.weights`: the trained actor as a pickle-free kutta checkpoint and
  a :class:`kutta.Policy`;
* :mod:`kutta.baselines.config`: the run's settings and the budgets.

stable-baselines3 is optional (kutta's extra ``baselines``): this package imports without
it, and running a baseline without it raises a :class:`~kutta.errors.ParameterError`
that names the extra. docs/baselines.md describes the whole.
"""
