"""The engines that advance a fibre array along its load path.

``compiled`` is the numba engine (:mod:`fibrillar.engine.compiled.driver`), used
wherever every part of a scene has a kernel (:mod:`fibrillar.physics.kernels`); the
numpy engine (:mod:`fibrillar.engine.numpy_engine`) runs everything else. Both follow
the rules of ``docs/model.md``, section 9.
"""
