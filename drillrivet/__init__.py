"""drillrivet."""
