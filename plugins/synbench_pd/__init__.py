"""synbench_pd: the Jacobian-transpose PD controller baseline (thesis §2.3.1.2, eq. 2.3.5)."""

from __future__ import annotations

from synbench import Register, hookimpl
from synbench_pd.controller import JacobianTransposePD

__all__ = ["JacobianTransposePD", "register_algorithms"]


@hookimpl
def register_algorithms(register: Register) -> None:
    """Register ``pd``."""
    register(JacobianTransposePD())
