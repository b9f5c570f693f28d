"""A suite as data: its schema (`config`), reading and resolving a suite file (`suite`),
the checks and estimates made before anything runs (`validation`, `memory`), tuned
parameter grids (`candidates`) and the measures a report scores by (`measures`)."""
