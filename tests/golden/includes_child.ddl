R1: c => d
R2: c => [O] ~d
