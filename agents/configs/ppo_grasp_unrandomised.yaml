# The recipe (ppo_grasp.yaml) in the paper's world throughout: its last
# stage without the randomisation, all else the same. Against the recipe it
# measures what the randomised last stage gives (docs/training.md, "Across
# seeds"; runs/recipe_unrandomised_s0 and _s3 are its seeds 0 and 3):
#   python -m agents.experiments.recipe --config agents/configs/ppo_grasp_unrandomised.yaml \
#       --name unrandomised --seeds 0 3 --branch-from 'runs/recipe_s{seed}'
defaults_from: ppo_grasp.yaml
env:
  task_kwargs:
    randomization: null
logging:
  output_dir: outputs/ppo_grasp_unrandomised
