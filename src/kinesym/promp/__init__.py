"""kinesym.promp."""
