"""The kernels the bound engine copies import (:mod:`fibrillar.engine.compiled.build` sets them here, one name per
kernel and combination, before the copies are imported)."""
