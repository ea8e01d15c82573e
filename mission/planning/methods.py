"""The planning methods compared (docs/method.md, section 6), by the names the command line,
the reports and the campaigns use.

    nontensor  TOA from straight-line distance over a mean speed; GA; fine planning.
    tensor     Lambda = 1: every order-K entry solved up front; GA; fine planning.
    evolution  Lambda = 0: tensor evolution (mission.planning.evolution).
"""

METHODS = ("nontensor", "tensor", "evolution")
