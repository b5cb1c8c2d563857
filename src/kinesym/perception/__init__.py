"""kinesym.perception."""
