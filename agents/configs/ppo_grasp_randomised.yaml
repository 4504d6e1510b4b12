# The recipe (ppo_grasp.yaml, every stage) in a randomised world: each
# episode draws the object's mass, size and friction, the hand's strength,
# the pushes, the view and both latencies anew (graspsuite/tasks/randomization.py;
# docs/tasks.md, "Domain randomisation"). The ranges cover the robustness
# bar of docs/robustness.md (mass x0.5-2, friction x0.4-2, sigma up to 6 cm)
# and stay inside the sweep's. Selection and the reporting evaluation run
# in the paper's world, as for the recipe.
#   python -m agents.experiments.recipe --config agents/configs/ppo_grasp_randomised.yaml \
#       --root runs/randomised --output docs/recipe_randomised --seeds 0 1
defaults_from: ppo_grasp.yaml
env:
  task_kwargs:
    randomization:
      object_mass: [0.5, 2.0]         # x the prop's mass
      object_size: [0.85, 1.15]       # x its lengths, same mass (primitive props)
      friction: [0.4, 2.0]            # x every geom's coefficients
      finger_torque: [0.8, 1.0]       # x the 2 N m finger motors
      push_force: [0.75, 1.5]         # x the scenario's pushes
      key_point_noise: [0.0, 0.06]    # sigma, m (the paper's 0.02)
      visible_key_points: [9, 13]     # of 27 (the paper's 13)
      action_latency: [0, 2]          # control steps of 20 ms
      observation_latency: [0, 2]
logging:
  output_dir: outputs/ppo_grasp_randomised
