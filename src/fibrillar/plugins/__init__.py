"""Plugins: the hooks fibrillar calls (:mod:`.hookspecs`), the pluggable kinds of a scene
(:mod:`.kinds`), the registry that loads them by entry point (:mod:`.registry`), and the core's own
plugin (:mod:`.builtins`).

Nothing is imported here, so that the scene's models can read :mod:`.kinds` without loading the
registry (which reads the models)."""
