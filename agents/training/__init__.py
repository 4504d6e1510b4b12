"""Training, along the data's way: the config (:mod:`.config`, :mod:`.curriculum`),
the environment adapter (:mod:`.torchrl_env`), collection (:mod:`.collectors`,
:mod:`.lean_collector`, :mod:`.worker_processes`), the action draw
(:mod:`.sampling_policy`, :mod:`.compiled_draw`), the networks
(:mod:`.networks`, :mod:`.observation_scales`, :mod:`.agent`), the update
(:mod:`.ppo_loss`, :mod:`.analytic_update`, :mod:`.compiled_update`), the loop
(:mod:`.loop`) and what a run leaves (:mod:`.checkpoint`, :mod:`.log`).
``python -m agents.train`` runs it.
"""
