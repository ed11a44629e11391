"""Built-in tcscframe plugin package (tcscframe_solvers)."""
