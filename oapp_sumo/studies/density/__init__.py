"""Traffic-density studies: densities x planners x seeds, seeded traffic, forced lane changes,
a resumable result store and aggregated statistics."""
