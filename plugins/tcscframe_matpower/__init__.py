"""The matpower-case and psse-case plants: static MATPOWER and PSS/E RAW cases with classical
machines (docs/grids.md)."""
