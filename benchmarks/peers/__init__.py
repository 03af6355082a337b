"""Peer reasoners for the from-text benchmark: SPINdle (DFL writer, harness, runner).

Nothing here is third-party code: SPINdle itself is built from its public source outside the
repository (``build_spindle.sh``) and only driven from here.
"""
