"""Running: what executes a suite. Planning units (worlds, episodes, trainings), the
distributable tasks, executors (local pool, Dask), training learners on the train split,
and the SQLite episode store.

May import: the core, `harness.sensing`, `harness.belief`. Never reporting (reporting
reads the store, not the other way round)."""
