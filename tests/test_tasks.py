"""Every registered task: specs, determinism, termination, scenario events."""

import numpy as np
import pytest

from agents.evaluation.scripted import ScriptedGrasper
from graspsuite import suite
from graspsuite.tasks import grasp, initial_states, scenarios


def _random_rollout(env, rng, max_steps=None):
  spec = env.action_spec()
  timestep = env.reset()
  steps = 0
  observations, rewards = [timestep.observation], []
  while not timestep.last() and (max_steps is None or steps < max_steps):
    timestep = env.step(rng.uniform(spec.minimum, spec.maximum))
    steps += 1
    observations.append(timestep.observation)
    rewards.append(timestep.reward)
  return timestep, observations, rewards


def test_all_tasks_lists_every_scenario():
  assert suite.ALL_TASKS == tuple(("grasp", name) for name in (
      "train", "static", "dynamic_5n", "dynamic_8n", "close_finger_regrasp", "shallow_regrasp",
      "dynamic_regrasp", "lift_and_shake"))


def test_bad_names_raise_value_errors_that_list_the_valid_ones():
  with pytest.raises(ValueError, match="valid domains: grasp"):
    suite.load("walker", "static")
  with pytest.raises(ValueError, match="valid tasks: train, static"):
    suite.load("grasp", "juggle")
  with pytest.raises(ValueError, match="valid: prop, ycb_root, test"):
    suite.load("grasp", "static", task_kwargs={"colour": "red"})
  with pytest.raises(ValueError, match="unknown test 'wobble'"):
    suite.load("grasp", "static", task_kwargs={"test": "wobble"})
  with pytest.raises(ValueError, match="unknown environment kwargs"):
    suite.load("grasp", "static", environment_kwargs={"speed": 2})
  with pytest.raises(ValueError, match="valid props"):
    suite.load("grasp", "static", task_kwargs={"prop": "teapot"})


@pytest.mark.parametrize("domain, name", suite.ALL_TASKS)
def test_specs_match_observations_and_rewards_over_two_random_episodes(domain, name):
  env = suite.load(domain, name, seed=0)
  obs_spec = env.observation_spec()
  assert set(obs_spec) == set(env.task.policy_observation_keys)
  rng = np.random.default_rng(0)
  for _ in range(2):
    timestep, observations, rewards = _random_rollout(env, rng)
    for observation in observations:
      assert set(observation) == set(obs_spec)
      for key, value in observation.items():
        obs_spec[key].validate(value)
    assert all(np.isfinite(r) and np.ndim(r) == 0 for r in rewards)
    assert timestep.discount in (0.0, 1.0)
    assert len(rewards) <= env.task.episode_steps


@pytest.mark.parametrize("domain, name", suite.ALL_TASKS)
def test_same_seed_gives_identical_rollouts(domain, name):
  runs = []
  for _ in range(2):
    env = suite.load(domain, name, seed=7)
    _, observations, rewards = _random_rollout(env, np.random.default_rng(3), max_steps=40)
    runs.append((observations, rewards))
  (obs_a, rew_a), (obs_b, rew_b) = runs
  np.testing.assert_array_equal(rew_a, rew_b)
  for a, b in zip(obs_a, obs_b):
    for key in a:
      np.testing.assert_array_equal(a[key], b[key])


def test_policy_state_is_the_papers_seventeen_numbers():
  env = suite.load("grasp", "static", seed=0)
  sizes = {key: spec.shape for key, spec in env.observation_spec().items()}
  assert sizes == {"object_position": (3,), "hand_yaw": (1,), "finger_angles": (3,),
                   "fingertip_distances": (3,), "contact_forces": (7,)}


def test_privileged_observables_are_off_unless_asked_for():
  keys = set(suite.load("grasp", "static", task_kwargs={"privileged_observables": True})
             .observation_spec())
  assert {"privileged/key_points", "privileged/object_position", "privileged/reward_terms",
          "privileged/contact_counts"} <= keys


def test_noise_free_complete_view_gives_the_true_object_position_in_the_hand_frame():
  env = suite.load("grasp", "static", seed=1, task_kwargs={
      "noise_std": 0.0, "partial_view": False, "privileged_observables": True})
  timestep = env.reset()
  obs = timestep.observation
  yaw = obs["privileged/hand_yaw"][0]
  relative = obs["privileged/object_position"] - obs["privileged/palm_position"]
  c, s = np.cos(yaw), np.sin(yaw)
  expected = [c * relative[0] + s * relative[1], -s * relative[0] + c * relative[1], relative[2]]
  np.testing.assert_allclose(obs["object_position"], expected, atol=1e-9)
  tips = env.physics.bind(env.task.hand.fingertip_sites).xpos
  points = obs["privileged/key_points"]
  np.testing.assert_allclose(obs["fingertip_distances"],
                             np.linalg.norm(tips[:, None] - points[None], axis=-1).min(1))


def test_grasp_phase_is_exactly_400_steps_and_its_end_is_a_truncation():
  env = suite.load("grasp", "static", seed=0, task_kwargs={"mount": "floating"})
  timestep = env.reset()
  steps = 0
  while not timestep.last():
    timestep = env.step(np.zeros(6))
    steps += 1
  assert steps == 400
  assert timestep.discount == 1.0
  assert env.task.episode_metrics["terminated_by"] is None


def test_object_leaving_the_workspace_terminates_with_discount_zero():
  env = suite.load("grasp", "static", seed=0)
  env.reset()
  env.task.place_prop(env.physics, (1.2, 0.0), 0.0)
  timestep = env.step(np.zeros(6))
  assert timestep.last() and timestep.discount == 0.0
  assert env.task.episode_metrics["terminated_by"] == "object_left_workspace"


def test_arm_joint_limit_terminates_with_discount_zero():
  env = suite.load("grasp", "static", seed=0)
  timestep = env.reset()
  steps = 0
  while not timestep.last():
    timestep = env.step(np.array([-1.0, 0, 0, -2, -2, -2]))  # back into the folded elbow
    steps += 1
  assert steps < 100 and timestep.discount == 0.0
  assert env.task.episode_metrics["terminated_by"] == "joint_limit"


def test_a_floating_yaw_stop_ends_the_episode_as_the_wrist_does():
  def turn(**kwargs):  # the full yaw rate, fingers open: steps until the episode ends
    env = suite.load("grasp", "static", seed=0, task_kwargs={"mount": "floating", **kwargs})
    timestep, steps = env.reset(), 0
    while not timestep.last():
      timestep = env.step(np.array([0, 0, 1.0, -1, -1, -1]))
      steps += 1
    return steps, timestep.discount, env.task.episode_metrics["terminated_by"]
  # At 1 rad/s the hand's yaw servo reaches the stop at 1 rad after about 1 s.
  steps, discount, reason = turn(floating_yaw_range=(-1.0, 1.0))
  assert 50 <= steps <= 65 and discount == 0.0 and reason == "joint_limit"
  steps, _, reason = turn(floating_yaw_range=(-2.5, 2.5))
  assert 125 <= steps <= 140 and reason == "joint_limit"
  assert turn() == (400, 1.0, None)  # a free floating hand turns through the grasp phase


@pytest.mark.parametrize("name, force", [("dynamic_5n", 5.0), ("dynamic_8n", 8.0)])
def test_dynamic_push_is_horizontal_and_lasts_0_3_s(name, force):
  env = suite.load("grasp", name, seed=2, task_kwargs={"mount": "floating"})
  env.reset()
  body = env.physics.bind(env.task.prop.root_body)
  applied = []
  for _ in range(30):
    if env.step(np.zeros(6)).last():  # an 8 N push may send the cube out of reach
      break
    applied.append(body.xfrc_applied[:3].copy())
  applied = np.array(applied)
  pushed = np.linalg.norm(applied, axis=1) > 0
  # Steps 1-15 carried the push (0.3 s); the force acted from the first step.
  assert len(applied) > 15
  assert pushed[:15].all() and not pushed[15:].any()
  np.testing.assert_allclose(np.linalg.norm(applied[:15], axis=1), force)
  assert np.all(applied[:, 2] == 0.0)


def test_push_time_training_draws_the_dynamic_push_start_as_training_does():
  at_start = suite.load("grasp", "dynamic_8n", seed=4, task_kwargs={"mount": "floating"})
  drawn = suite.load("grasp", "dynamic_8n", seed=4,
                     task_kwargs={"mount": "floating", "push_time": "training"})
  at_start.reset()
  drawn.reset()
  ((start_0, _, force_0),), ((_, duration, force),) = (at_start.task.disturbance_log,
                                                       drawn.task.disturbance_log)
  assert start_0 == 0.0 and duration == pytest.approx(0.3)
  np.testing.assert_array_equal(force, force_0)  # the same placement and direction, drawn first
  starts = []
  for _ in range(20):
    drawn.reset()
    ((start, _, _),) = drawn.task.disturbance_log
    starts.append(start)
  assert 0.0 <= min(starts) and max(starts) < 4.0 and np.std(starts) > 0.5
  # The push acts from the first control step at or after its start, for 0.3 s.
  drawn.reset()
  ((start, _, _),) = drawn.task.disturbance_log
  body = drawn.physics.bind(drawn.task.prop.root_body)
  forces = []
  while drawn.physics.data.time < start + 0.35:
    began = drawn.physics.data.time
    drawn.step(np.zeros(6))
    forces.append((began, np.linalg.norm(body.xfrc_applied[:3])))
  pushed = [t for t, f in forces if f > 0]  # control steps that carried the push, by start time
  assert len(pushed) == 15 and start <= min(pushed) < start + 0.02
  with pytest.raises(ValueError, match="push_time"):
    suite.load("grasp", "dynamic_8n", task_kwargs={"push_time": "late"})
  with pytest.raises(ValueError, match="stable_speed_frame"):
    suite.load("grasp", "static", task_kwargs={"stable_speed_frame": "palm"})


def test_training_push_is_one_lateral_push_in_the_first_half():
  env = suite.load("grasp", "train", seed=0, task_kwargs={"mount": "floating"})
  for _ in range(20):
    env.reset()
    (push,) = env.task.disturbance_log
    start, duration, vector = push
    assert 0.0 <= start < 4.0 and duration == pytest.approx(0.3)
    assert np.count_nonzero(vector) == 1 and vector[2] == 0.0
    assert 2.0 <= np.abs(vector).max() <= 8.0


def test_a_share_of_training_pushes_acts_at_the_start_in_any_direction():
  env = suite.load("grasp", "train", seed=0,
                   task_kwargs={"mount": "floating", "train_push_at_start": 0.5})
  at_start, angles = 0, []
  for _ in range(60):
    env.reset()
    ((start, duration, vector),) = env.task.disturbance_log
    assert duration == pytest.approx(0.3) and vector[2] == 0.0
    assert 2.0 <= np.linalg.norm(vector) <= 8.0
    if start == 0.0 and np.count_nonzero(vector) == 2:  # off the axes: the start's draw
      at_start += 1
      angles.append(np.arctan2(vector[1], vector[0]))
    else:
      assert np.count_nonzero(vector) == 1 and 0.0 <= start < 4.0
  assert 18 <= at_start <= 42 and np.ptp(angles) > np.pi  # about half, all round
  # Drawn from the task's random state: a seed repeats its pushes.
  again = suite.load("grasp", "train", seed=0,
                     task_kwargs={"mount": "floating", "train_push_at_start": 0.5})
  env = suite.load("grasp", "train", seed=0,
                   task_kwargs={"mount": "floating", "train_push_at_start": 0.5})
  for _ in range(3):
    env.reset()
    again.reset()
    for (start, duration, vector), (start_2, duration_2, vector_2) in zip(
        env.task.disturbance_log, again.task.disturbance_log, strict=True):
      assert (start, duration) == (start_2, duration_2)
      np.testing.assert_array_equal(vector, vector_2)
  with pytest.raises(ValueError, match="train_push_at_start"):
    suite.load("grasp", "train", task_kwargs={"train_push_at_start": 1.5})


def test_a_push_at_the_start_moves_the_cube_before_the_hand_could_reach_it():
  # Every push at t = 0: within 0.4 s (the hand held still at home) a push
  # that beats the floor's friction (above 4.5 N, docs/tasks.md) has slid the
  # cube, a weaker one has not; at the default share no push has begun.
  def episodes(share):
    env = suite.load("grasp", "train", seed=3, task_kwargs={
        "mount": "floating", "train_push_at_start": share, "beta": 1.0})
    for _ in range(6):
      env.reset()
      body = env.physics.bind(env.task.prop.root_body)
      before = body.xpos[:2].copy()
      for _ in range(20):
        if env.step(np.zeros(6)).last():
          break
      ((start, _, vector),) = env.task.disturbance_log
      yield start, np.linalg.norm(vector), np.linalg.norm(body.xpos[:2] - before)
  early = list(episodes(1.0))
  assert all(start == 0.0 for start, _, _ in early)
  strong = [moved for _, force, moved in early if force > 5.0]
  weak = [moved for _, force, moved in early if force < 4.0]
  assert strong and min(strong) > 0.02, early
  assert all(moved < 0.005 for moved in weak), early
  later = [moved for start, _, moved in episodes(0.0) if start > 0.45]
  assert later and max(later) < 0.005


def test_training_mixes_special_initial_states_with_probability_one_minus_beta():
  env = suite.load("grasp", "train", seed=0, task_kwargs={"mount": "floating", "beta": 0.5})
  states = []
  for _ in range(60):
    env.reset()
    states.append(env.task.episode_metrics["initial_state"])
  special = np.mean([s != "random" for s in states])
  assert 0.3 < special < 0.7
  assert {"random", "close_finger", "shallow"} == set(states)


@pytest.mark.parametrize("share, low, high", [(0.8, 0.65, 0.95), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0)])
def test_close_finger_share_splits_the_special_initial_states(share, low, high):
  env = suite.load("grasp", "train", seed=1, task_kwargs={
      "mount": "floating", "beta": 0.0, "close_finger_share": share})
  states = []
  for _ in range(40):
    env.reset()
    states.append(env.task.episode_metrics["initial_state"])
  assert set(states) <= {"close_finger", "shallow"}
  assert low <= np.mean([s == "close_finger" for s in states]) <= high, states


def test_close_finger_share_outside_zero_to_one_is_refused():
  with pytest.raises(ValueError, match="close_finger_share"):
    suite.load("grasp", "train", task_kwargs={"close_finger_share": 1.5})


@pytest.mark.parametrize("name", ["close_finger_regrasp", "shallow_regrasp"])
def test_special_initial_states_are_collision_free(name):
  env = suite.load("grasp", name, seed=0)
  for _ in range(8):
    env.reset()
    physics, task = env.physics, env.task
    assert task.prop_robot_contacts(physics) == 0
    fingers = physics.bind(task.hand.proximal_joints).qpos
    palm = physics.bind(task.hand.palm_site)
    normal = palm.xmat.reshape(3, 3)[:, 2]
    centre = physics.bind(task.prop.centre_site).xpos
    depth = (centre - palm.xpos) @ normal
    if name == "close_finger_regrasp":
      assert np.all(fingers >= initial_states.CLOSED_FINGER_RANGE[0] - 1e-9)
      # The object is in front of the closed fingers, within their opening sweep.
      assert 0.1 < depth < 0.2
    else:
      tips = physics.bind(task.hand.fingertip_sites).xpos
      tip_depth = ((tips - palm.xpos) @ normal).mean()
      assert tip_depth <= depth <= tip_depth + task.prop.half_extents[0] + 0.01
      lateral = np.linalg.norm(tips[[0, 2], :2] - centre[:2], axis=1)
      assert np.all(lateral < task.prop.half_extents[0] + 0.02)


def test_grasp_poses_over_the_object_workspace_are_reachable():
  env = suite.load("grasp", "static", seed=0)
  env.reset()
  task, physics = env.task, env.physics
  task.place_prop(physics, (0.0, 0.8), 0.0)
  home = np.array(initial_states.HOME_PALM_XY)
  for x in np.linspace(*initial_states.OBJECT_WORKSPACE_X, 4):
    for y in np.linspace(*initial_states.OBJECT_WORKSPACE_Y, 5):
      direction = np.array([x, y]) - home
      yaw = np.arctan2(direction[1], direction[0])
      palm = np.array([x, y]) - (0.035 + 0.006) * direction / np.linalg.norm(direction)
      result = task.place_hand(physics, palm, yaw)
      assert result.reached and not result.limit_reached, (x, y)


def test_object_workspace_places_the_object_and_keeps_the_seeds_other_draws():
  def start(**task_kwargs):
    env = suite.load("grasp", "dynamic_8n", seed=3,
                     task_kwargs={"mount": "floating", "privileged_observables": True,
                                  **task_kwargs})
    timestep = env.reset()
    observation = timestep.observation
    return (np.array(observation["privileged/object_position"]).ravel(),
            np.array(observation["privileged/object_orientation"]).ravel(), env.task)
  default, default_quat, _ = start()
  x_range, y_range = initial_states.OBJECT_WORKSPACE
  assert x_range[0] <= default[0] <= x_range[1] and y_range[0] <= default[1] <= y_range[1]
  fixed, fixed_quat, task = start(object_workspace=((0.8, 0.8), (-0.3, -0.3)))
  np.testing.assert_allclose(fixed[:2], (0.8, -0.3), atol=1e-9)
  assert fixed[2] == pytest.approx(default[2])
  np.testing.assert_allclose(fixed_quat, default_quat, atol=1e-12)  # the yaw draw is the same
  task.object_workspace = ((0.3, 0.4), (0.0, 0.1))
  assert task.object_workspace == ((0.3, 0.4), (0.0, 0.1))


@pytest.mark.parametrize("area", [((0.8, 0.7), (0.0, 0.0)), ((0.2, 0.3), (0.0, 0.0)),
                                  ((0.5, 0.6), (0.0, 0.5)), (0.5, 0.6), "far"])
def test_an_object_workspace_outside_the_bounds_or_malformed_is_refused(area):
  with pytest.raises(ValueError, match="object_workspace"):
    suite.load("grasp", "static", task_kwargs={"mount": "floating", "object_workspace": area})


def _push(env, speed, steps=8):
  """Moves the hand along the palm normal; (n_con, n_c) and reward terms per step."""
  counts, terms = [], []
  for _ in range(steps):
    env.step(np.array([speed, 0, 0, -2, -2, -2]))
    counts.append(env.task._contact_counts(env.physics))  # pylint: disable=protected-access
    terms.append(list(env.task.reward_terms.values()))
  return np.array(counts), np.array(terms)


def test_outer_touch_counts_as_collision_and_inner_touch_as_contact():
  env = suite.load("grasp", "static", seed=0, task_kwargs={"mount": "floating"})
  env.reset()
  task, physics = env.task, env.physics
  task.hand.set_finger_angles(physics, np.zeros(3))
  task.place_hand(physics, (0.5, 0.0), 0.0)
  # Behind F3's open finger (hand x = world y at yaw 0): the back of the link.
  task.place_prop(physics, (0.5 - 0.035 - 0.001, -0.10), 0.0)
  physics.forward()
  counts, terms = _push(env, -0.1)
  # A push makes and breaks contact: look over the whole push.
  assert counts[:, 1].max() > 0 and counts[:, 0].max() == 0
  np.testing.assert_array_equal(terms[:, 4], counts[:, 1])  # p_collision = n_c
  assert terms[:, 2].max() == 0
  # In front of the palm: the palm pad.
  env.reset()
  task.hand.set_finger_angles(physics, np.zeros(3))
  task.place_hand(physics, (0.5, 0.0), 0.0)
  task.place_prop(physics, (0.5 + 0.035 + 0.001, 0.0), 0.0)
  physics.forward()
  counts, terms = _push(env, 0.1)
  assert counts[:, 0].max() > 0 and counts[:, 1].max() == 0
  np.testing.assert_array_equal(terms[:, 2], counts[:, 0])  # r_contact = n_con


def _scripted_episode(env):
  policy = ScriptedGrasper()
  timestep = env.reset()
  palm_heights = []
  while not timestep.last():
    timestep = env.step(policy(timestep.observation))
    palm_heights.append(timestep.observation["privileged/palm_position"][2])
  return env.task.episode_metrics, np.array(palm_heights)


def test_lift_raises_the_hand_0_2_m_then_holds_it():
  env = suite.load("grasp", "static", seed=0, task_kwargs={"test": "lift",
                                                            "privileged_observables": True})
  metrics, heights = _scripted_episode(env)
  assert len(heights) == grasp.GRASP_STEPS + grasp.LIFT_STEPS + grasp.HOLD_STEPS
  lift_start, lift_end = grasp.GRASP_STEPS, grasp.GRASP_STEPS + grasp.LIFT_STEPS
  assert heights[lift_end - 1] - heights[lift_start - 1] == pytest.approx(0.2, abs=0.01)
  assert np.ptp(heights[lift_end + 10:]) < 0.005
  assert metrics["lift"] is True


def test_dynamic_regrasp_moves_the_object_out_as_the_hand_reaches_it():
  env = suite.load("grasp", "dynamic_regrasp", seed=0, task_kwargs={
      "test": "lift", "privileged_observables": True})
  metrics, _ = _scripted_episode(env)
  (push,) = env.task.disturbance_log
  start, duration, vector = push
  assert metrics["failure_event_time"] == pytest.approx(start)
  assert np.linalg.norm(vector) == pytest.approx(scenarios.MOVE_OUT_FORCE)
  # The scripted baseline chases and grasps it again; recovery is measured from the push.
  assert metrics["lift"] is True
  assert metrics["recovery_time"] == pytest.approx(metrics["stable_grasp_time"] - start)
  assert metrics["recovery_time"] > 0.5


def test_scripted_baseline_lifts_the_cube_in_at_least_8_of_10_static_episodes():
  env = suite.load("grasp", "static", seed=0, task_kwargs={"test": "lift",
                                                            "privileged_observables": True})
  successes = sum(bool(_scripted_episode(env)[0]["lift"]) for _ in range(10))
  assert successes >= 8


@pytest.mark.parametrize("contact_count, expected", [("regions", 1), ("points", 4)])
def test_a_pad_pressed_flat_on_a_cube_face_is_one_region_and_four_points(contact_count, expected):
  env = suite.load("grasp", "static", seed=0, task_kwargs={"mount": "floating",
                                                           "contact_count": contact_count})
  env.reset()
  task, physics = env.task, env.physics
  assert task.contact_count == contact_count
  task.hand.set_finger_angles(physics, np.zeros(3))
  task.place_hand(physics, (0.5, 0.0), 0.0)
  task.place_prop(physics, (0.5 + 0.035 + 0.001, 0.0), 0.0)
  physics.forward()
  counts, terms = _push(env, 0.1)
  # The palm pad alone touches the cube: one region, a contact point at each corner.
  assert counts[:, 0].max() == expected and counts[:, 1].max() == 0
  np.testing.assert_array_equal(terms[:, 2], counts[:, 0])


def test_region_counts_are_bounded_by_the_hands_regions_in_a_scripted_grasp():
  counts = {}
  for contact_count in grasp.CONTACT_COUNTS:
    env = suite.load("grasp", "static", seed=0, task_kwargs={
        "mount": "floating", "contact_count": contact_count, "privileged_observables": True})
    policy, timestep, seen = ScriptedGrasper(), env.reset(), []
    while not timestep.last():
      timestep = env.step(policy(timestep.observation))
      seen.append(timestep.observation["privileged/contact_counts"].copy())
    counts[contact_count] = np.array(seen)
  regions, points = counts["regions"], counts["points"]
  # Same rollout (counting does not act on the physics), fewer regions than points.
  assert np.all(regions <= points) and points[:, 0].max() > regions[:, 0].max()
  assert regions[:, 0].max() <= 7 and regions[:, 1].max() <= 10
  assert regions[-1, 0] >= 3  # the held cube touches the palm and pads of two fingers at least


def test_bad_contact_count_and_lift_probability_raise():
  with pytest.raises(ValueError, match="valid: regions, points"):
    suite.load("grasp", "train", task_kwargs={"contact_count": "pads"})
  with pytest.raises(ValueError, match="lift_probability"):
    suite.load("grasp", "train", task_kwargs={"lift_probability": 1.5})
  with pytest.raises(ValueError, match="test='none'"):
    suite.load("grasp", "train", task_kwargs={"lift_probability": 0.5, "test": "lift"})


def test_training_lift_share_of_episodes_lifts_and_holds_for_2_s():
  env = suite.load("grasp", "train", seed=1, task_kwargs={
      "mount": "floating", "lift_probability": 0.5, "privileged_observables": True})
  lengths = []
  for _ in range(12):
    env.reset()
    lengths.append(env.task.episode_steps)
  assert set(lengths) == {grasp.GRASP_STEPS, grasp.GRASP_STEPS + grasp.LIFT_STEPS
                          + grasp.TRAIN_HOLD_STEPS}
  assert 3 <= lengths.count(grasp.GRASP_STEPS) <= 9
  # A lifting episode with the scripted grasp: the hand rises, the cube is held.
  env = suite.load("grasp", "train", seed=0, task_kwargs={
      "mount": "floating", "lift_probability": 1.0, "beta": 1.0, "privileged_observables": True})
  metrics, heights = _scripted_episode(env)
  assert len(heights) == grasp.GRASP_STEPS + grasp.LIFT_STEPS + grasp.TRAIN_HOLD_STEPS
  assert heights[-1] - heights[grasp.GRASP_STEPS - 1] == pytest.approx(0.2, abs=0.01)
  assert metrics["lift"] is True and metrics["terminated_by"] is None
  env = suite.load("grasp", "train", seed=0, task_kwargs={
      "mount": "floating", "lift_probability": 1.0, "train_hold_steps": 250})
  env.reset()
  assert env.task.episode_steps == grasp.GRASP_STEPS + grasp.LIFT_STEPS + 250
  with pytest.raises(ValueError, match="train_hold_steps"):
    suite.load("grasp", "train", task_kwargs={"lift_probability": 1.0, "train_hold_steps": 0})


def test_training_lift_without_a_grasp_drops_and_ends_with_discount_zero():
  env = suite.load("grasp", "train", seed=0, task_kwargs={
      "mount": "floating", "lift_probability": 1.0, "beta": 1.0})
  timestep, steps = env.reset(), 0
  while not timestep.last():  # hand still, fingers open: nothing is held
    timestep = env.step(np.array([0, 0, 0, -2, -2, -2.0]))
    steps += 1
  assert steps == grasp.GRASP_STEPS + grasp.LIFT_STEPS + 1
  assert timestep.discount == 0.0 and env.task.episode_metrics["terminated_by"] == "dropped"


@pytest.mark.parametrize("motion", ["robot", "policy"])
def test_in_the_test_phases_the_robot_holds_the_hands_planar_pose_unless_told(motion):
  env = suite.load("grasp", "static", seed=0, task_kwargs={
      "test": "lift", "mount": "floating", "privileged_observables": True,
      "test_hand_motion": motion})
  assert env.task.test_hand_motion == motion
  policy, timestep = ScriptedGrasper(), env.reset()
  for _ in range(grasp.GRASP_STEPS):
    timestep = env.step(policy(timestep.observation))
  start = timestep.observation["privileged/palm_position"].copy()
  for _ in range(grasp.LIFT_STEPS + 25):  # a steady sideways command through lift and hold
    timestep = env.step(np.array([0.0, 0.1, 0.2, 2.0, 2.0, 2.0]))
    assert not timestep.last()
  end = timestep.observation["privileged/palm_position"]
  moved = np.linalg.norm(end[:2] - start[:2])
  assert end[2] - start[2] == pytest.approx(0.2, abs=0.01)  # lifted either way
  if motion == "robot":
    assert moved < 0.005
  else:
    assert moved > 0.1  # 0.1 m/s for 1.5 s
  with pytest.raises(ValueError, match="valid: robot, policy"):
    suite.load("grasp", "static", task_kwargs={"test_hand_motion": "both"})
