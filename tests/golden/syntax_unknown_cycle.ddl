# A syntax error, an unknown label in a superiority and a superiority cycle: all three in one run.
R1: a => b
R2: a => ~b
R3 a => c
R1 > R9
R1 > R2
R2 > R1
