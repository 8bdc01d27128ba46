"""Experiments built from the layers below: path tracking, the paper's reproduction."""
