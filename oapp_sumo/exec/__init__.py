"""Running work in processes: one pool with timeouts, cancellation and crash reports, and its
Dask twin. Knows nothing of SUMO or planners."""
