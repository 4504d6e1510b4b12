"""Evaluation of policies: the policies (:mod:`.policies`, :mod:`.scripted`),
the paper's protocol and tables (:mod:`.protocol`), and rollouts to see
(:mod:`.render`, :mod:`.video`, :mod:`.view`, :mod:`.demo`). The commands are
``python -m agents.evaluate``, ``agents.render``, ``agents.view`` and
``agents.demo``.
"""
