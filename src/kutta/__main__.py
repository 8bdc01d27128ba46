"""``python -m kutta``: the ``kutta`` command."""

from kutta.cli import app

app(prog_name="kutta")
