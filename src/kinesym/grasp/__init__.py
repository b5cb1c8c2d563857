"""kinesym.grasp."""
