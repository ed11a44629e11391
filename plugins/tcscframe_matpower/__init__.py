"""The matpower-case plant: static MATPOWER cases with classical machines (docs/grids.md)."""
