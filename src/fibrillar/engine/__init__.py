"""The engine that advances a fibre array along its load path: one set of rules, one driver.

The rules (:mod:`fibrillar.engine.compiled.rules`, ``docs/model.md`` section 9) are written once, for one
fibre at a time, on scalars; numba compiles them with the scene's parts bound in
(:mod:`fibrillar.engine.compiled.build`), or they run as Python where a part does not compile.
The driver (:class:`fibrillar.engine.compiled.driver.Simulator`) runs them for both schemes (the
continuous one and the paper's discrete one), does trial steps and locates faults, and hands the
events to the observers.
"""
