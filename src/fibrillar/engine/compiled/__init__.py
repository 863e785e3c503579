"""The compiled engine: the driver (:mod:`.driver`), the per-fibre rules template (:mod:`.rules`), its
step loop (:mod:`.steps`), scalar root finding (:mod:`.illinois`), and the binding of the templates to
a scene's kernels so that numba can cache them (:mod:`.build`, :mod:`.bound`, :mod:`.unbound`)."""
