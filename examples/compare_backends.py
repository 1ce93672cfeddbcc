"""The thesis's closed form vs the hierarchical QP on the same stacks and states (``wbc compare``).

Where no inequality is active they give the same torques; where one is, the closed form violates
it and the QP does not.
Run: python examples/compare_backends.py
"""

from wbc.compare import compare

for report in compare():
    for i, state in enumerate(report["states"]):
        violated = ", ".join(f"{k} {v:.2g}" for k, v in state["analytic_violation"].items() if v > 0)
        print(
            f"{report['case']:28s} state {i}: max |Δτ|/|τ| = {state['max_dtau_rel']:.1e}, "
            f"active in the QP: {len(state['active'])}, violated by the closed form: {violated or 'none'}"
        )
