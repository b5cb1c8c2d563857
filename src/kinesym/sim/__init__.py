"""kinesym.sim."""
