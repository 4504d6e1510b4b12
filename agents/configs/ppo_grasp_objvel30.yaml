# A probe: the shipped policy (iteration 555 of runs/ppo_worlds16_s4_arm)
# fine-tuned on the arm with p_objVel weighted -30 instead of -10, the
# shipped fine-tune's recipe otherwise (lr 1e-4, the cube). Traced on the
# mustard mesh, the shipped policy drags a held object toward the arm's base
# (runs/ppo_mixed_props/README.md): does a dearer object speed teach it to
# stand still once it holds the object? runs/ppo_objvel30/README.md.
defaults_from: ppo_grasp_worlds16_s4_arm.yaml
init_from: runs/ppo_worlds16_s4_arm/iteration_00555.pt
env:
  task_kwargs:
    reward_weights:
      obj_vel: -30.0
collector:
  total_frames: 800000
logging:
  output_dir: runs/ppo_objvel30
  snapshot_every: 50
