# The recipe (ppo_grasp.yaml) with half the final stage's training pushes at
# t = 0, in any horizontal direction, as the dynamic rows push
# (train_push_at_start; their force still 2-8 N times the stage's push_force
# draw). The earlier stages are the recipe's, so a seed branches from the
# recipe's run at the end of the arm stage. For dynamic 8 N, which is won
# in its first half second by a hand that meets the sliding cube (docs/tasks.md):
#   python -m agents.experiments.recipe --config agents/configs/ppo_grasp_earlypush.yaml \
#       --name earlypush --seeds 0 3 --branch-from runs
defaults_from: ppo_grasp.yaml
env:
  task_kwargs:
    train_push_at_start: 0.5
logging:
  output_dir: outputs/ppo_grasp_earlypush
