"""A scene: its pydantic models, its TOML file, and the objects a simulation is assembled from."""
