"""Grids of runs and the paper's reproduction built on them."""
