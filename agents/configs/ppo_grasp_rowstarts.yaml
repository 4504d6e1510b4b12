# The recipe (ppo_grasp.yaml) with a last stage that starts more episodes as
# the evaluated rows start: half its training pushes at t = 0 in any
# horizontal direction, as the dynamic rows push (train_push_at_start; the
# force still 2-8 N times the stage's push_force draw), and one episode in
# five from each special state (beta 0.6; the paper's 0.8 gives one in ten).
# For dynamic 8 N, won in its first half second by a hand that meets the
# sliding cube (docs/tasks.md), and close-finger re-grasp, where seed 1's
# hand drives forward as it opens the fingers (docs/training.md). The
# earlier stages are the recipe's, so each seed branches from the recipe's
# run at the end of the arm stage:
#   python -m agents.experiments.recipe --config agents/configs/ppo_grasp_rowstarts.yaml \
#       --name rowstarts --seeds 1 3 --branch-from runs
# Not a remedy: on seed 3 its selections fell over the stage (mean 0.935 ->
# 0.865, runs/recipe_rowstarts_s3), and each change alone made its row
# worse (runs/recipe_beta06_s1, runs/recipe_earlypush_s3; docs/training.md).
defaults_from: ppo_grasp.yaml
env:
  task_kwargs:
    train_push_at_start: 0.5
    beta: 0.6
logging:
  output_dir: outputs/ppo_grasp_rowstarts
