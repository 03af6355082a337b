"""Lowering conclusions to geometry: the world binding, interpretations, configuration space, the compiler."""
