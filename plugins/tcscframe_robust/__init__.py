"""Built-in tcscframe plugin package (tcscframe_robust): less conservative robust designs."""
