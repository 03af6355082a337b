include "missing.ddl"
include "includes_child.ddl"
R1: a => b
