"""kinesym.symbols."""
