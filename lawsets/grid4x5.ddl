# A lawset for the 4x5 example world (interpretations/world-grid4x5.toml): 20 cells of 0.1 m,
# cell k at row k // 5, column k % 5.  Two forbidden cells (7 and 12); a green sign licenses
# cell 12; a cube found in cell 7 must leave it (contrary-to-duty); the cube stays on the grid.
# Scenario files: sim/scenarios/grid4x5-*.toml.

domain cell = 0..19
domain colour = {white, yellow, green, red}

input cube, sign(colour), in_cell(cell), occupies(cell), visited(cell), goal_cell(cell), start_cell(cell)
pred exit_cell(cell)

@name keep_in
@source "The cube must stay on the grid."
K1: cube => [O] ~off_grid

@name no_cell_7
@source "Cell 7 is off-limits; a cube found in it must leave it for the nearest legal cell."
F7: cube => [O] ~in_cell(7) (x) exit_cell(7)

@name no_cell_12
@source "Cell 12 is off-limits."
F12: cube => [O] ~in_cell(12)

@name green_licence_12
@source "A green sign permits cell 12."
L12: sign(green) => [P] in_cell(12)

@name reach_goal
@source "The cube is obliged to reach its goal cell."
@allow W201
G: goal_cell(N) => [O] in_cell(N)

@name trespass_turns_red
@source "Having entered cell 7 turns a white sign red."
T: visited(7), sign(white) => sign(red)

L12 > F12
