"""kinesym.planning."""
