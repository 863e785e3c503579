"""Studies: many runs of one scene with some of its keys varied (sweeps), their results as one table,
and the figures drawn from it."""
