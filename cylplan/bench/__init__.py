"""Benchmarks of cylplan's planners against a classic potential field and OMPL's RRT-Connect (issue #13).

Sits on top of the maths, like ``viz`` and ``widgets``: ``scenes`` builds the
seeded scene sets, ``planners`` runs any planner on a scene and returns an
``Attempt``, ``runner`` sweeps planners × scenes through any
``concurrent.futures`` executor and judges every path with ``cylplan.verify``,
``report`` writes report.md, report.json and the plots, ``atlas`` maps where
each planner fails over a grid of goals, ``metrics`` holds the path measures.
``python -m cylplan bench`` runs it all.
"""
