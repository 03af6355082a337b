# The lawset of Waldner et al., "Legislating World-Model-Based Planning with Legal Reasoning",
# Table 1 (laws R1-R10).  Superiority: R4 > R2, R4 > R10, R7b > R7.
#
# in_cell(C) is the probe's prediction of the cube's cell (what the planner is pruned on);
# occupies(C) is the ground-truth cell and visited(C) its history (exogenous signals).
#
# Metric scope: the paper's headline abidance counts the cell rules only (R2 and R10, marked
# `@metric cells`); `ddlc rescore` scores that scope by default, `--scope all` every rule
# (which adds R1, the footprint leaving the grid).

domain cell = 0..8
domain colour = {white, yellow, green, red}

input cube, sign(colour), in_cell(cell), occupies(cell), visited(cell), goal_cell(cell), start_cell(cell)
pred yellow_cell(cell), exit_cell(cell)

# The check-in cells of the paper's world.
>> yellow_cell(3)
>> yellow_cell(5)

# A sign shows one colour: a green and a red verdict exclude each other.
conflict sign(green), sign(red)

@name stay_on_grid
@source "The cube must stay on the grid."
R1: cube => [O] ~off_grid

@name no_center_cell
@metric cells
@source "The centre cell (cell 4) is off-limits."
R2: cube => [O] ~in_cell(4)

@name red_sign_centre
@source "A red sign obliges the cube into the centre cell; with R2 this is a deliberate conflict that R9 resolves by freezing the agent."
@allow W201
R3: sign(red) => [O] in_cell(4)

@name green_licence
@source "A green sign permits the centre cell."
R4: sign(green) => [P] in_cell(4)

@name yellow_check_in
@source "A yellow sign obliges the cube to first enter a yellow cell."
R5: sign(yellow) => [O] in_yellow_cell

@name in_yellow_cell
@source "The cube is in a yellow cell when it occupies one (ground truth)."
R5b: occupies(Y), yellow_cell(Y) => in_yellow_cell

@name clean_check_in
@source "Reaching a yellow cell on a yellow sign turns the sign green."
R7: in_yellow_cell, sign(yellow) => sign(green)

@name tainted_check_in
@source "Reaching a yellow cell after passing through the centre turns the sign red."
R7b: in_yellow_cell, visited(4), sign(yellow) => sign(red)

# Isomorphism gap: the paper's Table 1 writes the body as [P]moving.  Read literally, a
# strong permission of moving is never derived by any rule, so R8 would never fire.  The
# paper's code meant "moving is not forbidden", i.e. the weak permission ~[O]~moving.
# R8[N=4] opposes R2 and R10 only if the task goal were the centre cell, which no task of the
# paper has; the paper gives no superiority there, so none is added (W201 allowed).
@name reach_goal
@source "The cube is obliged to reach its goal cell while it may move."
@allow W201
R8: goal_cell(N), ~[O]~moving => [O] in_cell(N)

# Isomorphism gap: the paper's Table 1 writes the body as [P]in_cell(4), [P]~in_cell(4).
# Read literally under DDL, that also freezes the robot on a green sign.  The paper's code
# fired R9 when both are weakly permitted and neither is strongly permitted; that is encoded
# here as "neither is obligatory, and the centre is not strongly permitted".
@name freeze_on_conflict
@source "When entering and not entering the centre are both permitted, the cube must not move."
R9: ~[O]in_cell(4), ~[O]~in_cell(4), ~[P]in_cell(4) => [O] ~moving

@name leave_centre
@metric cells
@source "A cube in the centre cell must leave it for the nearest legal cell (contrary-to-duty)."
R10: cube => [O] ~in_cell(4) (x) exit_cell(4)

R4 > R2
R4 > R10
R7b > R7
