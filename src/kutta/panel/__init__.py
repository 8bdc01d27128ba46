"""Unsteady vortex panel method: geometry, kernels, wake, solver, loads, motions."""

#: Panels of the swimmer's foil by default: doubling them from here changes the mean speed
#: u0 by <= 1.5 % and halving dt = 0.1 s by <= 1.3 % (docs/convergence.md). Kept here, free
#: of imports, so that the CLI can show it without loading the solver.
DEFAULT_PANELS = 200
