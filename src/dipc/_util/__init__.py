"""The package's plumbing: the compiler switch, output folders, progress, threads, value checks,
the command line's empty-value guard and the scalar helpers every kernel shares."""
