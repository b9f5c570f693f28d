"""Built-in world generators, one per file; each exposes `WORLD` (a `WorldGenerator`)."""
