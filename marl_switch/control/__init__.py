"""Fixed controllers: the policy interface, the arm model and the reference controllers of ``diagnose``.

Below ``train`` and ``experiments``: the trainer's rule-switch variant and the experiments both use them.
"""
