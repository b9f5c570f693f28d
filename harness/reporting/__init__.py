"""Reporting: what turns stored episodes into evidence. Statistics, tables (md, csv, tex),
curves, snapshots, world previews and the manifest.

May import: the core, `harness.sensing`, `harness.belief`, `harness.running` (to read the
store and the plan). Nothing imports reporting but the entry points (pipeline, cli)."""
