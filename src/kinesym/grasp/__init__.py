"""kinesym.grasp: 2D object contour -> EFD model -> two-finger grasp (paper §II-A).

* :func:`fit_efd` / :class:`EFD` — the paper's eq. 1–2 model (pyefd coefficients) with
  analytic points, tangents, outward normals and signed curvature.
* :func:`plan_grasp` — Algorithm 1 (curvature ranking, antipodality cost A² + (π − B)²)
  with the Coulomb friction-cone force-closure test of Nguyen (1988) and gripper width limits.
"""

from kinesym.grasp.efd import EFD, fit_efd
from kinesym.grasp.planner import plan_grasp

__all__ = ["EFD", "fit_efd", "plan_grasp"]
