"""Policies mapping embedded inputs to actions."""

from embedrl.policy.ibp import IBP

__all__ = ["IBP"]
