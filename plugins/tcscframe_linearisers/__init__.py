"""Built-in tcscframe plugin package (tcscframe_linearisers)."""
