domain cell = 0..2
domain spare = {a, b}
pred unused_pred(cell)
input seen(cell)
R1: seen(X) => ok(X)
R2: seen(1) => ~ok(1)
R3: ghost => ok(2)
R4: seen(0) => other
R4 > R3
@allow W201
R5: seen(2) => ~ok(2)
R6: seen(0) => ~ok(0)
R1 > R6
