"""Validation cases of the panel method (pure numpy; figures in kutta.plotting)."""
