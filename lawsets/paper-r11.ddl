# Rule R11 of Waldner et al. (Table 1), inserted into a running reasoner at t = 3 in the
# second experiment (the sign is forced white at the same step).

domain colour = {white, yellow, green, red}
input sign(colour)

@name return_to_start
@source "On a white sign the cube is obliged to return to its start cell."
R11: sign(white) => [O] in_start_cell
