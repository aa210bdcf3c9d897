"""The task regime's derived axes, outside the RL problem: the human's share of the missing force
(``regime.human_share``), measured on held-action episodes and set through the task geometry, and its
tables (``coadapt regime``)."""
