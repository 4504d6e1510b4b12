# The paper's set-up (ppo_grasp_paper.yaml) on the floating mount: no arm,
# full 1 m/s in every direction, about 1.6x the environment throughput
# (docs/physics.md).
defaults_from: ppo_grasp_paper.yaml
env:
  task_kwargs:
    mount: floating
logging:
  output_dir: outputs/ppo_grasp_floating
