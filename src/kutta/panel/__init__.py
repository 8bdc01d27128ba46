"""Unsteady vortex panel method: geometry, kernels, wake, solver, loads, motions."""
