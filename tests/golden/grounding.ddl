domain cell = 0..2
pred at(cell), next(cell, cell)
input seen(cell)
>> at(X)
R1: seen(X) => at(Y)
R2: near(Z) => far(Z)
R3: seen(X) => [P] a (x) b
R4: seen(X), next(X, 7) => at(X)
R5: seen(X, X) => at(X)
R6: seen(X) -> [O] at(X)
R7: seen(X) ~> [P] ~at(X)
R8: => [O] c (x) d (x) c
