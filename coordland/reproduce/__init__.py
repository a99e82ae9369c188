"""``coordland reproduce``: the paper's pipeline end to end (tune, train, tune, campaign, report).

Stages (:mod:`coordland.reproduce.pipeline`): NSGA-II tunes the fuzzy teacher, the R-MNC is
trained by Levenberg-Marquardt on the tuned teacher's flights, NSGA-II tunes the SMC, a paired
Monte Carlo campaign flies every controller on identical draws, and the report (claims table,
Table 2 table, figures) is written from the logs. docs/reproduction.md describes it.
"""
