# A probe: the shipped policy (as of 2026-12-18) fine-tuned on the arm with
# the cylinder stand-in as the training object instead of the cube, the
# recipe of its own arm fine-tune otherwise (lr 1e-4, p_objVel -10). Does
# training on another shape help the unseen objects? runs/ppo_shipped_cylinder/README.md
defaults_from: ppo_grasp_worlds16_s4_arm.yaml
init_from: agents/checkpoints/ppo_grasp.pt
env:
  task_kwargs:
    prop: cylinder
collector:
  total_frames: 800000
logging:
  output_dir: runs/ppo_shipped_cylinder
