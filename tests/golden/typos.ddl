domain cell = 0..8
domain cell = 0..3
pred in_cell(cel)
R_centre: cube => [O] ~in_cell(4)
R_green: sign(green) => [P] in_cell(4)
R_gren > R_centre
@source "dangling annotation"
input occupies(cell), sign(colour)
domain colour = {green}
R5b: ocupies(Y) => in_yellow_cell
R6: sign(green) => in_yellow_cell
R7: in_yelow_cell, sign(green) => [P] go
