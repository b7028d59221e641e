"""Policies mapping embedded inputs to actions."""

from embedrl.config import UserError, check_integer

KINDS = ("ibp", "allocation")


def check_policy(node) -> str:
    """The ``policy`` group checked (a UserError names a bad value); returns its kind."""
    n = check_integer("policy.n_instances", node.get("n_instances"))
    kind = node.get("kind", "ibp")
    if kind not in KINDS:
        raise UserError(f"policy.kind = {kind!r}: expected ibp or allocation "
                        "(choose with policy=ibp or policy=allocation)")
    if kind == "allocation":
        # lazy: it loads torch, only when chosen
        from embedrl.policy.allocation import Allocation
        Allocation(node.get("k"), n)      # the one-line error for a bad k
    return kind


__all__ = ["IBP", "KINDS", "check_policy"]


def __getattr__(name):
    if name == "IBP":
        # lazy: IBP loads on first use (PEP 562), torch with it; check_policy runs before
        from embedrl.policy.ibp import IBP
        return IBP
    raise AttributeError(f"module 'embedrl.policy' has no attribute {name!r}")
