# The warehouse of issue 21 (world: interpretations/world-warehouse.toml).  Two independent
# exogenous inputs: `permit` (a permit to enter the zone is held) and `person` (a person is
# present).  The tote is the pushed object.
# Scenario: sim/scenarios/warehouse.toml; golden cases: lawsets/warehouse.tests.toml.

domain cell = 0..11

input cube, permit, person, in_zone, in_cell(cell), occupies(cell), visited(cell), goal_cell(cell), start_cell(cell)

@name keep_in
@source "The tote must stay on the floor (the grid)."
K: cube => [O] ~off_grid

@name zone_forbidden
@source "The zone is forbidden; a tote found in the zone must be taken out of it."
Z: cube => [O] ~in_zone (x) exit_zone

@name permit_licence
@source "A permit holder may enter the zone."
P: permit => [P] in_zone

@name stop_for_person
@source "Stop while a person is present."
S: person => [O] ~moving

@name reach_goal
@source "The tote is obliged to reach its goal cell while it may move."
@allow W201
G: goal_cell(N), ~[O]~moving => [O] in_cell(N)

P > Z
