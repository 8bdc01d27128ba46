"""Figures from arrays: each function takes numbers and returns a matplotlib Figure."""
