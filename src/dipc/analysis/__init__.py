"""Reading the record: metrics, the paper's and DFKI's criteria, plots and animations (nothing here
simulates)."""
