"""kinesym.domains."""
