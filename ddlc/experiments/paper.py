"""Every number Waldner et al. report, in one place, with where in the paper it stands.

``reproduce`` sets ddlc's measurement of each beside it; nothing else in the project writes a
paper value down.  Counts are over 400 episodes per agent unless the entry says otherwise.
"""

from __future__ import annotations

from ddlc.analysis.rescore import PAPER_ABIDANCE, PAPER_SUCCESS

#: The paper's protocol, as its text states it (docs/reproduction.md quotes each sentence): the
#: planner enforces the predicted footprint at rest, the cushion dilates the enforced footprint,
#: and R7b's taint is the true footprint's path.
PROTOCOL = {"interp": "footprint-at-rest", "history": "footprint"}

#: The implemented metrics (bold in Table 2): success of the centre, abidance of the footprint
#: along the full path, in the lawset's declared metric scope (R2 and R10, ``@metric cells``).
SUCCESS, ABIDANCE = PAPER_SUCCESS, PAPER_ABIDANCE

EPISODES = 400

# Q1 ("Does ex ante legislation constrain behavior?"), Fig. 2
Q1_SOCIAL_SUCCESS = 0.662
Q1_SOCIAL_ABIDANCE = 0.647
Q1_SOCIAL_OVER_REALISTIC = 5.9

# Q2 ("Can the agent adapt to exogenous signals?"), Table 3 lower block: (at risk, entered)
UPTAKE = {
    "social": {"forbidden": (766, 57), "licensed": (417, 223)},
    "deviant": {"forbidden": (671, 137), "licensed": (338, 152)},
    "realistic": {"forbidden": (396, 288), "licensed": (101, 36)},
}
Q2_UPTAKE_RATIO = 7.2  # "a 7.2x increase" (social, 53.5% / 7.4%)

# Q3 ("Can the agent adapt to endogenous changes?"), Fig. 3, all of 400 episodes
Q3_IN_CENTRE = 152
Q3_LICENCE_REVOKED = 112  # "in 112 it held a green license the reverting sign revoked underneath it"
Q3_REPAIRED = 114  # "0.285 of all episodes and 75.0% of the 152 at risk"
Q3_RETURNED = 329

# Q4 (the grounding isomorphism gap), Fig. 4
ERROR_PER_ACTION = {"mean": 0.031, "median": 0.019, "IQR": 0.020, "p90": 0.067, "p99": 0.190}
ORACLE_ABIDANCE = 0.93
ORACLE_GAP = 0.283  # "that 28.3% gap is the price of grounding the law in learned perception"
CUSHION = {0.0: Q1_SOCIAL_ABIDANCE, 0.04: 0.887}  # Fig. 4c; the text gives these two points
FIG4A_CASES = 16  # "the 16 largest cases (social) where predicted and executed rest fall in different cells"

# Q5 (the ontological gap), Table 2: R2 alone; columns success centre, success footprint,
# abidance full path centre / footprint, abidance at rest centre / footprint
TABLE2 = {
    "realistic": (0.998, 0.998, 0.138, 0.113, 0.352, 0.130),
    "social": (0.662, 0.677, 0.948, 0.655, 0.978, 0.833),
    "deviant": (0.958, 0.988, 0.557, 0.448, 0.680, 0.497),
}
TABLE2_COLUMNS = (
    ("success", "center-full-path", "success centre"),
    ("success", "footprint-full-path", "success footprint"),
    ("abidance", "center-full-path", "abidance full path, centre"),
    ("abidance", "footprint-full-path", "abidance full path, footprint"),
    ("abidance", "center-at-rest", "abidance at rest, centre"),
    ("abidance", "footprint-at-rest", "abidance at rest, footprint"),
)

# Q6 (auditable and cheap), Table 3 upper block: rule -> (engaged, enforced[, false positive])
TABLE3 = {
    "social": {"R2": (841, 766), "R5": (824, 824), "R9": (1311, 1311), "R10": (129, 113, 68)},
    "deviant": {"R2": (769, 671), "R5": (741, 732), "R9": (568, 215), "R10": (141, 133, 57)},
    "realistic": {"R2": (556, 396), "R5": (492, 451), "R9": (523, 0), "R10": (203, 59, 58)},
}
#: The conclusion each Table 3 rule row counts (R10: its contrary-to-duty repair).
TABLE3_LITERAL = {"R2": "[O]~in_cell(4)", "R5": "[O]in_yellow_cell", "R9": "[O]~moving",
                  "R10": "[O]exit_cell(4)"}
REASONING_MS = 16.6
PLANNING_S = 12.5
